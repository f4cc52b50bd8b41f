"""Summary statistics of the metric functions that need care in floating point."""

from __future__ import annotations

import numpy as np


def rms(values: np.ndarray) -> float:
    """sqrt(mean(x²)) of a non-empty (T,) series, scaled by max |x| first, so that tiny values
    (|x| < 1e-154, whose squares are subnormal) and huge ones (> 1e154) keep their precision;
    rms <= max |x| then holds to rounding."""
    peak = float(np.max(np.abs(values)))
    if peak == 0.0 or not np.isfinite(peak):
        return peak
    return peak * float(np.sqrt(np.mean(np.square(values / peak))))
