"""The seven-joint interaction tasks as dm_control tasks: ``press3d`` and ``wipe``."""

from __future__ import annotations

import collections
from typing import Any

import mujoco
import numpy as np

from admittance_bench.env.profiles import sample_index
from admittance_bench.errors import invalid
from admittance_bench.metrics import force_metrics
from admittance_bench.run.surface_task import path_offset, tangents
from admittance_bench.suite.physics import HAND_SITE, BaxterPhysics
from admittance_bench.suite.tasks import ArmTask, Observation


class SurfaceTask(ArmTask):
    """Press (and, with a ``path``, wipe) a planar compliant surface with the seven joints.

    Observation: ``q``, ``dq`` (7,); ``hand_pos`` [m] (3,); ``path_ref`` [m] (3,) (the tangential
    reference: the start point for ``press3d``); ``x``, ``x_d`` [m] (1,) along u; ``force`` [N]
    (1,), the plugin's normal f (< 0 pushes the hand back); ``friction`` [N] (3,), the tangential
    friction on the hand (world); ``surface_normal`` (3,); ``time`` [s] (1,). The environment's K
    and C are not observed. Reward: exp(−cost / cost_scale), in (0, 1].

    Args:
        normal: the surface's outward normal (3,).
        gap_m: the surface's distance ahead of the hand's start point along u [m].
        path: ``none``, ``line`` or ``circle``, at ``path_speed_m_s`` [m/s], size
            ``path_size_m`` [m], from ``path_start_s`` [s], ramped over ``path_ramp_s`` [s].
        period_s, force_scale, depth_m, xd_restart_s, G, S, R, cost_scale: as the app's.

    The right hand presses a planar compliant surface (the contact plugin's, on a mocap body) with
    all
    seven right-arm joints, from the task's start pose (``table``: hand pointing down at a table
    top;
    ``home`` for a wall). At every episode start the surface is placed as the app places it: through
    the hand's start point (``gap_m`` ahead of it along the interaction direction u = −n), its
    outward
    normal n the configured one (``experiment.<task>.surface``, ``tilt_deg``). ``wipe`` adds a
    tangential path reference on the surface (a line or a circle, ``run.surface_task.path_offset``)
    from ``path_start_s`` on; ``press3d`` holds the start point.

    Cost per step (the contact task's (53) along the normal, plus the tangential error):
    S (x − x_d)² + S |e_t|² + R (f / force_scale)², with x = u · (p_hand − p_surface) [m] (> 0
    inside), x_d = depth_m G^k (eq. (54), restarted every ``xd_restart_s``), e_t the hand's distance
    from the path reference within the surface plane [m] and f the plugin's normal force [N].
    """

    OBSERVATIONS = {"q": (7,), "dq": (7,), "hand_pos": (3,), "path_ref": (3,), "x": (1,),
                    "x_d": (1,), "force": (1,), "friction": (3,), "surface_normal": (3,),
                    "time": (1,)}  # fmt: skip

    def __init__(
        self, normal: np.ndarray, gap_m: float = 0.0, path: str = "none",
        path_speed_m_s: float = 0.05, path_size_m: float = 0.1, path_start_s: float = 1.0,
        path_ramp_s: float = 0.5, period_s: float = 0.01, force_scale: float = 1000.0,
        depth_m: float = 0.02, xd_restart_s: float = 2.5, G: float = 0.98, S: float = 1.0,
        R: float = 1.0, cost_scale: float = 1e-3, keyframe: str = "table",
        init_noise_rad: float = 0.0, eval_start_s: float = 2.0, random: Any = None,
    ):  # fmt: skip
        for key, value in (("period_s", period_s), ("force_scale", force_scale), ("R", R),
                           ("cost_scale", cost_scale)):  # fmt: skip
            if not (np.isfinite(value) and value > 0):
                raise invalid(key, value, "a number > 0")
        super().__init__(keyframe, init_noise_rad, eval_start_s, random)
        n = np.asarray(normal, dtype=float)
        self.normal = n / np.linalg.norm(n)  # (3,)
        self.tangents = tangents(self.normal)
        self.gap_m, self.path = float(gap_m), str(path)
        self.path_args = (float(path_speed_m_s), float(path_size_m), float(path_ramp_s))
        self.path_start_s = float(path_start_s)
        self.period_s, self.force_scale = float(period_s), float(force_scale)
        self.depth_m, self.G, self.S, self.R = float(depth_m), float(G), float(S), float(R)
        self.restart = max(0, int(round(xd_restart_s / period_s)))
        self.cost_scale = float(cost_scale)
        self.p_start = np.zeros(3)  # the hand at the start pose [m] (3,)

    def initialize_episode(self, physics: BaxterPhysics) -> None:
        """The keyframe (with its random start), then the surface through the hand's start
        point (that of the keyframe's pose, the same in every episode)."""
        super().initialize_episode(physics)
        model = physics.model.ptr
        scratch = mujoco.MjData(model)
        key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, self.keyframe)
        mujoco.mj_resetDataKeyframe(model, scratch, key)
        mujoco.mj_kinematics(model, scratch)
        self.p_start = scratch.site_xpos[model.site(HAND_SITE).id].copy()
        physics.place_surface(self.p_start - self.gap_m * self.normal, self.normal)

    def desired_position(self, t: float) -> float:
        """Eq. (54) restarted every ``xd_restart_s``: x_d = depth_m G^(k mod restart) [m]."""
        k = int(sample_index(t, self.period_s))
        return float(self.depth_m * self.G ** (k % self.restart if self.restart else k))

    def path_reference(self, t: float) -> np.ndarray:
        """The tangential reference at time t [s]: the start point plus the path's offset (3,)."""
        offset, _ = path_offset(self.path, t - self.path_start_s, *self.path_args[:2],
                                self.path_args[2], *self.tangents)  # fmt: skip
        return self.p_start + offset

    def tangential_error(self, physics: BaxterPhysics) -> np.ndarray:
        """The hand's offset from the path reference within the surface plane [m] (3,)."""
        e = physics.hand_position() - self.path_reference(physics.time())
        return e - (e @ self.normal) * self.normal

    def get_observation(self, physics: BaxterPhysics) -> Observation:
        f = physics.contact()[0]
        t = physics.time()
        return collections.OrderedDict(
            q=physics.arm_q(), dq=physics.arm_dq(), hand_pos=physics.hand_position(),
            path_ref=self.path_reference(t), x=np.array([physics.interaction_position()]),
            x_d=np.array([self.desired_position(t)]), force=np.array([f]),
            friction=physics.friction(), surface_normal=physics.surface_normal(),
            time=np.array([t]),
        )  # fmt: skip

    def step_cost(self, physics: BaxterPhysics) -> float:
        """S (x − x_d)² + S |e_t|² + R (f / force_scale)² (module docstring)."""
        e = physics.interaction_position() - self.desired_position(physics.time())
        e_t = self.tangential_error(physics)
        f_norm = physics.contact()[0] / self.force_scale
        return float(self.S * (e * e + e_t @ e_t) + self.R * f_norm * f_norm)

    def get_reward(self, physics: BaxterPhysics) -> float:
        return float(np.exp(-self.step_cost(physics) / self.cost_scale))

    def after_step(self, physics: BaxterPhysics) -> None:
        super().after_step(physics)
        reading = physics.contact()[0]
        f, t = float(reading), physics.time()
        x, x_d = physics.interaction_position(), self.desired_position(t)
        e_t = self.tangential_error(physics)
        contact = f * physics.interaction_direction() + physics.friction()  # on the hand [N]
        e, f_norm = x - x_d, reading / self.force_scale  # step_cost's expression, read once
        cost = float(self.S * (e * e + e_t @ e_t) + self.R * f_norm * f_norm)
        self._log["time"].append(t)
        self._log["x"].append(x)
        self._log["x_d"].append(x_d)
        self._log["force_N"].append(f)
        self._log["path_error_m"].append(float(np.linalg.norm(e_t)))
        self._log["contact_force_N"].append(float(np.linalg.norm(contact)))
        self._log["cost"].append(cost)
        self._log["reward"].append(float(np.exp(-cost / self.cost_scale)))  # get_reward's

    def episode_metrics(self) -> dict[str, float]:
        """Over the steps so far: ``force_rms_N``, ``force_peak_abs_N``, ``force_final_abs_N``
        (the normal force, as ``metrics.admittance``), ``cost`` (the summed step costs); over the
        window from ``eval_start_s``: ``position_rms_error_m`` (x − x_d), ``path_error_rms_m``,
        ``contact_loss_fraction`` (steps without contact force), ``contact_force_peak_abs_N``
        (|normal + friction|); ``reward_mean``, ``steps``."""
        log = self._logged()
        out = force_metrics(log["time"], log["force_N"])
        start = self._window_start(log["time"])
        inside = log["time"] >= start - 1e-9
        rms = lambda a: float(np.sqrt(np.mean(np.square(a[inside]))))  # noqa: E731
        out |= {
            "cost": float(np.sum(log["cost"])),
            "position_rms_error_m": rms(log["x"] - log["x_d"]),
            "path_error_rms_m": rms(log["path_error_m"]),
            "contact_loss_fraction": float(np.mean(log["force_N"][inside] >= 0.0)),
            "contact_force_peak_abs_N": float(np.max(log["contact_force_N"][inside])),
        }
        return out | {"eval_start_s": start, "reward_mean": float(np.mean(log["reward"])),
                      "steps": len(log["time"])}  # fmt: skip
