"""A constant admittance f = iota chi (58) with a fixed, hand-chosen gain: the simplest baseline."""

from __future__ import annotations

from typing import Any

import numpy as np

from admittance_bench.control.outer.common import gain_array, learning_rows
from admittance_bench.control.outer.seeding import Seed, run_seeds


class FixedController:
    """Args: gain: iota [N/m] of shape (m, n) (e.g. [[iota_x, iota_d]]) or (B, m, n) per run."""

    def __init__(self, gain: np.ndarray):
        g = np.asarray(gain, dtype=float)
        shape = g.shape[-2:] if g.ndim >= 2 else (1, g.size)
        self.gain = gain_array("outer.gain", g, *shape)
        self.n_runs = 0

    def reset(self, n_runs: int, seed: Seed) -> None:
        run_seeds(seed, n_runs)  # validates; no random numbers
        self.n_runs = n_runs
        self._iota = np.broadcast_to(self.gain, (n_runs, *self.gain.shape[-2:])).copy()

    def admittance_gain(self, k: int) -> np.ndarray:
        return self._iota.copy()

    def act(self, chi: np.ndarray, k: int) -> np.ndarray:
        return np.einsum("bmn,bn->bm", self._iota, chi)

    def update(
        self,
        chi: np.ndarray,
        f: np.ndarray,
        chi_next: np.ndarray,
        k: int,
        learn: np.ndarray | None = None,
    ) -> None:
        """Nothing to learn. (``learn`` is checked, then ignored)."""
        learning_rows(learn, self.n_runs)

    def diagnostics(self) -> dict[str, Any]:
        return {"gain_final": self._iota.reshape(self.n_runs, -1).tolist()}
