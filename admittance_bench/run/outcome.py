"""How a loop stopped one run: one typed value for a divergence, an interruption or a bug.

A loop returns a ``Stopped`` for every run it could not finish, with what it recorded until the
stop; the part that called it adds the series and metrics of the episodes finished before it
(``after``), and the app writes the run's files from it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from admittance_bench.errors import DivergenceError
from admittance_bench.run import status


@dataclass
class Stopped:
    """One run stopped by ``error`` (a ``DivergenceError``, the interruption, or the bug) in
    ``episode`` (None: outside a loop), at outer sample ``step`` and time ``time_s`` (None: while
    settling), with its ``series`` up to there and the ``metrics`` blocks finished before it."""

    error: BaseException
    episode: str | None = None
    series: dict[str, np.ndarray] = field(default_factory=dict)
    step: int | None = None
    time_s: float | None = None
    metrics: dict[str, Any] = field(default_factory=dict)

    @property
    def status(self) -> str:
        """diverged, interrupted or failed."""
        return status.status_of(self.error)

    @property
    def reason(self) -> str:
        return str(self.error)

    @property
    def location(self) -> dict[str, Any]:
        """{"episode", "step", "time_s"}: what is known of where it stopped."""
        at = {"episode": self.episode, "step": self.step, "time_s": self.time_s}
        return {k: v for k, v in at.items() if v is not None}

    def after(
        self, earlier: Mapping[str, np.ndarray] | None = None,
        metrics: Mapping[str, Any] | None = None,
    ) -> Stopped:  # fmt: skip
        """This stop with the ``earlier`` episodes' series and finished ``metrics`` blocks added
        (the stopped loop's own series and blocks win on a shared name)."""
        return replace(
            self,
            series={**(earlier or {}), **self.series},
            metrics={**(metrics or {}), **self.metrics},
        )


def diverged(reason: str, episode: str, **record: Any) -> Stopped:
    """A run that crossed a bound or whose physics diverged (``reason`` says which)."""
    return Stopped(DivergenceError(reason), episode, **record)
