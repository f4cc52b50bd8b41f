"""B rows of one MuJoCo model behind one interface: a plain ``MjData`` (B = 1) or a ``Batch``.

``physics(model, n, arm_joints, nthread)`` picks the backend by the number of rows. Both expose the
fields the experiment loops read as (B, ...) arrays that the physics updates in place (views of
the MjData's or the batch's buffers), and the same operations: ``reset``, ``forward``, ``step``,
``place_surface`` per row, ``kill``. A row diverges (non-finite state, any MuJoCo warning, a joint
speed beyond ``qvel_limit``, an arm torque at its motor's ctrlrange limit for more than
``torque_hold_s``, or an error MuJoCo raised): it is marked dead (``alive``) with its
message (``reasons``) and is not stepped again; the other rows go on. Both backends compute the
same numbers to the bit: ``mujoco.batch`` steps each row as ``mj_step`` steps an MjData.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numba
import numpy as np
from mujoco.batch import Batch, SimulationError

from admittance_bench.env.sim import CONTACT_SENSOR, Simulation, state_ok
from admittance_bench.kinematics.chain import point_jacobian


class Physics:
    """The fields and operations both backends share (see the module doc); rows are runs."""

    model: mujoco.MjModel
    n: int
    qpos: np.ndarray  # (B, nq)
    qvel: np.ndarray  # (B, nv)
    ctrl: np.ndarray  # (B, nu)
    mocap_pos: np.ndarray  # (B, nmocap, 3)
    mocap_quat: np.ndarray  # (B, nmocap, 4)
    site_xpos: np.ndarray  # (B, nsite, 3)
    site_xmat: np.ndarray  # (B, nsite, 9)
    sensordata: np.ndarray  # (B, nsensordata)
    qfrc_bias: np.ndarray  # (B, nv)
    xpos: np.ndarray  # (B, nbody, 3)
    xquat: np.ndarray  # (B, nbody, 4)
    xaxis: np.ndarray  # (B, njnt, 3)
    xanchor: np.ndarray  # (B, njnt, 3)

    def __init__(self, model: mujoco.MjModel, n: int, arm_joints: Sequence[str], site: str):
        self.model, self.n = model, int(n)
        self.one = Simulation(model, arm_joints, site)  # names, addresses, one-row helpers
        self.qpos_adr, self.dof_adr = self.one.qpos_adr, self.one.dof_adr  # (n_arm,)
        self.actuator, self.site = self.one.actuator, self.one.site
        sensor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, CONTACT_SENSOR)
        self._contact_adr = int(model.sensor_adr[sensor]) if sensor >= 0 else -1
        self.qvel_limit = np.inf  # a joint speed beyond it is a divergence [rad/s]
        self._timestep = model.opt.timestep  # [s], read once (an attribute lookup costs µs)
        # an arm torque at its ctrlrange limit for longer than this is a divergence [s]
        self.torque_hold_s = np.inf
        limited = model.actuator_ctrllimited[self.actuator].astype(bool)
        ranges = model.actuator_ctrlrange[self.actuator]  # (n_arm, 2)
        self._torque_low = np.where(limited, ranges[:, 0], -np.inf)
        self._torque_high = np.where(limited, ranges[:, 1], np.inf)
        self._at_limit = np.zeros((self.n, len(self.actuator)), dtype=int)  # steps held there
        self._holding = False  # whether any torque of any row is at its limit now
        self.alive = np.ones(self.n, dtype=bool)
        self.dead = 0  # rows not alive
        self.reasons: list[str] = [""] * self.n
        self._jac: np.ndarray | None = None

    @property
    def has_contact(self) -> bool:
        return self._contact_adr >= 0

    @property
    def time(self) -> np.ndarray:
        """Simulated time of each row [s] (B,)."""
        raise NotImplementedError

    def q(self) -> np.ndarray:
        """Arm joint positions [rad] (B, n_arm), a copy."""
        return self.qpos[:, self.qpos_adr]

    def dq(self) -> np.ndarray:
        """Arm joint velocities [rad/s] (B, n_arm), a copy."""
        return self.qvel[:, self.dof_adr]

    def hand_position(self) -> np.ndarray:
        """World position of the hand site [m] (B, 3), a copy."""
        return self.site_xpos[:, self.site].copy()

    def hand_jacobian(self) -> np.ndarray:
        """Position Jacobian of the hand site over the arm joints [m/rad] (B, 3, n_arm), at the
        state the derived fields were computed from (after ``step``: the state before it)."""
        if self._jac is None:
            self._jac = point_jacobian(
                self.xaxis, self.xanchor, self.site_xpos, self.site, self.one.jnt_ids,
                self.one.slide,
            )  # fmt: skip
        return self._jac

    def contact(self) -> np.ndarray:
        """The plugin sensor [f [N], delta [m], K [N/m], C [N s/m], ddelta [m/s]] (B, 5)."""
        if self._contact_adr < 0:
            return np.zeros((self.n, 5))
        return self.sensordata[:, self._contact_adr : self._contact_adr + 5].copy()

    def friction(self) -> np.ndarray:
        """The plugin sensor's tangential friction on the hand, world frame [N] (B, 3)."""
        if self._contact_adr < 0:
            return np.zeros((self.n, 3))
        return self.sensordata[:, self._contact_adr + 5 : self._contact_adr + 8].copy()

    def kill(self, row: int, reason: str) -> None:
        """Mark a live row dead with ``reason`` (e.g. the hand left the workspace)."""
        if self.alive[row]:
            self.alive[row] = False
            self.reasons[row] = reason
            self.dead += 1

    def _check_torques(self, arm_torque: np.ndarray, t: np.ndarray | float) -> None:
        """Count the steps each arm torque (B, n_arm) [N m] has been at its ctrlrange limit (MuJoCo
        clamps it there); kill the live rows that held one there longer than ``torque_hold_s``."""
        if not math.isfinite(self.torque_hold_s):
            return
        if not self._holding and not _any_at_limit(arm_torque, self._torque_low, self._torque_high):
            return  # the common case, one compiled test: no torque at a limit
        at = (arm_torque <= self._torque_low) | (arm_torque >= self._torque_high)
        self._at_limit = np.where(at, self._at_limit + 1, 0)
        self._holding = bool(self._at_limit.any())
        held = self._at_limit * float(self.model.opt.timestep)
        for i in np.flatnonzero(self.alive & (held > self.torque_hold_s).any(axis=1)).tolist():
            a = int(held[i].argmax())
            name = mujoco.mj_id2name(
                self.model, mujoco.mjtObj.mjOBJ_ACTUATOR, int(self.actuator[a])
            )
            limit = self._torque_high[a] if arm_torque[i, a] > 0 else self._torque_low[a]
            self.kill(
                i,
                f"joint {name} torque held at its limit {limit:g} N m for {held[i, a]:.3g} s "
                f"(bounds.torque_hold_s={self.torque_hold_s:g}) at t={float(np.ravel(t)[i]):.4f} s",
            )

    def _reason(self, qpos: np.ndarray, qvel: np.ndarray, warnings: np.ndarray, t: float) -> str:
        """What is wrong with one row's state, as ``Simulation.check`` words it."""
        if not (np.isfinite(qpos).all() and np.isfinite(qvel).all()):
            return f"non-finite state at t={t:.4f} s"
        speed = np.abs(qvel)
        if speed.max() > self.qvel_limit:
            i = int(speed.argmax())
            joint = mujoco.mj_id2name(
                self.model, mujoco.mjtObj.mjOBJ_JOINT, int(self.model.dof_jntid[i])
            )
            return (
                f"joint {joint} speed {speed[i]:.3g} rad/s beyond the limit {self.qvel_limit:g} "
                f"rad/s at t={t:.4f} s"
            )
        name = mujoco.mjtWarning(int(np.flatnonzero(warnings)[0])).name
        return f"MuJoCo warning {name} at t={t:.4f} s"

    def reset(self, keyframe: str) -> None:
        raise NotImplementedError

    def forward(self) -> None:
        raise NotImplementedError

    def step(self, arm_torque: np.ndarray, other_ctrl: np.ndarray) -> None:
        raise NotImplementedError

    def place_surface(
        self, rows: np.ndarray, site: str, points: np.ndarray, dirs: np.ndarray
    ) -> None:
        raise NotImplementedError


