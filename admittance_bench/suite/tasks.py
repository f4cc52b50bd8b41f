"""The dm_control tasks: joint tracking (Sec. IV-A) and the contact interaction (Fig. 1, cost (53)).

Both act on the right arm's seven motor torques (held over the control step) and hold the left arm
with ``ArmHold`` (PD plus the true bias forces, as in the experiments), which the task sets up at
every episode start and the physics applies at every physics step.
Each task logs what its metrics need after every step; ``episode_metrics()`` turns the log into
the numbers of ``admittance_bench.metrics`` over the episode so far.
"""

from __future__ import annotations

import collections
from typing import Any

import mujoco
import numpy as np
from dm_control.suite import base
from dm_env import specs

from admittance_bench.env.arm import ArmHold
from admittance_bench.env.profiles import sample_index
from admittance_bench.errors import ModelError, invalid
from admittance_bench.metrics import force_metrics, joint_error_metrics, quadratic_cost
from admittance_bench.robot import LEFT_ARM, RIGHT_ARM
from admittance_bench.run.tracking import desired
from admittance_bench.suite.physics import BaxterPhysics

Observation = collections.OrderedDict[str, np.ndarray]

HOLD_BANDWIDTH = 20.0  # ω [rad/s] of the left arm's hold: k_p = ω² M_ii, k_d = 2 ω M_ii


def left_arm_hold(model: mujoco.MjModel, data: mujoco.MjData) -> ArmHold:
    """``ArmHold`` of the left arm at its current pose, critically damped at ``HOLD_BANDWIDTH``.

    The gains scale with each joint's inertia M_ii [kg m²] (from ``data``'s last forward pass):
    ``ArmHold``'s default k_d = 20 N m s/rad on the wrist (M_ii ≈ 6e-4 kg m² on w2) gives
    k_d dt / M_ii ≈ 33 at dt = 1 ms, far past the explicit-damping bound 2, and the wrist
    oscillates at the torque limit as soon as rounding noise enters. Here 2 ω dt = 0.04.
    """
    hold = ArmHold(model, LEFT_ARM)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    inertia = np.diag(M)[hold.dof_adr]  # (7,)
    hold.kp = HOLD_BANDWIDTH**2 * inertia
    hold.kd = 2.0 * HOLD_BANDWIDTH * inertia
    hold.reset(data)
    return hold


def _vector(spec_shapes: dict[str, tuple[int, ...]]) -> collections.OrderedDict[str, specs.Array]:
    return collections.OrderedDict(
        (name, specs.Array(shape, np.float64, name=name)) for name, shape in spec_shapes.items()
    )


class ArmTask(base.Task):
    """What both tasks share: reset to a keyframe, torque action on the right arm, left arm held.

    Args:
        keyframe: the start pose (``home``, ``zero``).
        init_noise_rad: right-arm joints start uniformly within ± this of the keyframe [rad]
            (0: the paper's exact start; the task's ``random`` draws it).
        eval_start_s: start of the metrics' evaluation window [s].
        random: seed or ``numpy.random.RandomState`` (dm_control's convention).
    """

    OBSERVATIONS: dict[str, tuple[int, ...]] = {}

    def __init__(
        self, keyframe: str, init_noise_rad: float, eval_start_s: float, random: Any = None
    ):
        if not (np.isfinite(init_noise_rad) and init_noise_rad >= 0):
            raise invalid("init_noise_rad", init_noise_rad, "a number >= 0 [rad]")
        super().__init__(random=random)
        self.keyframe = keyframe
        self.init_noise_rad = float(init_noise_rad)
        self.eval_start_s = float(eval_start_s)
        self._hold: ArmHold | None = None
        self.q_start = np.zeros(7)  # the keyframe's right-arm pose [rad] (7,)
        self._log: dict[str, list[float]] = collections.defaultdict(list)

    def initialize_episode(self, physics: BaxterPhysics) -> None:
        model, data = physics.model.ptr, physics.data.ptr
        key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, self.keyframe)
        if key < 0:
            raise ModelError(f"the model has no keyframe named {self.keyframe!r}")
        mujoco.mj_resetDataKeyframe(model, data, key)
        self.q_start = physics.arm_q()
        if self.init_noise_rad > 0:
            noise = self.random.uniform(-self.init_noise_rad, self.init_noise_rad, size=7)
            physics.set_arm_q(self.q_start + noise)
        mujoco.mj_forward(model, data)
        self._hold = left_arm_hold(model, data)
        physics.set_hold(self._hold)
        self._log = collections.defaultdict(list)
        # base.Task.initialize_episode only recolours reward materials, which this scene lacks

    def action_spec(self, physics: BaxterPhysics) -> specs.BoundedArray:
        """Right-arm motor torques [N m] (7,), in ``RIGHT_ARM`` order, within the ctrlrange."""
        limits = physics.arm_ctrlrange()
        return specs.BoundedArray(
            (7,), np.float64, limits[:, 0], limits[:, 1], name="right_arm_torque"
        )

    def before_step(self, action: np.ndarray, physics: BaxterPhysics) -> None:
        """Command the torques [N m] (7,) to the right arm (the physics holds the left arm)."""
        tau = np.asarray(action, dtype=float)
        if tau.shape != (7,):
            raise invalid("action.shape", tau.shape, f"(7,) torques [N m] of {list(RIGHT_ARM)}")
        if self._hold is None:
            raise invalid("action", "before initialize_episode", "an action after env.reset()")
        physics.set_arm_torque(tau)

    def observation_spec(self, physics: BaxterPhysics) -> collections.OrderedDict[str, specs.Array]:
        return _vector(self.OBSERVATIONS)

    def _window_start(self, time: np.ndarray) -> float:
        """The evaluation window's start, or the episode's first sample if it ended before it."""
        return self.eval_start_s if time[-1] >= self.eval_start_s else float(time[0])

    def _logged(self) -> dict[str, np.ndarray]:
        if not self._log.get("time"):
            raise invalid("episode_metrics", "before any step", "a call after env.step()")
        return {name: np.asarray(values) for name, values in self._log.items()}


