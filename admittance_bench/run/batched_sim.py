"""B simulations of one model stepped together: ``Simulation``'s accessors over a ``mujoco.batch``.

``BatchedSimulation`` owns the ``Batch`` that runs the physics (``nthread`` threads; the batch
releases the GIL and is bit-identical to one MjData per run) and answers, for every run at once,
what ``Simulation`` answers for one: q, q̇ (the state), and the hand position, contact sensor,
bias forces and body poses (derived fields, one substep behind the state after a step, exactly as
on an MjData after ``mj_step``).

The hand Jacobian is ``Simulation.hand_jacobian``'s kernel (``point_jacobian``: the joints'
world axes × (site − anchor)) on the batch's derived fields ``xaxis``, ``xanchor`` and
``site_xpos``, computed at the same state as a single run's, so it is bit-identical too.

A run diverges as ``Simulation.check`` says (non-finite state, any MuJoCo warning, or an error
MuJoCo raised): it is marked dead with the message the single run raises, and is not stepped
again. The other runs go on.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

import mujoco
import numpy as np
from mujoco.batch import Batch, SimulationError

from admittance_bench.config.build import instantiate
from admittance_bench.control.clik_batch import BatchClik
from admittance_bench.env.sim import CONTACT_SENSOR, Simulation
from admittance_bench.kinematics.chain import point_jacobian

CLIK_TARGETS = (
    "admittance_bench.control.clik.Clik",
    "admittance_bench.control.clik_batch.BatchClik",
)


def key_of(node: Any) -> str:
    """A config node as a canonical string: runs with equal keys share a controller instance."""
    from omegaconf import OmegaConf

    value = OmegaConf.to_container(node, resolve=True) if OmegaConf.is_config(node) else node
    return json.dumps(value, sort_keys=True, default=str)


def batch_clik(node: Any, model: mujoco.MjModel, joints: Sequence[str], nthread: int) -> Any:
    """The ``clik`` config as a ``BatchClik`` (same parameters); a user's CLIK class as it is."""
    from omegaconf import OmegaConf

    if str(node.get("_target_", "")) not in CLIK_TARGETS:
        return instantiate(node, "clik", model=model, joints=list(joints), site="right_hand")
    container = OmegaConf.to_container(node, resolve=True)
    assert isinstance(container, dict)
    params: dict[str, Any] = {
        str(k): v for k, v in container.items() if k not in ("_target_", "name")
    }
    return BatchClik(model, list(joints), site="right_hand", nthread=nthread, **params)


class BatchPoseLog:
    """``PoseLog`` for B runs: body poses at ``rate_hz`` per row, ``robot/{time,xpos,xquat}``."""

    def __init__(self, model: mujoco.MjModel, nsim: int, duration_s: float, rate_hz: float):
        dt = model.opt.timestep
        self.every = max(1, int(round(1.0 / (rate_hz * dt)))) if rate_hz > 0 else 0
        size = int(duration_s / dt) // self.every + 1 if self.every else 0
        self.time = np.zeros((nsim, size))
        self.xpos = np.zeros((nsim, size, model.nbody, 3))
        self.xquat = np.zeros((nsim, size, model.nbody, 4))
        self.count = 0

    def __call__(self, step: int, sim: BatchedSimulation) -> None:
        if self.every and step % self.every == 0 and self.count < self.time.shape[1]:
            i = self.count
            self.time[:, i], self.xpos[:, i], self.xquat[:, i] = sim.time_rows, sim.xpos, sim.xquat
            self.count += 1

    def series(self, b: int, count: int | None = None) -> dict[str, np.ndarray]:
        """Row b's poses (the first ``count`` only, if given)."""
        n = self.count if count is None else min(count, self.count)
        if n == 0:
            return {}
        return {
            "robot/time": self.time[b, :n],
            "robot/xpos": self.xpos[b, :n],
            "robot/xquat": self.xquat[b, :n],
        }


