"""CLIK (eq. (60)) for the batched runner: ``Clik`` plus the ``nthread`` parameter it accepts.

``Clik`` is batched over B runs already: its kinematics (``SiteChain``, numba) take all B
configurations in one call, so no ``mujoco.batch.Batch`` is needed. ``BatchClik`` keeps the
constructor the batched runner (run/batched_sim.batch_clik) calls, with ``nthread``; the compiled
kernels run in the caller's thread, so ``nthread`` is validated and recorded but changes nothing.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco

from admittance_bench.control.clik import Clik
from admittance_bench.errors import ConfigError


class BatchClik(Clik):
    """``Clik`` over B runs, constructed with the batched runner's ``nthread``."""

    def __init__(
        self,
        model: mujoco.MjModel,
        joints: Sequence[str],
        site: str = "right_hand",
        gain: float | Sequence[float] = 20.0,
        method: str = "transpose",
        damping: float = 0.05,
        orientation: bool = False,
        orientation_weight: float = 1.0,
        clip_to_limits: bool = True,
        dt: float | None = None,
        nthread: int = 1,
    ) -> None:
        """The parameters of ``Clik``, plus ``nthread`` (an integer >= 0; unused: one thread)."""
        super().__init__(
            model, joints, site, gain, method, damping, orientation, orientation_weight,
            clip_to_limits, dt,
        )  # fmt: skip
        if not (isinstance(nthread, int) and nthread >= 0):
            raise ConfigError(f"clik.nthread={nthread!r} not allowed; expected an integer >= 0")
        self.nthread = nthread
