"""Shared validation of the outer-loop controllers' constructor parameters."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from admittance_bench.errors import invalid


def check_positive(key: str, value: float, allow_zero: bool = False) -> float:
    """A finite number > 0 (or >= 0 with ``allow_zero``)."""
    v = float(value)
    if not (np.isfinite(v) and (v >= 0.0 if allow_zero else v > 0.0)):
        allowed = ">= 0" if allow_zero else "> 0"
        raise invalid(key, value, f"a finite number {allowed}")
    return v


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
    noise_std: float,
    K_beta: float,
    K_beta_min: float,
    max_covariance: float | None,
    initial_covariance: float | None,
) -> tuple[float, float, float, float | None, float]:
    """Validated exploration std [N] and EWRLS covariance settings (41) of critic and identified:
    (noise_std, K_beta, K_beta_min, max_covariance, omega_0 = initial_covariance or K_beta)."""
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
        check_positive("outer.noise_std", noise_std, allow_zero=True),
        K,
        check_positive("outer.K_beta_min", K_beta_min, allow_zero=True),
        max_cov,
        omega0,
    )
