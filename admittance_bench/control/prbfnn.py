"""PRBFNN: the paper's dynamic RBFNN learning framework, eqs. (13)–(16) and (75), Sec. II-D-2."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from admittance_bench.control import rbf_kernels
from admittance_bench.control.ranges import Range, real
from admittance_bench.control.rbfnn import (
    DEFAULT_Z_HIGH,
    DEFAULT_Z_LOW,
    PAPER_KP,
    PAPER_KV,
    RbfnnController,
)
from admittance_bench.errors import invalid


class PrbfnnController(RbfnnController):
    """Adaptive RBFNN with node pruning (75) and adding (13)–(16); an ``InnerController``.

    The law and the weight update are those of ``RbfnnController`` (61)–(63); after each weight step
    the node set adapts, per run, in this order:

    1. Pruning, (75) ("discard the nodes whose activation stays below π"). Each node keeps the
    running
       maximum of its activation S_i over its current window and the window's age. A window lasts
       ``prune_window_s`` from the node's creation (t = 0 for the lattice). At its end a node whose
       maximum activation stayed below π (``prune_threshold``) is discarded (slot freed, weight
       zeroed); a node that reached π starts a new window (``prune_repeat=True``) or is kept for
       good
       (``prune_repeat=False``). The lattice nodes share their windows; an added node has its own.
    2. Adding, (13)–(16). Δ̄ is the mean of the m' = ``n_closest`` active centres nearest the input
    u
       (14). If ‖u − Δ̄‖ > μ (``add_threshold``; the OCR prints "Δ̄ > μ" in (15), read here as the
       input's distance from Δ̄; with m' = 1 this is "u farther than μ from every centre"), one node
       is added at θ_e = Δ̄ + γ (u − Δ̄) (13, the OCR's ‖·‖ read as the vector difference, which
       puts
       the node on the segment from Δ̄ to the input), σ_e = σ of the nearest node, W_e = 0 (16). At
       most one node per run per step; with no free slot nothing is added and ``adds_refused``
       counts
       it. If every node has been pruned, the new node is placed at u.

    All distances, μ and σ are in the normalized input coordinates of ``RbfnnController``
    (the lattice box is [0, 1]^L). Node sets differ per run: the state is a padded array of
    ``max_nodes`` slots with an active mask (R, N_max), one row per network (R = B, or B k with
    ``networks="per_joint"``: each joint's network adds and prunes its own nodes).
    """

    RANGES: ClassVar[dict[str, Range]] = {
        **RbfnnController.RANGES,
        "prune_threshold": Range(lambda v: real(v) and v > 0, "a number pi > 0"),
        "gamma": Range(lambda v: real(v) and 0 < v < 1, "0 < gamma < 1"),
    }
    # the settings ``check_parameters`` derives, beside those of ``RbfnnController``
    prune_threshold: float
    prune_window_s: float
    prune_repeat: bool
    gamma: float
    n_closest: int
    _capacity: int
    add_threshold: float

    def __init__(
        self,
        kp: Sequence[float] = PAPER_KP,
        kv: Sequence[float] = PAPER_KV,
        z_low: Sequence[float] | Sequence[Sequence[float]] = DEFAULT_Z_LOW,
        z_high: Sequence[float] | Sequence[Sequence[float]] = DEFAULT_Z_HIGH,
        nodes_initial: int = 256,
        nn_joints: Sequence[int] | Sequence[str] | None = None,
        joints: Sequence[str] | None = None,
        width: float | None = None,
        learning_rate: float = 0.01,
        gain_inverse: bool = False,
        sigma_modification: float = 0.015,
        initial_weight: float = 0.0,
        networks: str = "shared",
        nodes_per_joint: int = 81,
        prune_threshold: float = 0.1,
        prune_window_s: float = 10.0,
        prune_repeat: bool = True,
        gamma: float = 0.5,
        add_threshold: float | None = None,
        n_closest: int = 1,
        max_nodes: int | None = None,
    ) -> None:
        """The parameters of ``RbfnnController``, plus: ``prune_threshold`` π of (75);
        ``prune_window_s`` [s]; ``prune_repeat``; ``gamma`` γ ∈ (0, 1) and ``add_threshold`` μ
        (normalized units; default half the lattice spacing) of (13), (15); ``n_closest`` m' of
        (14); ``max_nodes`` slot capacity per network (default 1.5 × its lattice nodes)."""
        params = {k: v for k, v in locals().items() if k != "self"}
        vars(self).update(self.check_parameters(**params))
        self.reset(1, 0)
        # the structure rules' parameters, as the compiled ``adapt`` takes them
        self._rule = np.zeros(rbf_kernels.RULE_SIZE)
        self._rule[rbf_kernels.WINDOW_S] = self.prune_window_s
        self._rule[rbf_kernels.PRUNE_THRESHOLD] = self.prune_threshold
        self._rule[rbf_kernels.REPEAT] = 1.0 if self.prune_repeat else 0.0
        self._rule[rbf_kernels.N_CLOSEST] = self.n_closest
        self._rule[rbf_kernels.ADD_THRESHOLD] = self.add_threshold
        self._rule[rbf_kernels.GAMMA] = self.gamma
        self._rule[rbf_kernels.WIDTH0] = self.width

    @classmethod
    def _settings(cls, p: dict[str, Any]) -> dict[str, Any]:
        """The structure rules' settings, then those of ``RbfnnController``, the slot capacity
        and the adding threshold (in the order the constructor has always checked them)."""
        cls.RANGES["prune_threshold"].check("inner.prune_threshold", p["prune_threshold"])
        if not p["prune_window_s"] > 0:
            raise invalid("inner.prune_window_s", p["prune_window_s"], "a window > 0 [s]")
        cls.RANGES["gamma"].check("inner.gamma", p["gamma"])
        n_closest = p["n_closest"]
        if isinstance(n_closest, bool) or int(n_closest) != n_closest or n_closest < 1:
            raise invalid("inner.n_closest", n_closest, "an integer >= 1")
        out = super()._settings(p)
        nodes_initial, max_nodes = out["nodes_initial"], p["max_nodes"]
        cap = (3 * nodes_initial) // 2 if max_nodes is None else max_nodes
        if isinstance(cap, bool) or int(cap) != cap or cap < nodes_initial:
            raise invalid(
                "inner.max_nodes",
                max_nodes,
                f"an integer >= nodes_initial={nodes_initial} (the lattice's nodes)",
            )
        add = p["add_threshold"]
        add_threshold = 0.5 * out["spacing"] if add is None else float(add)
        if not add_threshold > 0:
            raise invalid("inner.add_threshold", add, "a number > 0")
        return {
            **out, "prune_threshold": float(p["prune_threshold"]),
            "prune_window_s": float(p["prune_window_s"]), "prune_repeat": bool(p["prune_repeat"]),
            "gamma": float(p["gamma"]), "n_closest": int(n_closest), "_capacity": int(cap),
            "add_threshold": add_threshold,
        }  # fmt: skip

    def capacity(self) -> int:
        return self._capacity

    def reset(self, n_runs: int, seed: int | np.random.SeedSequence = 0) -> None:
        """Start B = n_runs runs from the lattice (deterministic: ``seed`` unused)."""
        super().reset(n_runs, seed)
        b = self.widths.shape[0]  # network rows R
        # rows of one array each, as the kernels take them (rbf_kernels: MAX, AGE; ADDED, ...)
        self._window = np.zeros((2, *self.widths.shape))
        self.window_max = self._window[rbf_kernels.MAX]  # (R, N_max) max S_i in the window
        self.window_age = self._window[rbf_kernels.AGE]  # (R, N_max) [s]; inf: never again
        self._counters = np.zeros((4, b), dtype=np.int64)
        self.nodes_added = self._counters[rbf_kernels.ADDED]  # (R,) int, per network
        self.nodes_pruned = self._counters[rbf_kernels.PRUNED]
        self.adds_refused = self._counters[rbf_kernels.REFUSED]
        self._count = self._counters[rbf_kernels.COUNT]  # (R,) int, kept current by the kernels
        self._count[:] = self.active.sum(axis=1)

    def _after_update(self, u: np.ndarray, s: np.ndarray, d2: np.ndarray, dt: float) -> None:
        """Prune (75), then add (13)–(16) (compiled: ``rbf_kernels.prune`` and ``add``)."""
        rbf_kernels.adapt(
            np.ascontiguousarray(u, dtype=float), s, d2, dt, self._net, self._window,
            self._counters, self._rule,
        )  # fmt: skip

    def _joint_step(self, arm: tuple, step: float, decay: float, out: tuple, dt: float) -> None:
        """The per-joint law, pruning and adding in one compiled pass per network
        (``rbf_kernels.joint_adapt_step``: the same bits as the law, then ``adapt``)."""
        rbf_kernels.joint_adapt_step(
            arm, self._law, self._net, step, decay, out, dt, self._window, self._counters,
            self._rule,
        )  # fmt: skip

    def node_count(self) -> np.ndarray:
        """Active nodes per run, all its networks together (B,) int."""
        return self._per_run(self._count)

    def _per_run(self, counter: np.ndarray) -> np.ndarray:
        """A per-network counter (R,) summed over each run's networks (B,) (a copy)."""
        return self.per_network(counter).sum(axis=1) if self.per_joint else counter.copy()

    def diagnostics(self) -> dict[str, Any]:
        """Per-run values are (B,) arrays over all the run's networks; ``nodes_final`` =
        initial − pruned + added."""
        out = super().diagnostics()
        out.update(
            nodes_added=self._per_run(self.nodes_added),
            nodes_pruned=self._per_run(self.nodes_pruned),
            adds_refused=self._per_run(self.adds_refused),
        )
        return out
