"""A constant admittance f = iota chi (58) with a fixed, hand-chosen gain: the simplest baseline."""

from __future__ import annotations

from typing import Any

import numpy as np

from admittance_bench.control.outer.base import GainController
from admittance_bench.control.outer.common import gain_array
from admittance_bench.control.outer.seeding import Seed, run_seeds


class FixedController(GainController):
    """Args: gain: iota [N/m] of shape (m, n) (e.g. [[iota_x, iota_d]]) or (B, m, n) per run."""

    def __init__(self, gain: np.ndarray):
        g = np.asarray(gain, dtype=float)
        shape = g.shape[-2:] if g.ndim >= 2 else (1, g.size)
        self.gain = gain_array("outer.gain", g, *shape)
        self.n_runs = 0

    def reset(self, n_runs: int, seed: Seed) -> None:
        run_seeds(seed, n_runs)  # validates; no random numbers
        self.n_runs = n_runs
        self.iota = np.broadcast_to(self.gain, (n_runs, *self.gain.shape[-2:])).copy()

    def diagnostics(self) -> dict[str, Any]:
        return {"gain_final": self.iota.reshape(self.n_runs, -1).tolist()}
