"""The contact tasks with ``action="admittance"``: the agent commands the outer loop's f*.

``contact``, ``press3d`` and ``wipe`` (``suite.load(..., task_kwargs={"action": "admittance"})``
or ``gymnasium.make(id, action="admittance")``) then run the app's own contact loop
(``run.contact_loop.ContactLoop``, one row) of ``experiment=full_stack``, ``press3d`` or ``wipe``:
the inner loop (``inner``, ``prbfnn`` by default) settles the start pose for ``settle_s``, the
surface is placed, and each step is one outer sample k (``env.period_s``) whose outer controller is
the agent (``CommandOuter``):

- **Action** a in [-1, 1] (1,): the commanded interaction force f* = ``force_limit_N`` a [N]
  (the part's ``force_limit_N``, 30 N by default: f* is bounded to it anyway, so [-1, 1] spans
  exactly the forces the loop can demand; < 0 pushes into the surface as the plugin's f does).
  An action outside [-1, 1] is clipped. The loop's own admittance turns f* into the modified
  reference x_r (``reference=integral``: x_r += k_f (f − f*), bounded to [min(x_r(0),
  min_depth_m), max_depth_m]), then, per physics step, the smoothing filter, CLIK and the inner
  torque loop run as in ``experiment=full_stack``.
- **Observation**: ``x`` [m] (the hand along the inward normal u, > 0 inside), ``x_d`` [m] (eq.
  (54) with the part's restarts), ``force`` [N] (the force along u as the ``sensor`` measures
  it, what the outer controllers read), ``x_r`` [m] (the reference the integral admittance holds:
  the state it integrates from), ``time`` [s] (from the contact phase's start), each (1,).
- **Reward** of the step from sample k to k + 1: −r_{k+1} / ``cost_scale``, r = S (x − x_d)² +
  R (f / force_scale)² the stage cost of (57) (``rl.model_env.stage_cost``, as ``Admittance-v0``)
  on the true force at the sample the action led to; ``cost_scale`` = 1e-3 by default.

f* rather than an offset of x_r: f* is the action of the paper's outer loop (58) and of
``Admittance-v0``, so a policy of the model level acts here unchanged in kind; the loop's own
admittance keeps x_r within its bounds and the command within ``force_limit_N``, so no action can
drive the hand past ``max_depth_m``; and the LQR's f* = iota chi, fed back as the action,
reproduces the app's full loop with ``outer=lqr`` (``tests/test_suite_admittance.py``).
"""

from __future__ import annotations

import collections
import math
from collections.abc import Mapping, Sequence
from typing import Any

import dm_env
import mujoco
import numpy as np
from dm_control.rl import control
from dm_env import specs

from admittance_bench.assets import scene_path
from admittance_bench.env.presets import plugin_config
from admittance_bench.errors import ConfigError, invalid
from admittance_bench.metrics import force_metrics, quadratic_cost
from admittance_bench.rl.model_env import stage_cost
from admittance_bench.run.bounds import located
from admittance_bench.run.contact_loop import ContactLoop, ContactTask, Measured
from admittance_bench.suite.actions import check_action
from admittance_bench.suite.environment import app_config, check_random
from admittance_bench.suite.physics import BaxterPhysics

ACTIONS = ("torque", "admittance")
PARTS = {"contact": "full_stack", "press3d": "press3d", "wipe": "wipe"}  # task -> experiment
OBSERVATIONS = ("x", "x_d", "force", "x_r", "time")
COMMAND_OUTER = [  # the outer controller that applies the agent's command
    "outer=custom", "outer._target_=admittance_bench.suite.admittance_level.CommandOuter",
]  # fmt: skip
SEED_HIGH = 2**31 - 1  # an episode's seed is drawn from the task's RandomState below it


