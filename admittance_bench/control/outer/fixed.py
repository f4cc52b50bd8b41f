"""A constant admittance f = iota chi (58) with a fixed, hand-chosen gain: the simplest baseline."""

from __future__ import annotations

from typing import Any

import numpy as np

from admittance_bench.control.outer.base import GainController
from admittance_bench.control.outer.common import gain_array
from admittance_bench.control.outer.seeding import Seed, run_seeds
from admittance_bench.control.ranges import arguments


class FixedController(GainController):
    """Args: gain: iota [N/m] of shape (m, n) (e.g. [[iota_x, iota_d]]) or (B, m, n) per run."""

    # the settings ``check_parameters`` derives: the gain (m, n) or (B, m, n), n states, m inputs
    gain: np.ndarray
    n: int
    m: int

    def __init__(self, gain: np.ndarray):
        vars(self).update(self.check_parameters(gain=gain))
        self.n_runs = 0

    @classmethod
    def check_parameters(cls, **params: Any) -> dict[str, Any]:
        """The constructor's settings (``gain``, finite, and its sizes ``n``, ``m``) from its
        parameter, or the ``ConfigError`` naming it; the check before a run calls it without
        building the controller."""
        g = np.asarray(arguments(cls, params)["gain"], dtype=float)
        m, n = g.shape[-2:] if g.ndim >= 2 else (1, g.size)
        return {"gain": gain_array("outer.gain", g, m, n), "n": n, "m": m}

    def reset(self, n_runs: int, seed: Seed) -> None:
        run_seeds(seed, n_runs)  # validates; no random numbers
        self.n_runs = n_runs
        self.iota = np.broadcast_to(self.gain, (n_runs, *self.gain.shape[-2:])).copy()

    def diagnostics(self) -> dict[str, Any]:
        return {"gain_final": self.iota.reshape(self.n_runs, -1).tolist()}
