"""The base of the outer-loop controllers: ``update`` with its mask of learning rows, and the
admittance f = iota chi (58) plus the exploration noise e_k of (42)."""

from __future__ import annotations

from typing import Any

import numpy as np

from admittance_bench.control.outer.common import (
    check_positive,
    check_schedule,
    exploration_scale,
    learning_rows,
)
from admittance_bench.control.outer.seeding import GaussianNoise


def gain_bound(gain_max: float | None, Q: np.ndarray, R: np.ndarray) -> float:
    """``outer.gain_max`` checked, or by default the largest plausible |iota| entry from the cost:
    10 sqrt(lambda_max(Q) / lambda_min(R))."""
    if gain_max is not None:
        return check_positive("outer.gain_max", gain_max)
    scale = np.sqrt(np.linalg.eigvalsh(Q)[-1] / np.linalg.eigvalsh(R)[0])
    return 10.0 * max(float(scale), 1e-12)


def exploration(noise_std: float, noise_halflife: int, noise_floor: float) -> dict[str, Any]:
    """The validated exploration settings of a ``GainController`` (``noise_std``, ``schedule``),
    for its ``check_parameters``."""
    return {
        "noise_std": check_positive("outer.noise_std", noise_std, allow_zero=True),
        "schedule": check_schedule(noise_halflife, noise_floor),
    }


class OuterBase:
    """``update`` of ``OuterController``: checks ``learn`` and hands the learning rows to
    ``_learn`` (None: every row; not called when no row learns)."""

    n_runs: int = 0

    def update(
        self,
        chi: np.ndarray,
        f: np.ndarray,
        chi_next: np.ndarray,
        k: int,
        learn: np.ndarray | None = None,
    ) -> None:
        """Learn from (chi, f) -> chi_next in the rows of ``learn`` (B,) bool (None: all).

        The other rows keep their learning state, counters included, bit for bit.
        """
        rows = learning_rows(learn, self.n_runs)
        self._reached(chi_next)
        if rows is not None and not rows.any():
            return
        self._learn(chi, f, chi_next, k, rows)

    def _reached(self, chi_next: np.ndarray) -> None:
        """The state a transition reached, whether or not a row learns from it."""

    def _configure(self, params: dict[str, Any]) -> None:
        """The settings of the constructor's parameters (its ``locals()``) from the class's
        ``check_parameters``, the checks the pre-run check makes without building it."""
        check = type(self).check_parameters  # type: ignore[attr-defined]
        vars(self).update(check(**{k: v for k, v in params.items() if k != "self"}))
        self.n_runs = 0

    def _learn(
        self, chi: np.ndarray, f: np.ndarray, chi_next: np.ndarray, k: int,
        rows: np.ndarray | None,
    ) -> None:  # fmt: skip
        """One transition in the rows ``rows`` (None: every row); nothing to learn by default."""


class GainController(OuterBase):
    """f_k = iota_k chi_k + e_k: the gain ``iota`` (B, m, n) and, with ``explore``, the noise (42)
    of std ``noise_std`` scaled by the schedule max(noise_floor, 2^(-k / noise_halflife))."""

    iota: np.ndarray
    noise_std: float = 0.0
    schedule: tuple[int, float] = (0, 0.0)
    _noise: GaussianNoise | None = None

    def reset_noise(self, seeds: list[np.random.SeedSequence], m: int) -> None:
        """One noise stream per run (from ``reset``)."""
        self._noise = GaussianNoise(seeds, m, self.noise_std)

    def admittance_gain(self, k: int) -> np.ndarray:
        return self.iota.copy()

    def _acting_gain(self, k: int) -> np.ndarray:
        """The gain applied at sample k (B, m, n)."""
        return self.iota

    def act(self, chi: np.ndarray, k: int) -> np.ndarray:
        if self._noise is None:
            return np.einsum("bmn,bn->bm", self._acting_gain(k), chi)
        noise = self._noise.draw()
        if self.schedule[0]:
            noise = exploration_scale(k, *self.schedule) * noise
        return np.einsum("bmn,bn->bm", self._acting_gain(k), chi) + noise