class CommandOuter:
    """The outer controller of ``action="admittance"``: f* is ``command`` (set by the environment
    before each sample, in the outer loop's units f / (force_scale ell)); it learns nothing and
    reports the gain zero (the agent's gain is unknown)."""

    def __init__(self) -> None:
        self.n_runs = 0
        self.command = np.zeros((0, 1))

    def reset(self, n_runs: int, seed: Any) -> None:
        self.n_runs = n_runs
        self.command = np.zeros((n_runs, 1))

    def admittance_gain(self, k: int) -> np.ndarray:
        return np.zeros((self.n_runs, 1, 2))

    def act(self, chi: np.ndarray, k: int) -> np.ndarray:
        return self.command.copy()

    def update(
        self, chi: np.ndarray, f: np.ndarray, chi_next: np.ndarray, k: int,
        learn: np.ndarray | None = None,
    ) -> None:  # fmt: skip
        """Nothing to learn: the agent learns outside."""

    def diagnostics(self) -> dict[str, Any]:
        return {}


def loop_task(task_name: str, cfg: Any) -> ContactTask:
    """The app's contact task of ``task_name`` (``full_stack``'s, or ``press3d``'s / ``wipe``'s)."""
    if task_name == "contact":
        from admittance_bench.run.full_stack import FullStackTask

        return FullStackTask(cfg)
    from admittance_bench.run.interaction import SurfaceTask

    return SurfaceTask(PARTS[task_name], cfg)


def _check_time_limit(limit: Any) -> None:
    if isinstance(limit, bool) or not (
        isinstance(limit, int | float) and math.isfinite(limit) and limit > 0
    ):
        raise invalid("time_limit", limit, "a finite duration > 0 [s] with action='admittance'")


def check_action_option(action: Any) -> None:
    if not isinstance(action, str) or action not in ACTIONS:
        raise invalid("action", action, f"one of {list(ACTIONS)}")


