"""Input checks shared by the metric functions: shapes, the time axis and the evaluation window."""

from __future__ import annotations

import numpy as np

from admittance_bench.errors import AdmittanceBenchError


class MetricsInputError(AdmittanceBenchError, ValueError):
    """Arrays handed to a metric function are inconsistent: the message names the argument."""


def as_series(name: str, values: object, length: int | None = None) -> np.ndarray:
    """``values`` as a float array of shape (T,); ``length`` T is checked when given."""
    arr = np.asarray(values, dtype=float)
    if arr.ndim != 1:
        raise MetricsInputError(f"{name} has shape {arr.shape}: a 1-D time series (T,) is required")
    if arr.shape[0] == 0:
        raise MetricsInputError(f"{name} is empty: at least one sample is required")
    if length is not None and arr.shape[0] != length:
        raise MetricsInputError(
            f"{name} has {arr.shape[0]} samples: it must match the time axis ({length} samples)"
        )
    return arr


def as_gain_series(name: str, values: object, length: int) -> np.ndarray:
    """An admittance gain series iota, shape (K, 2) or (K, 1, 2), as (K, 2)."""
    arr = np.asarray(values, dtype=float)
    if arr.ndim == 3 and arr.shape[1] == 1:
        arr = arr[:, 0, :]
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise MetricsInputError(f"{name} has shape {arr.shape}: (K, 2) or (K, 1, 2) is required")
    if arr.shape[0] != length:
        raise MetricsInputError(
            f"{name} has {arr.shape[0]} samples: it must match the time axis ({length} samples)"
        )
    return arr


def as_time(time: object) -> np.ndarray:
    """The time axis [s], shape (T,), finite and strictly increasing."""
    t = as_series("time", time)
    if not np.all(np.isfinite(t)):
        raise MetricsInputError("time has non-finite entries: a finite time axis [s] is required")
    if t.shape[0] > 1 and not np.all(np.diff(t) > 0):
        raise MetricsInputError("time is not strictly increasing: sample times [s] must increase")
    return t


def window_mask(time: np.ndarray, eval_start_s: float) -> np.ndarray:
    """Boolean mask (T,) of the evaluation window [eval_start_s, end] on ``time`` [s].

    ``eval_start_s`` must lie within [time[0], time[-1]] so that the window holds >= 1 sample.
    A sample within 1e-9 (relative) below the start counts as inside: sample times built as
    ``k * dt`` are off by rounding.
    """
    start = float(eval_start_s)
    if not np.isfinite(start) or start < time[0] or start > time[-1]:
        raise MetricsInputError(
            f"eval_start_s = {eval_start_s!r}: must lie within the episode "
            f"[{time[0]:g}, {time[-1]:g}] s"
        )
    return time >= start - 1e-9 * max(1.0, abs(start))