class TrackingTask(ArmTask):
    """Sec. IV-A: joint ``joint`` tracks q_d = A sin(t / T_s); the other right-arm joints stay put.

    Observation: ``q``, ``dq`` [rad, rad/s] (7,), ``q_d``, ``dq_d`` (7,) (the reference of every
    right-arm joint: the keyframe pose for the held ones) and ``time`` [s] (1,).
    Reward: exp(−|q_d − q| / error_scale_rad) of the tracked joint, in (0, 1].
    """

    OBSERVATIONS = {"q": (7,), "dq": (7,), "q_d": (7,), "dq_d": (7,), "time": (1,)}

    def __init__(
        self, joint: str = "right_s1", amplitude_rad: float = 1.0, time_scale_s: float = 10.0,
        error_scale_rad: float = 0.05, keyframe: str = "zero", init_noise_rad: float = 0.0,
        eval_start_s: float = 5.0, random: Any = None,
    ):  # fmt: skip
        if joint not in RIGHT_ARM:
            raise invalid("joint", joint, f"one of {list(RIGHT_ARM)}")
        if not (np.isfinite(error_scale_rad) and error_scale_rad > 0):
            raise invalid("error_scale_rad", error_scale_rad, "a number > 0 [rad]")
        if not (np.isfinite(time_scale_s) and time_scale_s > 0):
            raise invalid("time_scale_s", time_scale_s, "a number > 0 [s]")
        super().__init__(keyframe, init_noise_rad, eval_start_s, random)
        self.joint = RIGHT_ARM.index(joint)
        self.amplitude_rad, self.time_scale_s = float(amplitude_rad), float(time_scale_s)
        self.error_scale_rad = float(error_scale_rad)

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """q_d, q̇_d of the right arm at time t [s] (7,), (7,)."""
        q_d, dq_d = self.q_start.copy(), np.zeros(7)
        q_d[self.joint], dq_d[self.joint], _ = desired(t, self.amplitude_rad, self.time_scale_s)
        return q_d, dq_d

    def get_observation(self, physics: BaxterPhysics) -> Observation:
        q_d, dq_d = self.reference(physics.time())
        return collections.OrderedDict(
            q=physics.arm_q(), dq=physics.arm_dq(), q_d=q_d, dq_d=dq_d,
            time=np.array([physics.time()]),
        )  # fmt: skip

    def tracking_error(self, physics: BaxterPhysics) -> float:
        """e = q_d − q of the tracked joint [rad]."""
        return float(self.reference(physics.time())[0][self.joint] - physics.arm_q()[self.joint])

    def get_reward(self, physics: BaxterPhysics) -> float:
        return float(np.exp(-abs(self.tracking_error(physics)) / self.error_scale_rad))

    def after_step(self, physics: BaxterPhysics) -> None:
        super().after_step(physics)
        self._log["time"].append(physics.time())
        self._log["joint_error"].append(self.tracking_error(physics))
        self._log["reward"].append(self.get_reward(physics))

    def episode_metrics(self) -> dict[str, float]:
        """``max_abs_error_rad``, ``rms_error_rad``, ``eval_start_s`` (as ``metrics.tracking``)
        over the steps taken so far, plus ``reward_mean`` and ``steps``."""
        log = self._logged()
        out = joint_error_metrics(log["time"], log["joint_error"], self._window_start(log["time"]))
        return out | {"reward_mean": float(np.mean(log["reward"])), "steps": len(log["time"])}


