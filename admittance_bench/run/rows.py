"""Controllers over rows: one vectorized instance per group of runs with the same parameters.

A batch holds runs whose controller configs may differ in numeric parameters. Runs with the same
config (``key_of``) share one instance over their rows (``group_rows``; its state is (rows, ...)
arrays); a group is a few array calls per step, whatever its size. Every controller is
row-independent (row b of B computes what a batch of one computes), so run b gets exactly its
single-run result; ``row_of`` cuts a run's part out of a group's diagnostics.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

import numpy as np
from omegaconf import OmegaConf


def key_of(node: Any) -> str:
    """A config node as a canonical string: runs with equal keys share a controller instance."""
    value = OmegaConf.to_container(node, resolve=True) if OmegaConf.is_config(node) else node
    return json.dumps(value, sort_keys=True, default=str)


def group_rows(keys: Sequence[Any]) -> list[tuple[Any, np.ndarray]]:
    """Rows with equal keys, in first-seen order: [(key, rows (n_g,) int), ...]."""
    order: list[Any] = []
    rows: list[list[int]] = []
    for i, key in enumerate(keys):
        if key in order:
            rows[order.index(key)].append(i)
        else:
            order.append(key)
            rows.append([i])
    return [(key, np.asarray(r, dtype=int)) for key, r in zip(order, rows, strict=True)]


def row_of(value: Any, i: int, n: int) -> Any:
    """Run i's part of a per-run diagnostic of n runs, shaped as a batch of one would give it."""
    if isinstance(value, np.ndarray) and value.ndim >= 1 and value.shape[0] == n:
        return value[i : i + 1].copy()
    if isinstance(value, list) and len(value) == n:
        return [value[i]]
    if isinstance(value, dict):
        return {k: row_of(v, i, n) for k, v in value.items()}
    return value


class Rows:
    """A controller over some rows of B: ``sel`` indexes them (a slice when they are all rows),
    ``take(a)`` is a's part for it (a itself if all)."""

    def __init__(self, rows: np.ndarray, n: int, ctrl: Any):
        self.rows, self.ctrl = rows, ctrl
        self.whole = rows.size == n and bool((rows == np.arange(n)).all())
        self.sel: slice | np.ndarray = slice(None) if self.whole else rows

    def take(self, a: np.ndarray) -> np.ndarray:
        return a if self.whole else a[self.rows]

    def index(self, b: int) -> int:
        """Row b's index within the group's rows."""
        return int(np.flatnonzero(self.rows == b)[0])


def serving(groups: Sequence[Rows], b: int) -> tuple[Rows, int]:
    """The group that serves row b, and b's index within it."""
    g = next(g for g in groups if b in g.rows)
    return g, g.index(b)


def diag_int(diag: dict[str, Any], key: str) -> int:
    """An integer diagnostic of one run (0 when the controller has none)."""
    return int(np.asarray(diag.get(key, 0)).reshape(-1)[0])
