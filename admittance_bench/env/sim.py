"""The one owner of the simulation's MjModel and MjData.

Everything else takes arrays: controllers get joint positions and velocities, the hand position
and the contact sensor's reading from here, and hand back torques. The scene is loaded through
``MjSpec`` so that the experiment's ``env`` config replaces the contact plugin's attributes and
``scene.timestep_s`` the physics step, without editing any file.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import mujoco
import numba
import numpy as np

from admittance_bench.errors import DivergenceError, ModelError
from admittance_bench.kinematics.chain import point_jacobian

PLUGIN_NAME = "admittance_bench.compliant_env"
CONTACT_SENSOR = (
    "compliant_env"  # plugin sensor: [f [N], delta [m], K [N/m], C [N s/m], ddelta, F_t (3)]
)


def load_model(
    path: str | Path,
    *,
    plugin_config: Mapping[str, str] | None = None,
    timestep: float | None = None,
) -> mujoco.MjModel:
    """Compile a scene file; ``plugin_config`` replaces the contact plugin's config attributes.

    Raises ``ModelError`` with MuJoCo's one-line message when the file is missing or rejected.
    """
    path = Path(path)
    if not path.is_file():
        raise ModelError(f"scene file {str(path)!r} does not exist")
    try:
        spec = mujoco.MjSpec.from_file(str(path))
        if plugin_config is not None:
            instances = [p for p in spec.plugins if p.plugin_name == PLUGIN_NAME]
            if not instances:
                raise ModelError(f"scene {path.name!r} has no {PLUGIN_NAME} plugin instance")
            for instance in instances:
                instance.config = {str(k): str(v) for k, v in plugin_config.items()}
        if timestep is not None:
            spec.option.timestep = float(timestep)
        return spec.compile()
    except ValueError as err:
        message = " ".join(str(err).split())
        raise ModelError(f"scene {path.name!r} was rejected: {message}") from None


class Simulation:
    """A MuJoCo model and data with named, read-only accessors for the right arm and contact."""

    def __init__(self, model: mujoco.MjModel, arm_joints: Sequence[str], site: str = "right_hand"):
        self.model = model
        self.data = mujoco.MjData(model)
        self.arm_joints = tuple(arm_joints)
        ids = [self._id(mujoco.mjtObj.mjOBJ_JOINT, name, "joint") for name in self.arm_joints]
        self.jnt_ids = np.array(ids, dtype=np.int64)  # (n,)
        self.slide = model.jnt_type[ids] == mujoco.mjtJoint.mjJNT_SLIDE  # (n,) bool
        self.qpos_adr = np.array([model.jnt_qposadr[j] for j in ids])  # (n,)
        self.dof_adr = np.array([model.jnt_dofadr[j] for j in ids])  # (n,)
        self.actuator = np.array(
            [self._id(mujoco.mjtObj.mjOBJ_ACTUATOR, name, "actuator") for name in self.arm_joints]
        )
        self.site = self._id(mujoco.mjtObj.mjOBJ_SITE, site, "site")
        sensor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, CONTACT_SENSOR)
        self._contact_adr = int(model.sensor_adr[sensor]) if sensor >= 0 else -1
        # a joint speed beyond it is a divergence [rad/s] (the runs set scene.max_joint_speed_rad_s)
        self.qvel_limit = np.inf

    def _id(self, kind: mujoco.mjtObj, name: str, what: str) -> int:
        i = mujoco.mj_name2id(self.model, kind, name)
        if i < 0:
            raise ModelError(f"the model has no {what} named {name!r}")
        return i

    @property
    def has_contact(self) -> bool:
        return self._contact_adr >= 0

    def reset(self, keyframe: str) -> None:
        """Start from a named keyframe (``home``, ``zero``), forward-computed."""
        key = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_KEY, keyframe)
        if key < 0:
            raise ModelError(f"the model has no keyframe named {keyframe!r}")
        mujoco.mj_resetDataKeyframe(self.model, self.data, key)
        mujoco.mj_forward(self.model, self.data)

    @property
    def time(self) -> float:
        return float(self.data.time)

    def q(self) -> np.ndarray:
        """Arm joint positions [rad] (n,)."""
        return self.data.qpos[self.qpos_adr].copy()

    def dq(self) -> np.ndarray:
        """Arm joint velocities [rad/s] (n,)."""
        return self.data.qvel[self.dof_adr].copy()

    def hand_position(self) -> np.ndarray:
        """World position of the hand site [m] (3,)."""
        return self.data.site_xpos[self.site].copy()

    def hand_jacobian(self) -> np.ndarray:
        """Position Jacobian of the hand site over the arm joints [m/rad] (3, n), at the state the
        derived fields were computed from (after ``step``: the state before it, as mj_jacSite).

        From the joints' world axes and anchors and the site position (``point_jacobian``): what
        mj_jacSite computes, to rounding; ``BatchedSimulation`` evaluates the same kernel."""
        d = self.data
        return point_jacobian(d.xaxis, d.xanchor, d.site_xpos, self.site, self.jnt_ids, self.slide)

    def place_surface(self, site: str, point: np.ndarray, direction: np.ndarray) -> None:
        """Move the (mocap) environment body so that ``site`` sits at ``point`` [m] with its
        z-axis (the outward normal) along −``direction`` (the interaction direction u)."""
        sid = self._id(mujoco.mjtObj.mjOBJ_SITE, site, "site")
        body = int(self.model.site_bodyid[sid])
        mocap = int(self.model.body_mocapid[body])
        if mocap < 0:
            raise ModelError(f"site {site!r} is not on a mocap body: the surface cannot be moved")
        u = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
        # the body rotation that takes the site's current normal (-z of the site) onto u
        normal = -self.data.site_xmat[sid].reshape(3, 3)[:, 2]
        axis = np.cross(normal, u)
        angle = float(np.arctan2(np.linalg.norm(axis), normal @ u))
        turn = np.array([1.0, 0.0, 0.0, 0.0])
        if np.linalg.norm(axis) > 1e-12:
            mujoco.mju_axisAngle2Quat(turn, axis / np.linalg.norm(axis), angle)
        quat = np.empty(4)
        mujoco.mju_mulQuat(quat, turn, self.data.mocap_quat[mocap].copy())
        self.data.mocap_quat[mocap] = quat
        mujoco.mj_kinematics(self.model, self.data)
        # then translate so that the site lands on the point
        self.data.mocap_pos[mocap] += point - self.data.site_xpos[sid]
        mujoco.mj_forward(self.model, self.data)

    def contact(self) -> np.ndarray:
        """The plugin sensor: [f [N], delta [m], K [N/m], C [N s/m], ddelta [m/s]] (5,)."""
        if self._contact_adr < 0:
            return np.zeros(5)
        return self.data.sensordata[self._contact_adr : self._contact_adr + 5].copy()

    def friction(self) -> np.ndarray:
        """The plugin sensor's tangential friction on the hand, world frame [N] (3,)."""
        if self._contact_adr < 0:
            return np.zeros(3)
        return self.data.sensordata[self._contact_adr + 5 : self._contact_adr + 8].copy()

    def step(self, arm_torque: np.ndarray, other_ctrl: np.ndarray | None = None) -> None:
        """One physics step with arm torques [N m] (n,); other actuators get ``other_ctrl``."""
        if other_ctrl is not None:
            self.data.ctrl[:] = other_ctrl
        self.data.ctrl[self.actuator] = arm_torque
        t_next = self.data.time + self.model.opt.timestep  # MuJoCo resets time on bad QACC
        mujoco.mj_step(self.model, self.data)
        self.check(t_next)

    def check(self, time: float | None = None) -> None:
        """Raise ``DivergenceError`` on NaN/Inf state, any MuJoCo warning, or a joint speed
        beyond ``qvel_limit`` [rad/s]; the message gives ``time`` [s] (default: data.time)."""
        d = self.data
        if state_ok(d.qpos, d.qvel, d.warning.number, self.qvel_limit):
            return  # the common case, one compiled pass; the messages below name what is wrong
        t = d.time if time is None else time
        if not (np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()):
            raise DivergenceError(f"non-finite state at t={t:.4f} s")
        speed = np.abs(d.qvel)
        if speed.max() > self.qvel_limit:
            i = int(speed.argmax())
            joint = mujoco.mj_id2name(
                self.model, mujoco.mjtObj.mjOBJ_JOINT, int(self.model.dof_jntid[i])
            )
            raise DivergenceError(
                f"joint {joint} speed {speed[i]:.3g} rad/s beyond the limit {self.qvel_limit:g} "
                f"rad/s at t={t:.4f} s"
            )
        counts = d.warning.number  # (mjNWARNING,) array: no Python object per slot
        if counts.any():
            name = mujoco.mjtWarning(int(np.flatnonzero(counts)[0])).name
            raise DivergenceError(f"MuJoCo warning {name} at t={t:.4f} s")


@numba.njit(cache=True)
def state_ok(qpos: np.ndarray, qvel: np.ndarray, warnings: np.ndarray, limit: float) -> bool:
    """Finite qpos and qvel, every abs(qvel) <= ``limit`` [rad/s], and no MuJoCo warning."""
    for i in range(qpos.size):
        if not np.isfinite(qpos[i]):
            return False
    for i in range(qvel.size):
        if not (np.isfinite(qvel[i]) and abs(qvel[i]) <= limit):
            return False
    for i in range(warnings.size):
        if warnings[i] != 0:
            return False
    return True
