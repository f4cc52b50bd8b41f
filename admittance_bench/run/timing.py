"""Controller time without compilation: numba's compile events, timed for the whole process.

A loop times a controller call as its wall time less the compilation that happened during it
(``compile_seconds`` before and after), so ``controller_us_per_step`` is the same whether the
kernels were compiled in this process, loaded from numba's cache, or compiled by an earlier part.
"""

from __future__ import annotations

from numba.core import event

_COMPILING = event.TimingListener()
event.register("numba:compile", _COMPILING)


def compile_seconds() -> float:
    """Seconds spent compiling numba functions in this process so far [s]."""
    return float(_COMPILING.duration) if _COMPILING.done else 0.0
