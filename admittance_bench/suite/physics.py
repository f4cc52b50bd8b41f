"""The dm_control physics of the Baxter scenes: read-only accessors for right arm and contact."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import mujoco
import numba
import numpy as np
from absl import logging
from dm_control import mujoco as dm_mujoco
from dm_control.mujoco import engine as dm_engine
from dm_control.mujoco.wrapper import core
from dm_control.rl import control

from admittance_bench.env.arm import ArmHold, hold_into
from admittance_bench.env.sim import CONTACT_SENSOR, load_model
from admittance_bench.errors import ModelError, RenderError
from admittance_bench.robot import RIGHT_ARM

HAND_SITE = "right_hand"
_RENDER_FAILURE: str | None = None  # why this process could not make an OpenGL context
SURFACE_SITE = "compliant_surface"


class BaxterPhysics(dm_mujoco.Physics):
    """``mujoco.Physics`` with the right arm (``RIGHT_ARM``), the hand and the contact sensor.

    Every accessor returns a copy: tasks read the state through them and never write it.

    The scene is compiled by ``admittance_bench.env.sim.load_model`` (so the ``env`` config replaces
    the
    contact plugin's attributes and ``scene.timestep_s`` the physics step, exactly as in the app)
    and
    wrapped in ``dm_control.mujoco.Physics`` through ``Physics.from_model``. The contact plugin is
    registered by ``import mujoco`` through our entry point, so nothing else is needed.

    The interaction direction u is the inward normal of the surface site (minus its z-axis, world +x
    in
    ``scene_contact.xml``); x = u · (p_hand − p_surface) [m] is the hand position along it, > 0
    inside
    (the same x as ``run/full_stack.py`` and the plugin's penetration δ).

    The arm no task uses is held by an ``ArmHold`` (PD + the true bias forces) that the physics
    applies
    at every physics step, as the experiments do: held once per control step (zero-order hold over
    10 ms) its PD on the light wrist joints is unstable and the left arm drifts by tenths of a
    radian
    within a second.
    """

    @classmethod
    def from_scene(
        cls,
        path: str | Path,
        *,
        plugin_config: Mapping[str, str] | None = None,
        timestep: float | None = None,
    ) -> BaxterPhysics:
        """Compile a scene with ``load_model`` (``ModelError`` if rejected) and wrap it."""
        model = load_model(path, plugin_config=plugin_config, timestep=timestep)
        physics = cls.from_model(core.MjModel(model))
        assert isinstance(physics, BaxterPhysics)
        return physics

    def _reload_from_data(self, data: core.MjData) -> None:
        super()._reload_from_data(data)
        m = self.model.ptr
        ids = []
        for name in RIGHT_ARM:
            j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
            a = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
            if j < 0 or a < 0:
                raise ModelError(f"the model has no joint and actuator named {name!r}")
            ids.append((j, a))
        self._qpos_adr = np.array([m.jnt_qposadr[j] for j, _ in ids])  # (7,)
        self._dof_adr = np.array([m.jnt_dofadr[j] for j, _ in ids])  # (7,)
        self._actuator = np.array([a for _, a in ids])  # (7,)
        self._hand = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, HAND_SITE)
        if self._hand < 0:
            raise ModelError(f"the model has no site named {HAND_SITE!r}")
        self._surface = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, SURFACE_SITE)
        sensor = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, CONTACT_SENSOR)
        self._contact_adr = int(m.sensor_adr[sensor]) if sensor >= 0 else -1
        self._contact_dim = int(m.sensor_dim[sensor]) if sensor >= 0 else 0
        self._hold: ArmHold | None = None

    def render(self, *args: Any, **kwargs: Any) -> np.ndarray:
        """dm_control's ``render``; ``RenderError`` (one line) when no OpenGL context can be made,
        and without trying again in this process (a second failed attempt can abort it)."""
        global _RENDER_FAILURE
        if _RENDER_FAILURE is None:
            try:
                return np.asarray(super().render(*args, **kwargs))
            except (RuntimeError, ImportError, OSError, mujoco.FatalError) as err:
                if self._contexts is not None:
                    raise  # a context exists: not a missing backend
                _RENDER_FAILURE = " ".join(str(err).split())
        raise RenderError(
            f"render() needs an OpenGL context and none could be made "
            f"(MUJOCO_GL={os.environ.get('MUJOCO_GL', '')!r}: {_RENDER_FAILURE}); "
            "without a display, install EGL (libegl1) or OSMesa (libosmesa6) or set "
            "MUJOCO_GL=egl or osmesa before the first import; every other method works"
        )

    def set_hold(self, hold: ArmHold | None) -> None:
        """Apply ``hold``'s torques to its actuators before every physics step (None: stop)."""
        self._hold = hold

    def step(self, nstep: int = 1) -> None:
        """``nstep`` physics steps, the hold's torques recomputed before each (same ``legacy_step``
        semantics: (mj_step2, mj_step1) n times is mj_step2, mj_step n − 1 times, mj_step1).

        What ``nstep`` calls of dm_control's ``step(1)`` do, without their Python: the hold's
        torques written into ``ctrl`` by one compiled call (``arm.hold_into``), then the same
        MuJoCo calls, then the same check for new MuJoCo warnings after every physics step
        (``PhysicsError`` with dm_control's message, or its log line inside
        ``suppress_physics_errors``)."""
        hold = self._hold
        if hold is None:
            super().step(nstep)
            return
        m, d = self.model.ptr, self.data.ptr
        ctrl, qpos, qvel, bias = d.ctrl, d.qpos, d.qvel, d.qfrc_bias
        act, q_hold, kp, kd = hold.actuator, hold.q_hold, hold.kp, hold.kd
        qpos_adr, dof_adr = hold.qpos_adr, hold.dof_adr
        warnings, before = self._warnings, self._warnings_before
        if not self.legacy_step:
            two = False
        else:
            two = m.opt.integrator != mujoco.mjtIntegrator.mjINT_RK4.value
        np.copyto(before, warnings)
        for _ in range(nstep):
            hold_into(ctrl, act, q_hold, kp, kd, qpos_adr, dof_adr, qpos, qvel, bias)
            if two:
                mujoco.mj_step2(m, d)
                mujoco.mj_step1(m, d)
            else:
                mujoco.mj_step(m, d)
                if self.legacy_step:  # RK4: dm_control syncs the derived fields
                    mujoco.mj_step1(m, d)
            if _new_warning(warnings, before):  # (then ``before`` is this step's counts)
                self._physics_warning()

    def _physics_warning(self) -> None:
        """What dm_control's ``check_invalid_state`` does on a new MuJoCo warning."""
        new = np.greater(self._warnings, self._warnings_before)
        names = np.compress(new, list(mujoco.mjtWarning.__members__))
        message = dm_engine._INVALID_PHYSICS_STATE.format(warning_names=", ".join(names))
        if self._warnings_cause_exception:
            raise control.PhysicsError(message)
        logging.warning(message)
        np.copyto(self._warnings_before, self._warnings)  # the next step's start

    def set_arm_torque(self, tau: np.ndarray) -> None:
        """Right-arm motor commands [N m] (7,), held over the next ``step``."""
        self.data.ctrl[self._actuator] = tau

    # the right arm
    def arm_ctrlrange(self) -> np.ndarray:
        """Torque limits of the right-arm motors [N m] (7, 2)."""
        return np.asarray(self.model.actuator_ctrlrange[self._actuator], dtype=float).copy()

    def arm_q(self) -> np.ndarray:
        """Right-arm joint positions [rad] (7,)."""
        return self.data.qpos[self._qpos_adr].copy()

    def arm_dq(self) -> np.ndarray:
        """Right-arm joint velocities [rad/s] (7,)."""
        return self.data.qvel[self._dof_adr].copy()

    def set_arm_q(self, q: np.ndarray) -> None:
        """Set the right-arm joint positions [rad] (7,) (episode initialization only)."""
        self.data.qpos[self._qpos_adr] = q

    # the hand and the compliant environment
    def hand_position(self) -> np.ndarray:
        """World position of the hand site [m] (3,)."""
        return self.data.site_xpos[self._hand].copy()

    @property
    def has_contact(self) -> bool:
        """Whether the scene has the contact plugin's sensor and the surface site."""
        return self._contact_adr >= 0 and self._surface >= 0

    def _require_contact(self) -> None:
        if not self.has_contact:
            raise ModelError(
                f"the model has no {CONTACT_SENSOR!r} sensor and {SURFACE_SITE!r} site: "
                "use a scene with the contact plugin (scene_contact.xml)"
            )

    def interaction_direction(self) -> np.ndarray:
        """u, the unit vector into the environment (minus the surface site's z-axis) (3,)."""
        self._require_contact()
        return -self.data.site_xmat[self._surface].reshape(3, 3)[:, 2].copy()

    def interaction_position(self) -> float:
        """x = u · (p_hand − p_surface) [m]: the hand along u, > 0 inside the environment."""
        self._require_contact()
        p_s = self.data.site_xpos[self._surface]
        return float(self.interaction_direction() @ (self.data.site_xpos[self._hand] - p_s))

    def contact(self) -> np.ndarray:
        """The plugin sensor [f [N], δ [m], K [N/m], C [N s/m], δ̇ [m/s]] (5,); f < 0 pushes back
        (the friction force, values 5..7 of the sensor, is ``friction``)."""
        self._require_contact()
        return self.data.sensordata[self._contact_adr : self._contact_adr + 5].copy()

    def friction(self) -> np.ndarray:
        """The plugin's tangential friction force on the hand, world frame [N] (3,)."""
        self._require_contact()
        if self._contact_dim < 8:
            return np.zeros(3)
        return self.data.sensordata[self._contact_adr + 5 : self._contact_adr + 8].copy()

    def surface_normal(self) -> np.ndarray:
        """The surface's outward unit normal, the surface site's z-axis (3,)."""
        return -self.interaction_direction()

    def place_surface(self, point: np.ndarray, normal: np.ndarray) -> None:
        """Move the surface's mocap body so that the surface site sits at ``point`` [m] (3,) with
        its z-axis along the outward ``normal`` (3,), by the shortest turn from its current one;
        then ``mj_forward``. ``ModelError`` if the site is not on a mocap body."""
        self._require_contact()
        m, d = self.model.ptr, self.data.ptr
        mocap = int(m.body_mocapid[m.site_bodyid[self._surface]])
        if mocap < 0:
            raise ModelError(f"site {SURFACE_SITE!r} is not on a mocap body: it cannot be moved")
        mujoco.mj_kinematics(m, d)
        n = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
        now = d.site_xmat[self._surface].reshape(3, 3)[:, 2].copy()
        axis = np.cross(now, n)
        turn = np.array([1.0, 0.0, 0.0, 0.0])
        if np.linalg.norm(axis) > 1e-12:
            angle = float(np.arctan2(np.linalg.norm(axis), now @ n))
            mujoco.mju_axisAngle2Quat(turn, axis / np.linalg.norm(axis), angle)
        elif now @ n < 0:  # opposite: half a turn about the site's x-axis
            mujoco.mju_axisAngle2Quat(turn, d.site_xmat[self._surface].reshape(3, 3)[:, 0], np.pi)
        quat = np.empty(4)
        mujoco.mju_mulQuat(quat, turn, d.mocap_quat[mocap].copy())
        d.mocap_quat[mocap] = quat
        mujoco.mj_kinematics(m, d)
        d.mocap_pos[mocap] += np.asarray(point, dtype=float) - d.site_xpos[self._surface]
        mujoco.mj_forward(m, d)


@numba.njit(cache=True)
def _new_warning(warnings: np.ndarray, before: np.ndarray) -> bool:
    """Whether a MuJoCo warning count went up since ``before`` (dm_control's test); when none
    did, ``before`` becomes the counts now (the next physics step's start)."""
    for i in range(warnings.size):
        if warnings[i] > before[i]:
            return True
    before[:] = warnings
    return False
