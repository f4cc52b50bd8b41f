"""The small interfaces every controller implements, so that users can plug in their own.

Every array carries a leading batch axis B of independent runs. Controllers own their learning
state (weights, covariances, node sets) as arrays with that axis; they never touch MuJoCo state.

Outer loop (paper Sec. III-A to III-C). The augmented state is chi_k = [x_k, x_d,k] (shape (B, 2)),
the "control input" of the LQR problem is the interaction force f_k (shape (B, 1)), and the
admittance model is f = iota chi (eq. (58)) with iota of shape (B, 1, 2).

Inner loop (paper Sec. III-D). Joint-space arrays are (B, n) for the n active joints.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class OuterController(Protocol):
    """Admittance adaptation: chooses the interaction force from chi and learns from transitions.

    Per sample k (non-decreasing): ``admittance_gain(k)`` / ``act(chi_k, k)``, then
    ``update(chi_k, f_k, chi_{k+1}, k, learn)`` with the f_k actually applied. ``chi_next`` is the
    state the transition reached; the runner may then reset chi (e.g. restart x_d) before the next
    act.
    The x_r of the admittance model comes from ``admittance.modified_reference``.
    Implementations: ``admittance_bench.control.outer`` (lqr, critic, fixed, identified).
    """

    def reset(
        self,
        n_runs: int,
        seed: int | np.random.SeedSequence | Sequence[int | np.random.SeedSequence],
    ) -> None:
        """Start B = n_runs independent runs; every random source is drawn from ``seed``.

        An int or SeedSequence is split into n_runs children (``outer.seeding.run_seeds``, the
        ``SeedSequence.spawn`` children); a sequence of n_runs seeds gives each run its own, so
        run b of ``reset(B, s)`` equals ``reset(1, [run_seeds(s, B)[b]])``.
        """

    def admittance_gain(self, k: int) -> np.ndarray:
        """Current admittance gain iota, eq. (58), without exploration. (B, 1, 2)"""

    def act(self, chi: np.ndarray, k: int) -> np.ndarray:
        """Force f_k [N] to apply at sample k: iota chi_k plus any exploration noise. (B, 1)"""

    def update(
        self,
        chi: np.ndarray,
        f: np.ndarray,
        chi_next: np.ndarray,
        k: int,
        learn: np.ndarray | None = None,
    ) -> None:
        """Learn from the transition (chi_k, f_k) -> chi_{k+1} in the rows of ``learn``.

        ``learn`` (B,) bool marks the rows that learn from this transition (e.g. only while in
        contact, not across a restart of x_d, not in a diverged row); None means every row. A
        row outside the mask keeps its learning state (estimates, sample counters, gain) bit for
        bit as if the call had not been made, so B masked rows equal B single runs fed only
        their own transitions. Model-based controllers ignore the transition.
        """

    def diagnostics(self) -> dict[str, Any]:
        """Counters and summaries for metrics.json (e.g. how often a safeguard acted)."""


@dataclass(frozen=True)
class InnerTelemetry:
    """What the experiment loops read from an inner controller after a ``torque`` call.

    ``kp`` forms the paper's alpha-dot = q_r'' + K_p (q_r' - q') for the true F of the metrics;
    the others are None for a controller without them.
    """

    kp: np.ndarray  # K_p [1/s] (n,) or (B, n)
    estimate: np.ndarray | None = None  # the last estimate F-hat [N m] (B, n)
    weights: np.ndarray | None = None  # network weights (B, N, n)
    nodes: np.ndarray | None = None  # active nodes (B,) int


@runtime_checkable
class InnerController(Protocol):
    """Joint torque loop: tracks q_r(t) from CLIK."""

    def reset(self, n_runs: int, seed: int | np.random.SeedSequence) -> None:
        """Start B = n_runs independent runs."""

    def torque(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        q_r: np.ndarray,
        dq_r: np.ndarray,
        ddq_r: np.ndarray,
        tau_e: np.ndarray,
        dt: float,
    ) -> np.ndarray:
        """Joint torques [N m] (B, n) for this control step; adaptive laws integrate over dt [s].

        ``tau_e`` = J^T f_e is the measured interaction torque that the law compensates (eq. (61)).
        """

    def telemetry(self) -> InnerTelemetry:
        """Gains, the last estimate, weights and node counts (after the last ``torque``)."""

    def diagnostics(self) -> dict[str, Any]:
        """Node counts, weight norms, ... for metrics.json and the recording."""