class DataPhysics(Physics):
    """One row on a plain ``MjData``: its arrays with a leading axis of 1 (views, not copies)."""

    def __init__(self, model: mujoco.MjModel, arm_joints: Sequence[str], site: str = "right_hand"):
        super().__init__(model, 1, arm_joints, site)
        d = self.data = self.one.data
        self.qpos, self.qvel, self.ctrl = d.qpos[None], d.qvel[None], d.ctrl[None]
        self.mocap_pos, self.mocap_quat = d.mocap_pos[None], d.mocap_quat[None]
        self.site_xpos, self.site_xmat = d.site_xpos[None], d.site_xmat[None]
        self.sensordata, self.qfrc_bias = d.sensordata[None], d.qfrc_bias[None]
        self.xpos, self.xquat = d.xpos[None], d.xquat[None]
        self.xaxis, self.xanchor = d.xaxis[None], d.xanchor[None]
        self._time = np.zeros(1)
        # the row's own views, made once: each MjData attribute access makes a new one, and
        # d.warning.number (a live view of the counts) costs several µs
        self._ctrl, self._qpos, self._qvel = d.ctrl, d.qpos, d.qvel
        self._warnings = d.warning.number

    @property
    def time(self) -> np.ndarray:
        self._time[0] = self.data.time
        return self._time.copy()

    def reset(self, keyframe: str) -> None:
        """From the named keyframe, forward-computed."""
        self.one.reset(keyframe)
        self.alive[:] = True
        self.dead = 0
        self.reasons = [""]
        self._at_limit[:] = 0
        self._holding = False
        self._jac = None

    def forward(self) -> None:
        mujoco.mj_forward(self.model, self.data)
        self._jac = None

    def step(self, arm_torque: np.ndarray, other_ctrl: np.ndarray) -> None:
        """One physics step with arm torques [N m] (1, n_arm), other actuators ``other_ctrl``
        (1, nu); nothing if the row is dead."""
        if self.dead:
            return
        d, ctrl = self.data, self._ctrl
        ctrl[:] = other_ctrl[0]
        ctrl[self.actuator] = arm_torque[0]
        t_next = d.time + self._timestep  # MuJoCo resets time on bad QACC
        mujoco.mj_step(self.model, d)
        self._jac = None
        if not state_ok(self._qpos, self._qvel, self._warnings, self.qvel_limit):
            self.kill(0, self._reason(d.qpos, d.qvel, d.warning.number, t_next))
        self._check_torques(arm_torque, t_next)

    def place_surface(
        self, rows: np.ndarray, site: str, points: np.ndarray, dirs: np.ndarray
    ) -> None:
        """``Simulation.place_surface`` (rows: [0] or empty)."""
        if len(rows):
            self.one.place_surface(site, points[0], dirs[0])
        self._jac = None


