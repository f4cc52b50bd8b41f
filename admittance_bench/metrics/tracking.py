"""Metrics of the inner-loop comparison, paper Sec. IV-A (Figs. 6-12): ``tracking.<c>``.

Pure functions, arrays in, numbers out. Every error metric is computed over the evaluation window
[eval_start_s, end] of the episode, so that the transient before it is excluded. RMS and mean are
sample averages (the experiments sample at a fixed period).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from admittance_bench.metrics._checks import MetricsInputError, as_series, as_time, window_mask
from admittance_bench.metrics._stats import rms


def tracking_error(
    time: np.ndarray, q_d: np.ndarray, q: np.ndarray, eval_start_s: float
) -> dict[str, float]:
    """Tracking error of the tested joint over the evaluation window (Figs. 6-7).

    Args:
        time: sample times [s], (T,), strictly increasing.
        q_d: desired joint angle [rad], (T,).
        q: measured joint angle [rad], (T,).
        eval_start_s: start of the evaluation window [s], within [time[0], time[-1]].

    Returns:
        ``max_abs_error_rad``: max |q_d - q| [rad] over the window (the paper's "error bound");
        ``rms_error_rad``: sqrt(mean((q_d - q)^2)) [rad] over the window;
        ``eval_start_s``: the window start [s], echoed.
    """
    t = as_time(time)
    error = as_series("q_d", q_d, len(t)) - as_series("q", q, len(t))
    return joint_error_metrics(t, error, eval_start_s)


def joint_error_metrics(
    time: np.ndarray, joint_error: np.ndarray, eval_start_s: float
) -> dict[str, float]:
    """Same as :func:`tracking_error`, from the error series e = q_d - q [rad], (T,), directly."""
    t = as_time(time)
    e = as_series("joint_error", joint_error, len(t))[window_mask(t, eval_start_s)]
    return {
        "max_abs_error_rad": float(np.max(np.abs(e))),
        "rms_error_rad": rms(e),
        "eval_start_s": float(eval_start_s),
    }


def approximation_error(
    time: np.ndarray, F: np.ndarray, F_hat: np.ndarray, eval_start_s: float
) -> dict[str, float]:
    """Approximation error e_F = F - F_hat [N m] of the network over the window (Figs. 8-10).

    F is the true feedforward of the tested joint (eq. (61), from inverse dynamics) and F_hat the
    network's output W^T S(Z). The paper reports signed values ("the average approximation error
    is about -0.5", "the largest ... about -0.8 around 14.8 s"), so the signed mean and the signed
    value at the largest magnitude are given beside the magnitudes.

    Args:
        time: sample times [s], (T,).
        F: true feedforward [N m], (T,).
        F_hat: approximated feedforward [N m], (T,).
        eval_start_s: start of the evaluation window [s].

    Returns:
        ``approx_error_mean``: mean(F - F_hat) [N m], signed;
        ``approx_error_max_abs``: max |F - F_hat| [N m];
        ``approx_error_at_max_abs``: F - F_hat [N m] at the sample of largest magnitude, signed;
        ``approx_error_time_at_max_abs_s``: the time [s] of that sample;
        ``approx_error_mean_abs``: mean |F - F_hat| [N m];
        ``approx_error_rms``: sqrt(mean((F - F_hat)^2)) [N m].
    """
    t = as_time(time)
    error = as_series("F", F, len(t)) - as_series("F_hat", F_hat, len(t))
    inside = window_mask(t, eval_start_s)
    e, t_in = error[inside], t[inside]
    if not np.all(np.isfinite(e)):
        nan = float("nan")
        at_max, t_max = nan, nan
    else:
        i_max = int(np.argmax(np.abs(e)))
        at_max, t_max = float(e[i_max]), float(t_in[i_max])
    return {
        "approx_error_mean": float(np.mean(e)),
        "approx_error_max_abs": float(np.max(np.abs(e))),
        "approx_error_at_max_abs": at_max,
        "approx_error_time_at_max_abs_s": t_max,
        "approx_error_mean_abs": float(np.mean(np.abs(e))),
        "approx_error_rms": rms(e),
    }


def node_counts(nodes_initial: int, nodes_added: int, nodes_pruned: int) -> dict[str, int]:
    """Node bookkeeping of the (P)RBFNN: ``nodes_initial/added/pruned/final`` [count].

    ``nodes_final = nodes_initial + nodes_added - nodes_pruned`` (paper: 256 + 30 - 123 = 163).
    Counts come from the controller's diagnostics; a node series cannot separate additions from
    prunings that happen in the same step, so they are not derived from it.
    """
    counts = {
        "nodes_initial": nodes_initial,
        "nodes_added": nodes_added,
        "nodes_pruned": nodes_pruned,
    }
    for key, value in counts.items():
        if isinstance(value, bool) or int(value) != value or value < 0:
            raise MetricsInputError(f"{key} = {value!r}: must be an integer >= 0")
    final = int(nodes_initial) + int(nodes_added) - int(nodes_pruned)
    if final < 0:
        raise MetricsInputError(
            f"nodes_pruned = {nodes_pruned!r}: cannot exceed nodes_initial + nodes_added "
            f"= {int(nodes_initial) + int(nodes_added)}"
        )
    return {key: int(value) for key, value in counts.items()} | {"nodes_final": final}


def tracking_block(
    time: np.ndarray,
    q_d: np.ndarray,
    q: np.ndarray,
    F: np.ndarray,
    F_hat: np.ndarray,
    eval_start_s: float,
    nodes_initial: int,
    nodes_added: int,
    nodes_pruned: int,
    controller_us_per_step: float,
) -> dict[str, Any]:
    """The whole ``tracking.<c>`` block of ``metrics.json`` for one inner controller.

    Shapes and units as in :func:`tracking_error` and :func:`approximation_error`;
    ``controller_us_per_step`` [us] is measured by the caller.
    """
    return (
        tracking_error(time, q_d, q, eval_start_s)
        | approximation_error(time, F, F_hat, eval_start_s)
        | node_counts(nodes_initial, nodes_added, nodes_pruned)
        | {"controller_us_per_step": float(controller_us_per_step)}
    )
