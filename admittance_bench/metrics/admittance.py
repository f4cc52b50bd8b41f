"""Metrics of the outer-loop comparison, paper Sec. IV-B (Figs. 13-16): ``admittance.<c>``.

Pure functions, arrays in, numbers out. chi_k = [x_k, x_d,k] is the augmented state (53), f_k the
interaction force, iota_k = [iota_x, iota_d] the admittance gain of f = iota chi (58).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from admittance_bench.errors import invalid
from admittance_bench.metrics._checks import (
    MetricsInputError,
    as_gain_series,
    as_series,
    as_time,
    window_mask,
)
from admittance_bench.metrics._stats import rms


def gain_errors(
    time: np.ndarray, gain: np.ndarray, gain_lqr: np.ndarray, eval_start_s: float
) -> dict[str, float]:
    """Distance of a learned gain iota_c from the LQR gain iota_lqr of the same step (Fig. 16).

    iota_lqr,k is the time-varying recursion's gain, eqs. (25), (27), at the same sample k.

    Args:
        time: sample times [s] (or sample indices), (K,), strictly increasing.
        gain: learned admittance gain iota_c, (K, 2) or (K, 1, 2).
        gain_lqr: LQR gain iota_lqr of the same samples, same shape; nonzero at every sample.
        eval_start_s: start of the evaluation window, in the unit of ``time``.

    Returns (all dimensionless, over the window [eval_start_s, end]):
        ``gain_rel_error_mean``: mean of ||iota_c - iota_lqr|| / ||iota_lqr||;
        ``gain_rel_error_final``: the same at the last sample;
        ``gain_rel_error_max``: its largest value;
        ``gain_norm_rel_error_mean``: mean of | ||iota_c|| - ||iota_lqr|| | / ||iota_lqr||;
        ``gain_norm_rel_error_final``: the same at the last sample;
        ``gain_norm_max``: the largest ||iota_c|| (a gain that jumps far out shows here);
        ``gain_sign_agreement``: the fraction of the window in which every entry of iota_c has
        the sign of iota_lqr's.
    """
    t = as_time(time)
    inside = window_mask(t, eval_start_s)
    g = as_gain_series("gain", gain, len(t))[inside]
    g_lqr = as_gain_series("gain_lqr", gain_lqr, len(t))[inside]
    norm_lqr = np.linalg.norm(g_lqr, axis=1)  # (K,)
    if np.any(norm_lqr == 0.0):
        raise MetricsInputError(
            "gain_lqr is zero at some sample: relative gain errors need a nonzero LQR gain"
        )
    rel = np.linalg.norm(g - g_lqr, axis=1) / norm_lqr  # (K,)
    norm_rel = np.abs(np.linalg.norm(g, axis=1) - norm_lqr) / norm_lqr  # (K,)
    return {
        "gain_rel_error_mean": float(np.mean(rel)),
        "gain_rel_error_final": float(rel[-1]),
        "gain_rel_error_max": float(np.max(rel)),
        "gain_norm_rel_error_mean": float(np.mean(norm_rel)),
        "gain_norm_rel_error_final": float(norm_rel[-1]),
        "gain_norm_max": float(np.max(np.linalg.norm(g, axis=1))),
        "gain_sign_agreement": float(np.mean(np.all(np.sign(g) == np.sign(g_lqr), axis=1))),
    }


def force_metrics(
    time: np.ndarray, force: np.ndarray, eval_start_s: float | None = None
) -> dict[str, float]:
    """Size of the interaction force f [N] (Fig. 15), over the whole episode by default.

    Args:
        time: sample times [s], (K,).
        force: interaction force [N], (K,).
        eval_start_s: start of the window [s]; None (default) takes the whole episode, so that
            ``force_peak_abs_N`` includes the initial contact transient.

    Returns:
        ``force_rms_N``: sqrt(mean(f^2)) [N]; ``force_peak_abs_N``: max |f| [N];
        ``force_final_abs_N``: |f| at the last sample [N].
    """
    t = as_time(time)
    f = as_series("force", force, len(t))
    if eval_start_s is not None:
        f = f[window_mask(t, eval_start_s)]
    return {
        "force_rms_N": rms(f),
        "force_peak_abs_N": float(np.max(np.abs(f))),
        "force_final_abs_N": float(abs(f[-1])),
    }


def quadratic_cost(x: np.ndarray, x_d: np.ndarray, force: np.ndarray, S: float, R: float) -> float:
    """The cost (57), sum_k chi_k^T S_bar chi_k + f_k^T R f_k, over all K samples.

    With S_bar = [[S, -S], [-S, S]] (53) and chi_k = [x_k, x_d,k], chi^T S_bar chi = S (x - x_d)^2,
    so the cost is sum_k S (x_k - x_d,k)^2 + R f_k^2.

    Args:
        x: position along the interaction direction [m], (K,).
        x_d: desired position [m], (K,).
        force: interaction force f [N], (K,).
        S: state weight of (53), S >= 0.
        R: force weight of (53), R > 0.

    Returns:
        the cost, in the units of S m^2 + R N^2.
    """
    xs = as_series("x", x)
    xd = as_series("x_d", x_d, len(xs))
    f = as_series("force", force, len(xs))
    if not (np.isfinite(S) and S >= 0):
        raise invalid("admittance.S", S, "a number S >= 0")
    if not (np.isfinite(R) and R > 0):
        raise invalid("admittance.R", R, "a number R > 0")
    chi = np.stack([xs, xd], axis=1)  # (K, 2)
    S_bar = np.array([[S, -S], [-S, S]], dtype=float)  # (2, 2)
    state_cost = np.einsum("ki,ij,kj->k", chi, S_bar, chi)  # (K,)
    return float(np.sum(state_cost) + R * np.sum(f**2))


def greedy_metrics(
    time: np.ndarray,
    x: np.ndarray,
    x_d: np.ndarray,
    force: np.ndarray,
    S: float,
    R: float,
    oracle_cost: float,
) -> dict[str, float | None]:
    """Force and cost of the greedy replay (the learned gains applied without exploration).

    x [m], x_d [m], force [N] (K,): the replay ``control.admittance.greedy_rollout`` of the gains
    iota_k on the same environment and desired trajectory; ``oracle_cost``: the cost (57) of the
    same replay with the oracle LQR's gains (the recursion (27)).

    Returns ``greedy_force_rms_N``, ``greedy_force_peak_abs_N``, ``greedy_force_final_abs_N``
    [N], ``greedy_cost`` (57) and ``cost_ratio`` = greedy_cost / oracle_cost (1: as good as the
    oracle LQR). A value that is not finite (a replay that diverges) is None, and so is
    ``cost_ratio`` when the oracle's cost is zero (e.g. S = 0 and x = x_d = 0: nothing to do).
    """
    forces = force_metrics(time, force)
    cost = quadratic_cost(x, x_d, force, S, R)
    if not (np.isfinite(oracle_cost) and oracle_cost >= 0.0):
        raise MetricsInputError(f"oracle_cost = {oracle_cost!r}: must be a finite number >= 0")
    out: dict[str, float | None] = {f"greedy_{k}": v for k, v in forces.items()}
    out["greedy_cost"] = cost
    out["cost_ratio"] = cost / oracle_cost if oracle_cost > 0.0 else None
    return {k: v if v is not None and np.isfinite(v) else None for k, v in out.items()}


def safeguard_metrics(diagnostics: dict[str, Any], period: float) -> dict[str, float | int]:
    """The learner's safeguard in numbers, from its ``diagnostics()`` of one run.

    ``safeguard_rejections``: learned gains refused (the last good one kept);
    ``gain_bound_rejections``: those refused for an entry beyond the gain bound;
    ``time_held_at_gain_bound_s``: learning time [s] (samples times ``period`` [s]) during which
    the applied gain was one held since such a refusal; ``contraction_rejections``: target
    advances the time-local critic refused. Only the keys the learner reports.
    """
    out: dict[str, float | int] = {}
    for key in ("safeguard_rejections", "gain_bound_rejections", "contraction_rejections"):
        if key in diagnostics:
            out[key] = int(np.sum(diagnostics[key]))
    if "samples_held_at_bound" in diagnostics:
        held = int(np.sum(diagnostics["samples_held_at_bound"]))
        out["time_held_at_gain_bound_s"] = held * float(period)
    return out


def admittance_block(
    time: np.ndarray,
    x: np.ndarray,
    x_d: np.ndarray,
    force: np.ndarray,
    gain: np.ndarray,
    S: float,
    R: float,
    gain_lqr: np.ndarray | None = None,
    eval_start_s: float | None = None,
    gain_dare: np.ndarray | None = None,
    greedy: tuple[np.ndarray, np.ndarray, float] | None = None,
) -> dict[str, Any]:
    """The whole ``admittance.<c>`` block of ``metrics.json`` for one outer controller.

    ``gain_final`` is iota at the last sample. Gain errors are included when ``gain_lqr`` is given
    (the critic's block; ``eval_start_s`` then defaults to time[0]); the gain scored at sample k
    is the one applied at k (learned from the transitions up to k - 1), against the recursion's
    K_k, and with ``gain_dare`` (the frozen-time DARE (26) of sample k) also against it
    (``gain_rel_error_dare_mean``). ``force_*`` and ``cost`` are those of the episode as run
    (exploration included), forces over the whole episode and the cost (57) over all samples;
    with ``greedy`` = (x, f, oracle_cost) of the greedy replay, ``greedy_*`` and ``cost_ratio``
    (``greedy_metrics``). Shapes and units as in the functions above.
    """
    t = as_time(time)
    g = as_gain_series("gain", gain, len(t))
    block: dict[str, Any] = {"gain_final": [float(v) for v in g[-1]]}
    if gain_lqr is not None:
        start = float(t[0]) if eval_start_s is None else eval_start_s
        block |= gain_errors(t, g, gain_lqr, start) | {"eval_start_s": float(start)}
        if gain_dare is not None:
            dare = gain_errors(t, g, gain_dare, start)["gain_rel_error_mean"]
            block["gain_rel_error_dare_mean"] = dare
    block |= force_metrics(t, force)
    block["cost"] = quadratic_cost(x, x_d, force, S, R)
    if greedy is not None:
        block |= greedy_metrics(t, greedy[0], x_d, greedy[1], S, R, greedy[2])
    return block
