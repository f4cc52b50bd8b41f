"""Shared validation of the outer-loop controllers' constructor parameters."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from admittance_bench.errors import invalid


def check_positive(key: str, value: float, allow_zero: bool = False) -> float:
    """A finite number > 0 (or >= 0 with ``allow_zero``)."""
    v = float(value)
    if not (np.isfinite(v) and (v >= 0.0 if allow_zero else v > 0.0)):
        allowed = ">= 0" if allow_zero else "> 0"
        raise invalid(key, value, f"a finite number {allowed}")
    return v


def weighted_parameters(
    cls: type, params: dict[str, Any]
) -> tuple[dict[str, Any], np.ndarray, np.ndarray, int, int]:
    """(the constructor's parameters with its defaults, Q, R, n, m) of a learner weighted by
    ``S``, ``R`` or ``state_weight`` (``weights`` of the augmented state of (57))."""
    from admittance_bench.control.admittance import augmented_weights
    from admittance_bench.control.ranges import arguments

    p = arguments(cls, params)
    Q, R = weights(p["S"], p["R"], p["state_weight"], augmented_weights)
    return p, Q, R, Q.shape[0], R.shape[0]


def weights(
    S: float,
    R: float | np.ndarray,
    state_weight: np.ndarray | None,
    augmented: Callable[[float, float], tuple[np.ndarray, np.ndarray]],
) -> tuple[np.ndarray, np.ndarray]:
    """(Q (n, n), R (m, m)): S_bar, R_bar of (57) by default, or a generic state weight."""
    if state_weight is None:
        return augmented(S, float(np.asarray(R)))
    Q = np.atleast_2d(np.asarray(state_weight, dtype=float))
    R_ = np.atleast_2d(np.asarray(R, dtype=float))
    if Q.ndim != 2 or Q.shape[0] != Q.shape[1] or not np.allclose(Q, Q.T):
        raise invalid("outer.state_weight.shape", Q.shape, "a symmetric (n, n) matrix")
    if np.linalg.eigvalsh(Q)[0] < -1e-12:
        raise invalid("outer.state_weight", Q.tolist(), "a positive semi-definite matrix")
    if R_.ndim != 2 or R_.shape[0] != R_.shape[1] or np.linalg.eigvalsh(R_)[0] <= 0.0:
        raise invalid("R", R_.tolist(), "a symmetric positive definite matrix")
    return Q, R_


def gain_array(key: str, gain: np.ndarray | None, m: int, n: int) -> np.ndarray:
    """A gain iota of shape (m, n) or (B, m, n) (zero if None), finite."""
    if gain is None:
        return np.zeros((m, n))
    g = np.asarray(gain, dtype=float)
    if g.ndim == 1:
        g = g.reshape(1, -1)
    if g.shape[-2:] != (m, n) or g.ndim > 3 or not np.all(np.isfinite(g)):
        raise invalid(f"{key}.shape", g.shape, f"finite ({m}, {n}) or (B, {m}, {n})")
    return g


def rls_settings(
    K_beta: float,
    K_beta_min: float,
    max_covariance: float | None,
    initial_covariance: float | None,
) -> tuple[float, float, float | None, float]:
    """Validated EWRLS covariance settings (41) of critic and identified:
    (K_beta, K_beta_min, max_covariance, omega_0 = initial_covariance or K_beta)."""
    K = check_positive("outer.K_beta", K_beta)
    max_cov = (
        None if max_covariance is None else check_positive("outer.max_covariance", max_covariance)
    )
    omega0 = (
        K
        if initial_covariance is None
        else check_positive("outer.initial_covariance", initial_covariance)
    )
    return (
        K,
        check_positive("outer.K_beta_min", K_beta_min, allow_zero=True),
        max_cov,
        omega0,
    )


def learning_rows(learn: np.ndarray | None, n_runs: int) -> np.ndarray | None:
    """The (B,) bool mask of the rows that learn, or None when every row learns.

    ``learn=None`` and an all-true mask both mean every row; anything else must be a boolean
    array of shape (n_runs,).
    """
    if learn is None:
        return None
    mask = np.asarray(learn)
    if mask.dtype != np.bool_ or mask.shape != (n_runs,):
        raise ValueError(
            f"learn = array of dtype {mask.dtype} and shape {mask.shape} is invalid: "
            f"allowed is a bool array of shape ({n_runs},) or None"
        )
    return None if bool(mask.all()) else mask


def masked_call(
    state: Sequence[tuple[object, str]], mask: np.ndarray | None, step: Callable[[], None]
) -> None:
    """Run ``step`` on every row; the rows outside ``mask`` get their state back bit for bit.

    ``state`` lists (owner, attribute) of every (B, ...) array that ``step`` may change (in place
    or by rebinding). With ``mask`` None the step applies to every row, with no copies.
    """
    if mask is None:
        step()
        return
    before = [np.array(getattr(owner, name), copy=True) for owner, name in state]
    step()
    for (owner, name), old in zip(state, before, strict=True):
        new = np.asarray(getattr(owner, name))
        rows = mask.reshape(-1, *([1] * (new.ndim - 1)))
        setattr(owner, name, np.where(rows, new, old))


def check_schedule(halflife: int, floor: float) -> tuple[int, float]:
    """Validated exploration schedule: half-life [samples] >= 0 (0: constant), floor in [0, 1]."""
    if not (isinstance(halflife, int | np.integer) and halflife >= 0):
        raise invalid("outer.noise_halflife", halflife, "an integer >= 0")
    f = float(floor)
    if not (0.0 <= f <= 1.0):
        raise invalid("outer.noise_floor", floor, "a number in [0, 1]")
    return int(halflife), f


def exploration_scale(k: int, halflife: int, floor: float) -> float:
    """Factor on the exploration std at sample k: max(floor, 2^(-k / halflife)); 1 if halflife 0."""
    if halflife == 0:
        return 1.0
    return max(floor, 0.5 ** (k / halflife))
