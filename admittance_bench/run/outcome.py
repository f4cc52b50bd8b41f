"""How a loop stopped one run: one typed value for a divergence, an interruption or a bug.

A loop returns a ``Stopped`` for every run it could not finish, with what it recorded until the
stop; the part that called it turns it into the exception the app reports (``as_error``), with
the series and metrics of the episodes finished before it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from admittance_bench.errors import DivergenceError
from admittance_bench.run import status


@dataclass
class Stopped:
    """One run stopped by ``error`` (a ``DivergenceError``, the interruption, or the bug) in
    ``episode``, at outer sample ``step`` and time ``time_s`` (None: while settling), with its
    ``series`` up to there."""

    error: BaseException
    episode: str
    series: dict[str, np.ndarray] = field(default_factory=dict)
    step: int | None = None
    time_s: float | None = None

    @property
    def status(self) -> str:
        """diverged, interrupted or failed."""
        return status.status_of(self.error)

    @property
    def reason(self) -> str:
        return str(self.error)

    def as_error(
        self, earlier: Mapping[str, np.ndarray] | None = None,
        metrics: Mapping[str, Any] | None = None,
    ) -> BaseException:  # fmt: skip
        """The run's own copy of ``error`` carrying the record (``status.attach``): this loop's
        series and location, then the ``earlier`` episodes' series and finished ``metrics``."""
        err = _copy(self.error)
        status.attach(err, self.series, self.step, self.time_s, self.episode)
        if earlier:
            status.attach(err, earlier, None, None, metrics=metrics)
        return err


def diverged(reason: str, episode: str, **record: Any) -> Stopped:
    """A run that crossed a bound or whose physics diverged (``reason`` says which)."""
    return Stopped(DivergenceError(reason), episode, **record)


def _copy(err: BaseException) -> BaseException:
    """A fresh copy of ``err`` (each run's error carries its own record)."""
    twin = type(err).__new__(type(err))
    twin.__dict__.update({k: v for k, v in vars(err).items() if k not in status.ATTACHED})
    twin.args = err.args
    return twin.with_traceback(err.__traceback__)
