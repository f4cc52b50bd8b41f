"""CLIK (eq. (60)) with its kinematics batched through ``mujoco.batch.Batch``.

``BatchClik`` is ``Clik`` (same law, same integration, same validation) whose forward kinematics
and site Jacobian come from one ``Batch`` over a copy of the model that holds the B joint
references q_r, instead of one MjData per run in a Python loop:

- ``Batch.forward(stage=mjSTAGE_POS)`` computes κ(q_r) (``site_xpos``, ``site_xmat``) for every run;
- ``Batch.jac(site_body, site_xpos)`` is ``mj_jac`` at the site's world position, which is what
  ``mj_jacSite`` computes (mj_jacSite = mj_jac(site_xpos, site_bodyid)); ``Batch.jac`` reruns
  mj_kinematics and mj_comPos from the state, so the Jacobian matches ``Clik``'s bit for bit.

The kinematics copy disables contact, constraints, sensors and actuation: the position stage then
skips collision detection and the plugin, and the kinematics (which depend on qpos alone) are
unchanged. Orientation errors (``orientation=True``) still use ``mju_subQuat`` per run.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence

import mujoco
import numpy as np
from mujoco.batch import Batch

from admittance_bench.control.clik import Clik
from admittance_bench.control.joints import hold_configuration
from admittance_bench.errors import ConfigError

# what the kinematics copy does not need: the position stage then is kinematics + inertia only
_DISABLED = ("mjDSBL_CONTACT", "mjDSBL_CONSTRAINT", "mjDSBL_SENSOR", "mjDSBL_ACTUATION")


def kinematics_model(model: mujoco.MjModel) -> mujoco.MjModel:
    """A copy of ``model`` whose position stage computes the same kinematics, faster."""
    out = copy.deepcopy(model)
    for flag in _DISABLED:
        out.opt.disableflags |= int(getattr(mujoco.mjtDisableBit, flag))
    return out


class BatchClik(Clik):
    """``Clik`` over B runs, kinematics from one ``mujoco.batch.Batch`` (``nthread`` threads)."""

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
        """The parameters of ``Clik``, plus ``nthread``: the batch's threads (1: the caller's)."""
        super().__init__(
            model, joints, site, gain, method, damping, orientation, orientation_weight,
            clip_to_limits, dt,
        )  # fmt: skip
        if not (isinstance(nthread, int) and nthread >= 0):
            raise ConfigError(f"clik.nthread={nthread!r} not allowed; expected an integer >= 0")
        self.nthread = nthread
        self._kin_model = kinematics_model(self.model)
        self._site_body = int(self.model.site_bodyid[self.site_id])
        self._batch: Batch | None = None

    def reset(self, q_r0: np.ndarray, hold: np.ndarray | None = None) -> None:
        """Start B runs from q_r0 (B, n) [rad]; ``hold``: qpos (nq,) or (B, nq) for the rest."""
        q_r0 = np.atleast_2d(np.asarray(q_r0, dtype=float))
        if q_r0.ndim != 2 or q_r0.shape[1] != self.joints.n:
            raise ConfigError(
                f"clik q_r0: shape {q_r0.shape} not allowed; expected (B, {self.joints.n})"
            )
        n_runs = q_r0.shape[0]
        qpos = hold_configuration(self.model, hold, n_runs)
        if self._batch is None or self._batch.nsim != n_runs:
            self._batch = Batch(self._kin_model, n_runs, self.nthread)
        self._qpos = self._batch.bind("qpos")  # (B, nq), a view of the state rows
        self._qpos[:] = qpos
        self._site_xpos = self._batch.bind("site_xpos")  # (B, nsite, 3), refreshed per call
        self._site_xmat = self._batch.bind("site_xmat")  # (B, nsite, 9)
        self.q_r = self._clip(q_r0.copy())
        self.dq_r = np.zeros_like(self.q_r)
        self._first = True

    def _forward(self, q: np.ndarray) -> Batch:
        assert self._batch is not None, "BatchClik.reset first"
        self._qpos[:, self.joints.qpos_adr] = q
        self._batch.forward(stage=mujoco.mjtStage.mjSTAGE_POS)
        return self._batch

    def forward_kinematics(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Site position κ(q) [m] (B, 3) and orientation quaternion (B, 4) at joint positions q."""
        self._forward(self._check(q))
        pos = self._site_xpos[:, self.site_id].copy()
        quat = np.empty((self.n_runs, 4))
        for b in range(self.n_runs):  # not in the control loop
            mujoco.mju_mat2Quat(quat[b], self._site_xmat[b, self.site_id])
        return pos, quat

    def _task(
        self, q: np.ndarray, x_r: np.ndarray | None, quat_r: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Task error e_c (B, m) (zeros when x_r is None) and Jacobian (B, m, n) at q."""
        batch = self._forward(q)
        pos = self._site_xpos[:, self.site_id]  # (B, 3)
        jacp, jacr = batch.jac(self._site_body, pos)  # (B, 3, nv) each
        dofs = self.joints.dof_adr
        err = np.zeros((self.n_runs, self.task_dim))
        jac = np.zeros((self.n_runs, self.task_dim, self.joints.n))
        jac[:, :3] = jacp[:, :, dofs]
        if x_r is not None:
            err[:, :3] = x_r - pos
        if self.orientation:
            jac[:, 3:] = jacr[:, :, dofs]
            if quat_r is not None:
                quat, local = np.empty(4), np.empty(3)
                for b in range(self.n_runs):
                    xmat = self._site_xmat[b, self.site_id]
                    mujoco.mju_mat2Quat(quat, xmat)
                    mujoco.mju_subQuat(local, quat_r[b], quat)  # quat * exp(local) = quat_r
                    err[b, 3:] = xmat.reshape(3, 3) @ local
        return err, jac
