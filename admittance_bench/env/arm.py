"""What the MuJoCo experiments share: the arm's joints, holding an arm, the true F, body poses.

The left arm is not part of any experiment; it is held at its start pose by PD plus the true
gravity and Coriolis terms (``hold_torque``), so that it neither falls nor disturbs the right arm.
``InverseDynamics`` owns an MjData of its own to evaluate the paper's F(q, q̇, α, α̇) (Sec. IV-A,
F = D α̇ + C α + G, with C α taken as C(q, q̇) q̇ and joint damping included), the function the
NN approximates: the approximation error F − F̂ of Figs. 8–10 is measured against it.
"""

from __future__ import annotations

import mujoco
import numba
import numpy as np

from admittance_bench.env.physics import Physics
from admittance_bench.robot import LEFT_ARM as LEFT_ARM
from admittance_bench.robot import RIGHT_ARM as RIGHT_ARM


class ArmHold:
    """PD + bias compensation holding a set of joints at their start (the arm no experiment uses).

    Gains scale with each joint's inertia, kp = w^2 M_ii, kd = 2 w M_ii (critically damped at w
    [rad/s]): fixed gains that hold the shoulder make the light wrist joints unstable.
    """

    def __init__(self, model: mujoco.MjModel, joints: tuple[str, ...], omega: float = 20.0):
        ids = [model.joint(name).id for name in joints]
        self.model = model
        self.qpos_adr = np.array([model.jnt_qposadr[i] for i in ids], dtype=int)
        self.dof_adr = np.array([model.jnt_dofadr[i] for i in ids], dtype=int)
        self.actuator = np.array([model.actuator(name).id for name in joints], dtype=int)
        self.omega = float(omega)
        self.q_hold = np.zeros(len(joints))
        self.kp = self.kd = np.zeros(len(joints))

    def reset(self, data: mujoco.MjData) -> None:
        """Hold the current pose (``data`` forward-computed, so that qM is current)."""
        self.q_hold = data.qpos[self.qpos_adr].copy()
        full = np.zeros((self.model.nv, self.model.nv))
        mujoco.mj_fullM(self.model, data, full)
        inertia = np.diag(full)[self.dof_adr]
        self.kp, self.kd = self.omega**2 * inertia, 2.0 * self.omega * inertia

    def torque(self, data: mujoco.MjData) -> np.ndarray:
        """[N m] (n,): uses qfrc_bias of the last forward pass (the true model)."""
        return self.torque_of(data.qpos, data.qvel, data.qfrc_bias)

    def torque_of(self, qpos: np.ndarray, qvel: np.ndarray, qfrc_bias: np.ndarray) -> np.ndarray:
        """``torque`` from (..., nq), (..., nv), (..., nv) arrays, e.g. a ``Physics``'s (B, ...)
        fields: (..., n) [N m]."""
        if qpos.ndim == 1:
            return _hold_torque(self.q_hold, self.kp, self.kd, self.qpos_adr, self.dof_adr,
                                qpos[None], qvel[None], qfrc_bias[None])[0]  # fmt: skip
        return _hold_torque(
            self.q_hold, self.kp, self.kd, self.qpos_adr, self.dof_adr, qpos, qvel, qfrc_bias
        )


