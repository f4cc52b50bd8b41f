"""Metrics of the seven-joint interaction tasks: ``tracking.<inner>`` over all seven joints and
``task.<stack>``, the task's own numbers. Pure functions, series in, numbers out.
"""

# ``seven_joint_tracking`` gives full_stack's ``tracking`` keys over the arm: the errors are
# pooled over the seven joints (max and RMS of q_r − q and F − F̂ over every joint and sample of
# the window), with the per-joint RMS beside them (``rms_error_rad_per_joint``).
#
# ``task_block`` (the contact task; the keys of ``wipe`` also for ``press3d``, whose path is held):
# ``normal_force_error_rms_N`` (the normal force against the admittance's target f* [N]),
# ``path_error_rms_m`` (the hand's distance from the path reference within the surface plane [m]),
# ``contact_loss_fraction`` (samples without contact force), ``force_peak_abs_N`` (the largest
# magnitude of the contact force on the hand, normal plus friction [N]), ``force_mean_N`` (the
# mean normal force, signed: < 0 pushes the hand back), each over the window [eval_start_s, end].

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from admittance_bench.metrics._checks import as_time, window_mask
from admittance_bench.metrics.tracking import node_counts


def _rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(a))))


def seven_joint_tracking(
    time: np.ndarray, q_r: np.ndarray, q: np.ndarray, F: np.ndarray, F_hat: np.ndarray,
    eval_start_s: float, nodes_initial: int, nodes_added: int, nodes_pruned: int,
    controller_us_per_step: float | None,
) -> dict[str, Any]:  # fmt: skip
    """``tracking.<c>`` over seven joints: time (T,) [s], q_r, q (T, 7) [rad], F, F_hat (T, 7)
    [N m]; ``controller_us_per_step`` [us] or None (not recorded)."""
    inside = window_mask(as_time(time), eval_start_s)
    e = (np.asarray(q_r) - np.asarray(q))[inside]  # (T_w, 7)
    e_f = (np.asarray(F) - np.asarray(F_hat))[inside]
    flat = e_f.ravel()
    at = int(np.argmax(np.abs(flat))) if np.all(np.isfinite(flat)) else -1
    return (
        {
            "max_abs_error_rad": float(np.max(np.abs(e))),
            "rms_error_rad": _rms(e),
            "rms_error_rad_per_joint": [_rms(e[:, i]) for i in range(e.shape[1])],
            "eval_start_s": float(eval_start_s),
            "approx_error_mean": float(np.mean(e_f)),
            "approx_error_max_abs": float(np.max(np.abs(e_f))),
            "approx_error_at_max_abs": float(flat[at]) if at >= 0 else float("nan"),
            "approx_error_mean_abs": float(np.mean(np.abs(e_f))),
            "approx_error_rms": _rms(e_f),
        }
        | node_counts(nodes_initial, nodes_added, nodes_pruned)
        | {
            "controller_us_per_step": (
                None if controller_us_per_step is None else float(controller_us_per_step)
            )
        }
    )


def task_block(series: Mapping[str, np.ndarray], eval_start_s: float) -> dict[str, float]:
    """``task.<stack>`` from one stack's series (``run.interaction.SERIES``) of one run."""
    inside = window_mask(as_time(series["time"]), eval_start_s)
    f_n = np.asarray(series["force_N"])[inside]
    target = np.asarray(series["force_target_N"])[inside]
    n = np.asarray(series["surface_normal"])[inside]  # (T_w, 3)
    e = (np.asarray(series["hand_pos"]) - np.asarray(series["path_ref"]))[inside]
    tangential = e - np.sum(e * n, axis=1, keepdims=True) * n
    contact = np.asarray(series["force_vec_N"]) + np.asarray(series["friction_vec_N"])
    return {
        "normal_force_error_rms_N": _rms(f_n - target),
        "path_error_rms_m": _rms(np.linalg.norm(tangential, axis=1)),
        "contact_loss_fraction": float(np.mean(f_n >= 0.0)),
        "force_peak_abs_N": float(np.max(np.linalg.norm(contact[inside], axis=1))),
        "force_mean_N": float(np.mean(f_n)),
    }