class ContactTask(ArmTask):
    """Fig. 1's interaction: press the hand into the compliant environment along x_d, cost (53).

    x_d follows eq. (54), x_d,k+1 = G x_d,k from ``depth_m`` at the outer-loop samples k = t / T.
    Observation: ``q``, ``dq`` (7,); ``x``, ``x_d`` [m] (1,) along the interaction direction;
    ``force`` [N] (1,), the plugin's f (< 0 pushes the hand back); ``penetration`` δ [m] (1,);
    ``time`` [s] (1,). The environment's K and C are not observed (as for the critic).
    Reward: exp(−(S (x − x_d)² + R (f / force_scale)²) / cost_scale), in (0, 1].
    """

    OBSERVATIONS = {"q": (7,), "dq": (7,), "x": (1,), "x_d": (1,), "force": (1,),
                    "penetration": (1,), "time": (1,)}  # fmt: skip

    def __init__(
        self, period_s: float = 0.01, force_scale: float = 1000.0, depth_m: float = 0.02,
        G: float = 0.98, S: float = 1.0, R: float = 1.0, cost_scale: float = 1e-3,
        keyframe: str = "home", init_noise_rad: float = 0.0, eval_start_s: float = 2.0,
        random: Any = None,
    ):  # fmt: skip
        for key, value in (
            ("period_s", period_s),
            ("force_scale", force_scale),
            ("R", R),
            ("cost_scale", cost_scale),
        ):
            if not (np.isfinite(value) and value > 0):
                raise invalid(key, value, "a number > 0")
        if not (np.isfinite(S) and S >= 0):
            raise invalid("S", S, "a number >= 0")
        super().__init__(keyframe, init_noise_rad, eval_start_s, random)
        self.period_s, self.force_scale = float(period_s), float(force_scale)
        self.depth_m, self.G, self.S, self.R = float(depth_m), float(G), float(S), float(R)
        self.cost_scale = float(cost_scale)

    def desired_position(self, t: float) -> float:
        """Eq. (54): x_d = depth_m G^k at sample k = floor(t / T) [m]."""
        return float(self.depth_m * self.G ** sample_index(t, self.period_s))

    def get_observation(self, physics: BaxterPhysics) -> Observation:
        f, delta = physics.contact()[:2]
        t = physics.time()
        return collections.OrderedDict(
            q=physics.arm_q(), dq=physics.arm_dq(),
            x=np.array([physics.interaction_position()]), x_d=np.array([self.desired_position(t)]),
            force=np.array([f]), penetration=np.array([delta]), time=np.array([t]),
        )  # fmt: skip

    def step_cost(self, physics: BaxterPhysics) -> float:
        """S (x − x_d)² + R f_norm², the summand of (57) with f_norm = f / force_scale."""
        e = physics.interaction_position() - self.desired_position(physics.time())
        f_norm = physics.contact()[0] / self.force_scale
        return self.S * e * e + self.R * f_norm * f_norm

    def get_reward(self, physics: BaxterPhysics) -> float:
        return float(np.exp(-self.step_cost(physics) / self.cost_scale))

    def after_step(self, physics: BaxterPhysics) -> None:
        super().after_step(physics)
        t, x, f = physics.time(), physics.interaction_position(), physics.contact()[0]
        x_d = self.desired_position(t)
        e, f_norm = x - x_d, f / self.force_scale  # step_cost's and get_reward's expressions
        cost = self.S * e * e + self.R * f_norm * f_norm  # on the readings taken once
        self._log["time"].append(t)
        self._log["x"].append(x)
        self._log["x_d"].append(x_d)
        self._log["force_N"].append(float(f))
        self._log["reward"].append(float(np.exp(-cost / self.cost_scale)))

    def episode_metrics(self) -> dict[str, float]:
        """Over the steps taken so far: ``force_rms_N``, ``force_peak_abs_N``, ``force_final_abs_N``
        (as ``metrics.admittance``), ``cost`` (57) on the normalized force summed over the control
        steps (the app's value when control_timestep = period_s), ``position_rms_error_m`` of
        x − x_d over the window from ``eval_start_s``, ``reward_mean`` and ``steps``."""
        log = self._logged()
        out = force_metrics(log["time"], log["force_N"])
        out["cost"] = quadratic_cost(
            log["x"], log["x_d"], log["force_N"] / self.force_scale, self.S, self.R
        )
        start = self._window_start(log["time"])
        inside = log["time"] >= start - 1e-9
        out["position_rms_error_m"] = float(np.sqrt(np.mean((log["x"] - log["x_d"])[inside] ** 2)))
        return out | {"eval_start_s": start, "reward_mean": float(np.mean(log["reward"])),
                      "steps": len(log["time"])}  # fmt: skip