@numba.njit(cache=True)
def _hold_torque(
    q_hold: np.ndarray, kp: np.ndarray, kd: np.ndarray, qpos_adr: np.ndarray,
    dof_adr: np.ndarray, qpos: np.ndarray, qvel: np.ndarray, qfrc_bias: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """kp (q_hold − q) − kd q̇ + bias per row (B, n) [N m], in the order numpy evaluates it."""
    out = np.empty((qpos.shape[0], q_hold.size))
    for b in range(qpos.shape[0]):
        for i in range(q_hold.size):
            e = q_hold[i] - qpos[b, qpos_adr[i]]
            out[b, i] = kp[i] * e - kd[i] * qvel[b, dof_adr[i]] + qfrc_bias[b, dof_adr[i]]
    return out


@numba.njit(cache=True)
def hold_into(
    ctrl: np.ndarray, actuator: np.ndarray, q_hold: np.ndarray, kp: np.ndarray, kd: np.ndarray,
    qpos_adr: np.ndarray, dof_adr: np.ndarray, qpos: np.ndarray, qvel: np.ndarray,
    qfrc_bias: np.ndarray,
) -> None:  # fmt: skip
    """``ArmHold.torque`` of one MjData's (nq,), (nv,), (nv,) arrays written into its ``ctrl``
    (nu,) at ``actuator``: the same expression as ``_hold_torque``, bit for bit."""
    for i in range(q_hold.size):
        e = q_hold[i] - qpos[qpos_adr[i]]
        ctrl[actuator[i]] = kp[i] * e - kd[i] * qvel[dof_adr[i]] + qfrc_bias[dof_adr[i]]


class InverseDynamics:
    """F = M(q) α̇ + C(q, q̇) q̇ + G(q) − (joint passive forces) for the arm's joints, on a private
    MjData whose contact surfaces are parked out of reach (the environment is not part of F)."""

    def __init__(self, model: mujoco.MjModel, qpos_adr: np.ndarray, dof_adr: np.ndarray):
        self.model = model
        self.data = mujoco.MjData(model)
        self.qpos_adr, self.dof_adr = qpos_adr, dof_adr
        _park_surfaces(model, self.data)

    def __call__(self, qpos: np.ndarray, qvel: np.ndarray, dalpha: np.ndarray) -> np.ndarray:
        """Full qpos (nq,), qvel (nv,), α̇ of the arm (n,) -> F of the arm (n,) [N m]."""
        d = self.data
        d.qpos[:] = qpos
        d.qvel[:] = qvel
        d.qacc[:] = 0.0
        d.qacc[self.dof_adr] = dalpha
        mujoco.mj_inverse(self.model, d)
        return d.qfrc_inverse[self.dof_adr].copy()


def _park_surfaces(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Moves every mocap body 1 km back along the outward normal of the contact surface it
    carries (the z-axis of its sites), so that the private MjData never touches the environment:
    F is the arm's own dynamics, the environment's force enters the loop through τ_e = Jᵀ f_e."""
    if not model.nmocap:
        return
    mujoco.mj_kinematics(model, data)
    for site in range(model.nsite):
        body = int(model.site_bodyid[site])
        mocap = int(model.body_mocapid[body])
        if mocap >= 0:
            normal = data.site_xmat[site].reshape(3, 3)[:, 2]
            data.mocap_pos[mocap] -= 1e3 * normal


class PoseLog:
    """Body poses at ``rate_hz`` for the 3D view of the recording, per row of a ``Physics``:
    ``robot/{time,xpos,xquat}``."""

    def __init__(self, model: mujoco.MjModel, n: int, duration_s: float, rate_hz: float):
        dt = model.opt.timestep
        self.every = max(1, int(round(1.0 / (rate_hz * dt)))) if rate_hz > 0 else 0
        size = int(duration_s / dt) // self.every + 1 if self.every else 0
        self.time = np.zeros((n, size))
        self.xpos = np.zeros((n, size, model.nbody, 3))
        self.xquat = np.zeros((n, size, model.nbody, 4))
        self.count = 0

    def __call__(self, step: int, sim: Physics) -> None:
        if self.every and step % self.every == 0 and self.count < self.time.shape[1]:
            i = self.count
            self.time[:, i], self.xpos[:, i], self.xquat[:, i] = sim.time, sim.xpos, sim.xquat
            self.count += 1

    def series(
        self, b: int, count: int | None = None, group: str | None = None
    ) -> dict[str, np.ndarray]:
        """Row b's poses (the first ``count`` only, if given), as ``robot/*`` or, for a row that
        is the stack ``group``, as ``<group>/robot/*`` (each stack's own robot)."""
        n = self.count if count is None else min(count, self.count)
        if n == 0:
            return {}
        prefix = "robot" if group is None else f"{group}/robot"
        return {
            f"{prefix}/time": self.time[b, :n],
            f"{prefix}/xpos": self.xpos[b, :n],
            f"{prefix}/xquat": self.xquat[b, :n],
        }
