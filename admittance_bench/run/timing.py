"""Controller time without compilation: numba's compile events, timed for the whole process.

A loop times a controller call as its wall time less the compilation that happened during it
(``compile_seconds`` before and after), so ``controller_us_per_step`` is the same whether the
kernels were compiled in this process, loaded from numba's cache, or compiled by an earlier part.
"""

from __future__ import annotations

from numba.core import event


class _Compiling(event.TimingListener):
    """numba's ``TimingListener`` keeping its total in a plain attribute, ``seconds`` [s], that a
    loop at the physics rate reads without a call."""

    def __init__(self) -> None:
        super().__init__()
        self.seconds = 0.0

    def on_end(self, event: event.Event) -> None:
        super().on_end(event)
        if self.done:
            self.seconds = float(self.duration)


COMPILING = _Compiling()
event.register("numba:compile", COMPILING)


def compile_seconds() -> float:
    """Seconds spent compiling numba functions in this process so far [s]."""
    return COMPILING.seconds
