"""Controllers over rows: one vectorized instance per group of runs with the same parameters.

A batch holds runs whose controller configs may differ in numeric parameters. Runs with the same
config share one instance over their rows (its state is (rows, ...) arrays); a group is a few
array calls per step, whatever its size. Every controller of this package is row-independent (run
b of a batch of B computes what a batch of 1 computes), so run b gets exactly its single-run
result.

The outer loop learns only from the transitions in which the hand pushes at both samples, which
differ per run, so ``OuterGroup.update`` takes a mask of the rows that learn:

- model-based controllers (``LQRController``, ``FixedController``) learn nothing: no call;
- ``CriticController``: one call on all rows, then the rows outside the mask get their state back
  (a snapshot of the (rows, ...) arrays); its sample counters (warm-up, target window) are kept
  per row here, and the policy improvement (35) runs on the rows that are due, the others again
  restored. Bit-identical to the single run, with no loop over runs;
- any other controller: one instance per run (exact, but a Python loop at the outer rate).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from omegaconf import OmegaConf

from admittance_bench.control.outer.critic import CriticController
from admittance_bench.control.outer.fixed import FixedController
from admittance_bench.control.outer.lqr_controller import LQRController
from admittance_bench.control.outer.seeding import run_seeds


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


def _state_arrays(obj: Any, n: int, depth: int = 0) -> list[tuple[Any, str, np.ndarray]]:
    """(owner, attribute, copy) of every (n, ...) array of obj and of its attribute objects."""
    out: list[tuple[Any, str, np.ndarray]] = []
    for name, value in vars(obj).items():
        if isinstance(value, np.ndarray) and value.ndim >= 1 and value.shape[0] == n:
            out.append((obj, name, value.copy()))
        elif (
            depth == 0
            and hasattr(value, "__dict__")
            and type(value).__module__.startswith("admittance_bench")
        ):
            out.extend(_state_arrays(value, n, depth + 1))
    return out


def _restore(snapshot: list[tuple[Any, str, np.ndarray]], rows: np.ndarray) -> None:
    """Put the snapshot's values back into ``rows`` (bool (n,)) of each array."""
    if not rows.any():
        return
    for owner, name, old in snapshot:
        new = getattr(owner, name)
        if new is old or np.array_equal(new, old, equal_nan=True):
            continue
        if not new.flags.writeable:  # replaced by a read-only view: own a copy first
            new = new.copy()
            setattr(owner, name, new)
        new[rows] = old[rows]


class OuterGroup:
    """An outer controller over ``n`` rows, with per-row learning masks (see module doc)."""

    def __init__(self, make: Callable[[], Any], n: int):
        self.n = n
        first = make()
        self.ctrls: list[Any]
        if isinstance(first, LQRController | FixedController):
            self.mode, self.ctrls = "static", [first]
        elif isinstance(first, CriticController):
            self.mode, self.ctrls = "critic", [first]
        else:
            self.mode, self.ctrls = "per_run", [first] + [make() for _ in range(n - 1)]

    def reset(self, seeds: Sequence[int]) -> None:
        """Row i draws what a single run with seed ``seeds[i]`` draws (``reset(1, seed)``)."""
        children = [run_seeds(int(s), 1)[0] for s in seeds]
        if self.mode == "per_run":
            for ctrl, child in zip(self.ctrls, children, strict=True):
                ctrl.reset(1, [child])
        else:
            self.ctrls[0].reset(self.n, children)
        self._samples = np.zeros(self.n, dtype=int)
        self._since = np.zeros(self.n, dtype=int)

    def _cat(self, parts: list[np.ndarray]) -> np.ndarray:
        return parts[0] if len(parts) == 1 else np.concatenate(parts, axis=0)

    def admittance_gain(self, k: int) -> np.ndarray:
        return self._cat([c.admittance_gain(k) for c in self.ctrls])  # (n, 1, 2)

    def act(self, chi: np.ndarray, k: int) -> np.ndarray:
        if self.mode == "per_run":
            return self._cat([c.act(chi[i : i + 1], k) for i, c in enumerate(self.ctrls)])
        return self.ctrls[0].act(chi, k)  # (n, 1)

    def update(
        self, chi: np.ndarray, f: np.ndarray, chi_next: np.ndarray, k: int, mask: np.ndarray
    ) -> None:
        """Learn from (chi, f) -> chi_next in the rows of ``mask`` (n,) bool only."""
        if not mask.any() or self.mode == "static":
            return
        if self.mode == "per_run":
            for i in np.flatnonzero(mask):
                self.ctrls[i].update(chi[i : i + 1], f[i : i + 1], chi_next[i : i + 1], k)
            return
        critic = self.ctrls[0]
        before = _state_arrays(critic, self.n)
        critic._since = -(2**62)  # its own counters never trigger: ours are per row
        critic.update(chi, f, chi_next, k)
        _restore(before, ~mask)
        self._samples += mask
        self._since += mask
        due = mask & (self._since >= critic.window) & (self._samples >= critic.warmup)
        if due.any():
            self._since[due] = 0
            before = _state_arrays(critic, self.n)
            for _ in range(critic.backups):
                critic._improve()
            _restore(before, ~due)

    def diagnostics(self, i: int) -> Any:
        """Row i's diagnostics, as its single run reports them."""
        if self.mode == "per_run":
            ctrl = self.ctrls[i]
            return ctrl.diagnostics() if hasattr(ctrl, "diagnostics") else None
        ctrl = self.ctrls[0]
        return row_of(ctrl.diagnostics(), i, self.n) if hasattr(ctrl, "diagnostics") else None

    def has_diagnostics(self) -> bool:
        return hasattr(self.ctrls[0], "diagnostics")