class BatchedSimulation:
    """``nsim`` runs of ``model``: arm accessors as (B, ...) arrays, per-run divergence."""

    def __init__(
        self,
        model: mujoco.MjModel,
        nsim: int,
        arm_joints: Sequence[str],
        site: str = "right_hand",
        nthread: int = 1,
    ):
        self.model = model
        self.nsim = int(nsim)
        self.one = Simulation(model, arm_joints, site)  # addresses and one-run helpers
        self.qpos_adr, self.dof_adr, self.actuator = (
            self.one.qpos_adr, self.one.dof_adr, self.one.actuator
        )  # fmt: skip
        self.site = self.one.site
        self.batch = Batch(model, self.nsim, nthread)
        b = self.batch
        self.qpos, self.qvel, self.ctrl = b.bind("qpos"), b.bind("qvel"), b.bind("ctrl")
        self.time_rows = b.bind("time")
        self.mocap_pos, self.mocap_quat = b.bind("mocap_pos"), b.bind("mocap_quat")
        self.site_xpos, self.site_xmat = b.bind("site_xpos"), b.bind("site_xmat")
        self.sensordata, self.qfrc_bias = b.bind("sensordata"), b.bind("qfrc_bias")
        self.xpos, self.xquat = b.bind("xpos"), b.bind("xquat")
        self.xaxis, self.xanchor = b.bind("xaxis"), b.bind("xanchor")  # (B, njnt, 3)
        sensor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, CONTACT_SENSOR)
        self._contact_adr = int(model.sensor_adr[sensor]) if sensor >= 0 else -1
        self.qvel_limit = np.inf  # |qvel| beyond it [rad/s] is a divergence, as Simulation's
        self.alive = np.ones(self.nsim, dtype=bool)
        self.reasons: list[str] = [""] * self.nsim
        self._jac: np.ndarray | None = None

    @property
    def has_contact(self) -> bool:
        return self._contact_adr >= 0

    def reset(self, keyframe: str) -> None:
        """Every run from the named keyframe, forward-computed (as ``Simulation.reset``)."""
        self.one.reset(keyframe)  # validates the name
        key = self.model.key(keyframe).id
        self.batch.reset(keyframe=key)
        self.alive[:] = True
        self.reasons = [""] * self.nsim
        self._jac = None

    @property
    def time(self) -> np.ndarray:
        """Simulated time of each run [s] (B,)."""
        return self.time_rows.copy()

    def q(self) -> np.ndarray:
        """Arm joint positions [rad] (B, n)."""
        return self.qpos[:, self.qpos_adr]

    def dq(self) -> np.ndarray:
        """Arm joint velocities [rad/s] (B, n)."""
        return self.qvel[:, self.dof_adr]

    def hand_position(self) -> np.ndarray:
        """World position of the hand site [m] (B, 3)."""
        return self.site_xpos[:, self.site].copy()

    def hand_jacobian(self) -> np.ndarray:
        """Position Jacobian of the hand site over the arm joints [m/rad] (B, 3, n)."""
        if self._jac is None:
            self._jac = point_jacobian(
                self.xaxis, self.xanchor, self.site_xpos, self.site, self.one.jnt_ids,
                self.one.slide,
            )  # fmt: skip
        return self._jac

    def contact(self) -> np.ndarray:
        """The plugin sensor [f [N], delta [m], K [N/m], C [N s/m], ddelta [m/s]] (B, 5)."""
        if self._contact_adr < 0:
            return np.zeros((self.nsim, 5))
        return self.sensordata[:, self._contact_adr : self._contact_adr + 5].copy()

    def forward(self) -> None:
        """mj_forward at the current state of the live runs (after writing mocap)."""
        self.batch.forward(None if self.alive.all() else np.flatnonzero(self.alive))
        self._jac = None

    def step(self, arm_torque: np.ndarray, other_ctrl: np.ndarray | None = None) -> None:
        """One physics step of the live runs with arm torques [N m] (B, n)."""
        if other_ctrl is not None:
            self.ctrl[:] = other_ctrl
        self.ctrl[:, self.actuator] = arm_torque
        t_next = self.time_rows + self.model.opt.timestep  # MuJoCo resets time on bad QACC
        ids = None if self.alive.all() else np.flatnonzero(self.alive)
        try:
            self.batch.step(ids)
        except SimulationError as err:
            for i in err.ids:
                self._kill(int(i), f"MuJoCo error: {self.batch.error(int(i))}")
        self._jac = None
        self.check(t_next)

    def _kill(self, i: int, reason: str) -> None:
        if self.alive[i]:
            self.alive[i] = False
            self.reasons[i] = reason

    def check(self, time: np.ndarray | None = None) -> None:
        """Mark the live runs that ``Simulation.check`` would raise for, with its message (at
        ``time`` [s] (B,), by default each run's data time)."""
        finite = np.isfinite(self.qpos).all(axis=1) & np.isfinite(self.qvel).all(axis=1)
        warned = self.batch.warning[:, :, 1].any(axis=1)  # mjWarningStat (lastinfo, number)
        speed = np.abs(self.qvel)
        fast = speed.max(axis=1) > self.qvel_limit
        for i in np.flatnonzero(self.alive & (~finite | warned | fast)):
            t = float(self.time_rows[i] if time is None else time[i])
            if not finite[i]:
                self._kill(int(i), f"non-finite state at t={t:.4f} s")
            elif fast[i]:
                dof = int(speed[i].argmax())
                joint = mujoco.mj_id2name(
                    self.model, mujoco.mjtObj.mjOBJ_JOINT, int(self.model.dof_jntid[dof])
                )
                self._kill(
                    int(i),
                    f"joint {joint} speed {speed[i, dof]:.3g} rad/s beyond the limit "
                    f"{self.qvel_limit:g} rad/s at t={t:.4f} s",
                )
            else:
                slot = int(np.flatnonzero(self.batch.warning[i, :, 1])[0])
                self._kill(int(i), f"MuJoCo warning {mujoco.mjtWarning(slot).name} at t={t:.4f} s")

    def kill(self, rows: np.ndarray, reasons: Sequence[str]) -> None:
        """Mark runs dead from outside (e.g. the hand left the workspace)."""
        for i, reason in zip(np.asarray(rows).tolist(), reasons, strict=True):
            self._kill(int(i), reason)

    def place_surface(
        self, rows: np.ndarray, site: str, points: np.ndarray, dirs: np.ndarray
    ) -> None:
        """``Simulation.place_surface`` for each run in ``rows`` (once per episode, not hot), then
        mj_forward of every run, as the single run's placement ends with."""
        one = self.one
        for b, point, direction in zip(np.asarray(rows).tolist(), points, dirs, strict=True):
            data = self.batch.get_data(b)
            mujoco.mj_kinematics(self.model, data)  # the surface site's frame (mocap only)
            one.data = data
            one.place_surface(site, point, direction)
            self.mocap_pos[b], self.mocap_quat[b] = data.mocap_pos, data.mocap_quat
        self.forward()