class CommandTask:
    """One episode after another of the contact loop with the agent as its outer controller.

    ``random`` (a seed or ``numpy.random.RandomState``) draws each episode's seed (``seed``), which
    is the app's ``seed``: the inner controller's, the sensor's and x_d's restart streams."""

    def __init__(
        self, task_name: str, overrides: Sequence[str], time_limit: float | None, random: Any,
        cost_scale: float,
    ):  # fmt: skip
        from admittance_bench.config.validate import validate

        if not (isinstance(cost_scale, int | float) and math.isfinite(cost_scale)
                and cost_scale > 0):  # fmt: skip
            raise invalid("cost_scale", cost_scale, "a number > 0")
        if time_limit is not None:
            _check_time_limit(time_limit)
        part = PARTS[task_name]
        self.task_name, self.part_name = task_name, part
        # the exploration mode "force": f* as commanded (the other modes replace it by iota chi)
        loose = ["exploration=force", "greedy_after_s=0.0"] if part == "full_stack" else []
        self.overrides = [
            f"experiment={part}", *overrides, "recorder=off",
            *(f"experiment.{part}.{o}" for o in loose),
        ]  # fmt: skip
        cfg = self.cfg = app_config([*self.overrides, *COMMAND_OUTER])
        block = cfg.experiment[part]
        if str(block.reference) != "integral":
            raise invalid(
                f"experiment.{part}.reference", str(block.reference),
                "integral with action='admittance' (solve needs the agent's gain)",
            )  # fmt: skip
        period = float(cfg.env.period_s)
        limit = float(block.duration_s) if time_limit is None else float(time_limit)
        self.samples = max(1, round(limit / period))
        self.eval_start_s = float(block.eval_start_s)
        # the loop's episode is time_limit's samples (its own metrics' window is not used)
        block.duration_s, block.eval_start_s = self.samples * period, 0.0
        validate(cfg)
        check_random(random)
        self.random = random if isinstance(random, np.random.RandomState) else (
            np.random.RandomState(random))  # fmt: skip
        self.period, self.cost_scale = period, float(cost_scale)
        self.force_limit_N = float(block.force_limit_N)
        self.S, self.R = float(self.cfg.admittance.S), float(self.cfg.admittance.R)
        self.seed = 0
        self.loop: ContactLoop | None = None
        self.k = 0
        self.measured: Measured = ()
        self.reason: str | None = None
        self.rewards: list[float] = []

    def begin(self) -> None:
        """A new episode: the loop built for a seed drawn from ``random``, settled, in contact."""
        self.seed = int(self.random.randint(0, SEED_HIGH))
        self.cfg.seed = self.seed
        loop = self.loop = ContactLoop(
            loop_task(self.task_name, self.cfg), [self.cfg], "outer", "inner", lambda _: None
        )
        with np.errstate(all="ignore"):
            loop.settle_arm()
            loop.start_contact()
        self.k, self.reason, self.rewards = 0, None, []
        self.command = loop.outers[0].ctrl
        self.measured = loop.measure()

    @property
    def alive(self) -> bool:
        return self.loop is not None and bool(self.loop.sim.alive[0])

    def advance(self, a: float) -> float:
        """Outer sample k with f* = force_limit_N a [N]; the stage cost r_{k+1} (NaN if the row
        diverged: ``reason`` says why)."""
        loop = self.loop
        assert loop is not None
        ell = float(loop.outer_step.ell)
        self.command.command[:] = self.force_limit_N * a / (loop.scale * ell)
        with np.errstate(all="ignore"):
            going = loop.sample(self.k, self.measured) and loop.sim.alive[0]
        self.k += 1
        if not going:
            self.reason = located(loop.sim.reasons[0], loop.labels[0], int(loop.died_at[0]))
            return math.nan
        self.measured = loop.measure()
        reading, _, _, _, x = self.measured
        cost = stage_cost(self.S, self.R, float(x[0]), float(loop.x_d[0]),
                          float(reading[0, 0]) / loop.scale)  # fmt: skip
        self.rewards.append(-cost / self.cost_scale)
        return cost

    def observation(self) -> collections.OrderedDict[str, np.ndarray]:
        loop = self.loop
        assert loop is not None
        _, _, f_meas, _, x = self.measured
        time = float(loop.sim.time[0] - loop.t_start[0])
        values = (x[0], loop.x_d[0], f_meas[0], loop.outer_step.x_r[0], time)
        return collections.OrderedDict(
            (name, np.array([float(v)])) for name, v in zip(OBSERVATIONS, values, strict=True)
        )

    def episode_metrics(self) -> dict[str, float]:
        """Over the samples taken so far (as the torque tasks' ``episode_metrics``, per outer
        sample): ``force_rms_N``, ``force_peak_abs_N``, ``force_final_abs_N``, ``cost`` (57) (the
        app's ``cost`` of the same run), ``position_rms_error_m`` over the window from
        ``eval_start_s``, ``reward_mean``, ``steps``."""
        loop = self.loop
        if loop is None or self.k == 0:
            raise invalid("episode_metrics", "before any step", "a call after env.step()")
        out, k = loop.out, self.k
        time, x, x_d, f = (out[name][0, :k] for name in ("time", "x", "x_d", "force_N"))
        metrics = force_metrics(time, f)
        metrics["cost"] = quadratic_cost(x, x_d, f / loop.scale, self.S, self.R)
        start = self.eval_start_s if time[-1] >= self.eval_start_s else float(time[0])
        inside = time >= start - 1e-9
        metrics["position_rms_error_m"] = float(np.sqrt(np.mean((x - x_d)[inside] ** 2)))
        mean = float(np.mean(self.rewards)) if self.rewards else math.nan
        return metrics | {"eval_start_s": start, "reward_mean": mean, "steps": k}


