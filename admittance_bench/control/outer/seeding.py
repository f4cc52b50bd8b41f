"""Per-run random streams: run b of a batch draws exactly what a single run with its seed draws.

``run_seeds(seed, n)`` derives n independent child seeds (``SeedSequence.spawn`` semantics, but
pure: calling it twice gives the same children). A controller reset with a list of child seeds uses
them as they are, so ``reset(1, [run_seeds(s, n)[b]])`` reproduces run b of ``reset(n, s)``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from admittance_bench.errors import invalid

Seed = int | np.random.SeedSequence | Sequence[int | np.random.SeedSequence]


def _as_seed_sequence(seed: int | np.random.SeedSequence) -> np.random.SeedSequence:
    if isinstance(seed, np.random.SeedSequence):
        return seed
    if isinstance(seed, int | np.integer) and not isinstance(seed, bool) and seed >= 0:
        return np.random.SeedSequence(int(seed))
    raise invalid("seed", seed, "an integer >= 0 or a SeedSequence")


def run_seeds(seed: Seed, n_runs: int) -> list[np.random.SeedSequence]:
    """n_runs child seeds of ``seed``; a sequence of n_runs seeds is returned as given."""
    if not (isinstance(n_runs, int | np.integer) and n_runs >= 1):
        raise invalid("n_runs", n_runs, "an integer >= 1")
    if isinstance(seed, Sequence):
        if len(seed) != n_runs:
            raise invalid("len(seed)", len(seed), f"n_runs = {n_runs} per-run seeds")
        return [_as_seed_sequence(s) for s in seed]
    root = _as_seed_sequence(seed)
    return [
        np.random.SeedSequence(
            root.entropy, spawn_key=(*root.spawn_key, i), pool_size=root.pool_size
        )
        for i in range(int(n_runs))
    ]


class GaussianNoise:
    """Zero-mean white Gaussian noise (42), one independent stream per run, drawn in blocks.

    ``draw()`` returns (B, dim) samples with standard deviation ``std``; a block of draws per run
    consumes the generator exactly like one draw per step, so the stream does not depend on B.
    """

    def __init__(self, seeds: list[np.random.SeedSequence], dim: int, std: float, block: int = 256):
        self._rngs = [np.random.default_rng(s) for s in seeds]
        self._dim, self._std, self._block = dim, float(std), block
        self._buf = np.empty((len(seeds), 0, dim))
        self._pos = 0

    def draw(self) -> np.ndarray:
        if self._pos == self._buf.shape[1]:
            self._buf = np.stack([r.standard_normal((self._block, self._dim)) for r in self._rngs])
            self._pos = 0
        out = self._std * self._buf[:, self._pos, :]
        self._pos += 1
        return out


def child_seed(seed: np.random.SeedSequence, index: int) -> np.random.SeedSequence:
    """The index-th child of ``seed`` (what ``seed.spawn`` would give), without mutating it."""
    return run_seeds(seed, index + 1)[index]