class BatchPhysics(Physics):
    """B rows on one ``mujoco.batch.Batch`` (``nthread`` threads; it releases the GIL)."""

    def __init__(
        self, model: mujoco.MjModel, n: int, arm_joints: Sequence[str], site: str = "right_hand",
        nthread: int = 1,
    ):  # fmt: skip
        super().__init__(model, n, arm_joints, site)
        b = self.batch = Batch(model, self.n, nthread)
        self.qpos, self.qvel, self.ctrl = b.bind("qpos"), b.bind("qvel"), b.bind("ctrl")
        self._time_rows = b.bind("time")
        self.mocap_pos, self.mocap_quat = b.bind("mocap_pos"), b.bind("mocap_quat")
        self.site_xpos, self.site_xmat = b.bind("site_xpos"), b.bind("site_xmat")
        self.sensordata, self.qfrc_bias = b.bind("sensordata"), b.bind("qfrc_bias")
        self.xpos, self.xquat = b.bind("xpos"), b.bind("xquat")
        self.xaxis, self.xanchor = b.bind("xaxis"), b.bind("xanchor")

    @property
    def time(self) -> np.ndarray:
        return self._time_rows.copy()

    def reset(self, keyframe: str) -> None:
        """Every row from the named keyframe, forward-computed."""
        self.one.reset(keyframe)  # validates the name
        self.batch.reset(keyframe=self.model.key(keyframe).id)
        self.alive[:] = True
        self.dead = 0
        self.reasons = [""] * self.n
        self._at_limit[:] = 0
        self._holding = False
        self._jac = None

    def _live(self) -> np.ndarray | None:
        return None if not self.dead else np.flatnonzero(self.alive)

    def forward(self) -> None:
        """mj_forward at the current state of the live rows (after writing mocap)."""
        self.batch.forward(self._live())
        self._jac = None

    def step(self, arm_torque: np.ndarray, other_ctrl: np.ndarray) -> None:
        """One physics step of the live rows with arm torques [N m] (B, n_arm)."""
        self.ctrl[:] = other_ctrl
        self.ctrl[:, self.actuator] = arm_torque
        t_next = self._time_rows + self._timestep  # MuJoCo resets time on bad QACC
        try:
            self.batch.step(self._live())
        except SimulationError as err:
            for i in err.ids:
                self.kill(int(i), f"MuJoCo error: {self.batch.error(int(i))}")
        self._jac = None
        warnings = self.batch.warning[:, :, 1]  # mjWarningStat (lastinfo, number)
        finite = np.isfinite(self.qpos).all(axis=1) & np.isfinite(self.qvel).all(axis=1)
        fast = np.abs(self.qvel).max(axis=1) > self.qvel_limit
        for i in np.flatnonzero(self.alive & (~finite | warnings.any(axis=1) | fast)).tolist():
            self.kill(i, self._reason(self.qpos[i], self.qvel[i], warnings[i], t_next[i]))
        self._check_torques(arm_torque, t_next)

    def place_surface(
        self, rows: np.ndarray, site: str, points: np.ndarray, dirs: np.ndarray
    ) -> None:
        """``Simulation.place_surface`` for each row in ``rows``, then mj_forward of the live
        rows, as the single placement ends with."""
        one = self.one
        for b, point, direction in zip(np.asarray(rows).tolist(), points, dirs, strict=True):
            data = self.batch.get_data(b)
            mujoco.mj_kinematics(self.model, data)  # the surface site's frame (mocap only)
            one.data = data
            one.place_surface(site, point, direction)
            self.mocap_pos[b], self.mocap_quat[b] = data.mocap_pos, data.mocap_quat
        self.forward()


def physics(
    model: mujoco.MjModel, n: int, arm_joints: Sequence[str], nthread: int = 1,
    site: str = "right_hand",
) -> Physics:  # fmt: skip
    """``n`` rows of ``model``: an MjData for one, a ``Batch`` of ``nthread`` threads for more."""
    if n == 1:
        return DataPhysics(model, arm_joints, site)
    return BatchPhysics(model, n, arm_joints, site, nthread)


@numba.njit(cache=True)
def _any_at_limit(torque: np.ndarray, low: np.ndarray, high: np.ndarray) -> bool:
    """Whether any torque (B, n) is at or beyond its ctrlrange limit (n,) (NaN is not)."""
    for b in range(torque.shape[0]):
        for i in range(torque.shape[1]):
            if torque[b, i] <= low[i] or torque[b, i] >= high[i]:
                return True
    return False