class AdmittanceLevelEnvironment(dm_env.Environment):
    """A contact task with ``action="admittance"`` as a ``dm_env`` environment (see the module).

    As the torque tasks' ``suite.environment.Environment``: ``step`` checks the action
    (``check_action``, one ``ActionError``, the episode goes on); a row that diverges (MuJoCo's
    instability, or one of the app's ``bounds``) ends the episode as dm_env's termination (reward
    0, ``termination_reason`` says why) and the next ``step`` starts a new one; the time limit ends
    it as a truncation (discount 1). ``task`` is the ``CommandTask`` (``random``,
    ``episode_metrics()``, ``loop``), ``physics`` a copy of the loop's state for drawing.
    """

    action_what = "force commands a (f* = force_limit_N a, clipped to [-1, 1])"

    def __init__(self, task: CommandTask, flat_observation: bool = False):
        self.task, self._flat = task, bool(flat_observation)
        self.termination_reason: str | None = None
        self._reset_next_step = True
        cfg = task.cfg
        part = cfg.experiment[task.part_name]
        file = str(cfg.scene.file) if task.part_name == "full_stack" else str(part.scene)
        self._draw = BaxterPhysics.from_scene(
            scene_path(file), plugin_config=plugin_config(cfg.env), timestep=cfg.scene.timestep_s
        )

    def control_timestep(self) -> float:
        return self.task.period

    @property
    def physics(self) -> BaxterPhysics:
        """A dm_control physics holding the loop's current state (for ``render``)."""
        loop = self.task.loop
        if loop is not None:
            data, draw = loop.sim.one.data, self._draw.data.ptr
            draw.qpos[:], draw.qvel[:] = data.qpos, data.qvel
            draw.mocap_pos[:], draw.mocap_quat[:] = data.mocap_pos, data.mocap_quat
            mujoco.mj_kinematics(self._draw.model.ptr, draw)
        return self._draw

    def _observation(self) -> collections.OrderedDict[str, np.ndarray]:
        observation = self.task.observation()
        return control.flatten_observation(observation) if self._flat else observation

    def reset(self) -> dm_env.TimeStep:
        self.termination_reason = None
        self.task.begin()
        self._reset_next_step = False
        return dm_env.restart(self._observation())

    def step(self, action: Any) -> dm_env.TimeStep:
        if self._reset_next_step:
            return self.reset()
        values = check_action(action, (1,), what=self.action_what)
        cost = self.task.advance(float(np.clip(values[0], -1.0, 1.0)))
        if math.isnan(cost):
            self._reset_next_step = True
            self.termination_reason = self.task.reason
            return dm_env.termination(reward=0.0, observation=self._observation())
        reward = -cost / self.task.cost_scale
        if self.task.k >= self.task.samples:
            self._reset_next_step = True
            return dm_env.truncation(reward=reward, observation=self._observation())
        return dm_env.transition(reward=reward, observation=self._observation())

    def action_spec(self) -> specs.BoundedArray:
        """a in [-1, 1] (1,): f* = force_limit_N a [N]."""
        return specs.BoundedArray((1,), np.float64, -1.0, 1.0, name="force_command")

    def observation_spec(self) -> Any:
        spec = collections.OrderedDict(
            (name, specs.Array((1,), np.float64, name=name)) for name in OBSERVATIONS
        )
        if not self._flat:
            return spec
        size = len(OBSERVATIONS)
        return collections.OrderedDict(
            observations=specs.Array((size,), np.float64, name="observations")
        )

    def close(self) -> None:
        self.task.loop = None


def admittance_environment(
    task_name: str, inner: Any, overrides: Sequence[str], time_limit: float | None, random: Any,
    cost_scale: float, init_noise_rad: float, environment_kwargs: Mapping[str, Any] | None,
) -> AdmittanceLevelEnvironment:  # fmt: skip
    """The ``action="admittance"`` environment of ``contact``, ``press3d`` or ``wipe`` with the
    inner controller ``inner`` (an option of the app's ``inner`` group)."""
    if not isinstance(inner, str) or not inner:
        raise invalid("inner", inner, "an option of the inner group, e.g. 'prbfnn'")
    if init_noise_rad != 0.0:
        raise invalid(
            "init_noise_rad", init_noise_rad,
            "0 with action='admittance' (the loop settles from the keyframe)",
        )  # fmt: skip
    kwargs = dict(environment_kwargs or {})
    for key in kwargs:
        if key != "flat_observation":
            raise invalid(
                "environment_kwargs", key,
                "only flat_observation with action='admittance' (a step is one outer sample)",
            )  # fmt: skip
    if not isinstance(kwargs.get("flat_observation", False), bool):
        raise ConfigError(
            f"flat_observation={kwargs['flat_observation']!r} is invalid: allowed is True or False"
        )
    task = CommandTask(task_name, [f"inner={inner}", *overrides], time_limit, random, cost_scale)
    return AdmittanceLevelEnvironment(task, bool(kwargs.get("flat_observation", False)))
