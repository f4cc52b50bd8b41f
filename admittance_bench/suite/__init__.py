"""The paper's tasks as dm_control environments (``dm_env``), registered with tags as in the suite,
and as Gymnasium environments ``admittance_bench/<Task>-v0`` (registered on import).
"""

# ```python
# from admittance_bench import suite
# env = suite.load("contact", task_kwargs={"random": 0, "env": "slow"})
# ```
#
# Tasks (``ALL_TASKS``; ``SUITE.tagged("paper")`` etc.):
#
# - ``tracking`` (benchmarking, paper): Sec. IV-A, right_s1 tracks q_d = sin(t / 10) from ``zero``.
# - ``contact`` (benchmarking, paper, contact): Fig. 1's interaction with the compliant plugin,
#   ``env`` selectable (``paper``, ``constant``, ``slow``), reward from the cost (53).
# - ``contact_constant``, ``contact_slow`` (benchmarking, contact): ``contact`` on those profiles.
# - ``press3d``, ``wipe`` (benchmarking, contact, seven_joint): the app's ``experiment=press3d`` and
#   ``experiment=wipe``: all seven joints press a planar surface at its configured pose, ``wipe``
#   along a tangential path against friction (``suite/surface.py``).
# - ``action="admittance"`` (``contact``, ``press3d``, ``wipe``): the agent commands the outer
#   loop's force f* of the app's contact loop, not the torques (``suite/admittance_level.py``).
#
# Every factory takes ``time_limit`` [s] (default: the app's experiment duration), ``random``
# (seed),
# ``overrides`` (Hydra overrides of the app's config, e.g. ``["admittance.S=2"]``), task options,
# and
# ``environment_kwargs`` (``control_timestep`` [s], default 0.01 s = 10 physics steps; or
# ``n_sub_steps``; ``flat_observation``; ``legacy_step``). ``env.task.episode_metrics()`` gives the
# episode's metrics. ``gymnasium.make(env_id(name), **options)`` takes the same options as keywords
# (``suite/gymnasium_env.py``).

from __future__ import annotations

import inspect
from collections.abc import Mapping, Sequence
from typing import Any

from dm_control.rl import control
from dm_control.utils import containers

from admittance_bench.assets import scene_path
from admittance_bench.config.experiment import start_keyframe
from admittance_bench.env.presets import plugin_config
from admittance_bench.errors import ConfigError, invalid
from admittance_bench.run.surface_task import surface_normal
from admittance_bench.suite.admittance_level import (
    AdmittanceLevelEnvironment,
    admittance_environment,
    check_action_option,
)
from admittance_bench.suite.environment import (
    app_config,
    check_overrides,
    check_random,
    make_environment,
)
from admittance_bench.suite.physics import BaxterPhysics
from admittance_bench.suite.registration import env_id, register_all, register_model_level
from admittance_bench.suite.surface import SurfaceTask
from admittance_bench.suite.tasks import ContactTask, TrackingTask

SUITE = containers.TaggedTasks()
TRACKING_CONTROL_TIMESTEP = 0.01  # [s]: 100 Hz torque commands, 10 physics steps of 1 ms


@SUITE.add("benchmarking", "paper")
def tracking(
    time_limit: float | None = None, random: Any = None, overrides: Sequence[str] = (),
    error_scale_rad: float = 0.05, init_noise_rad: float = 0.0,
    environment_kwargs: Mapping[str, Any] | None = None,
) -> control.Environment:  # fmt: skip
    """Sec. IV-A in MuJoCo: ``experiment.tracking`` of the app (joint, amplitude, time scale,
    keyframe, scene, evaluation window, duration), ``scene.timestep_s``; reward from |e| [rad]."""
    cfg = app_config(overrides)
    part = cfg.experiment.tracking
    physics = BaxterPhysics.from_scene(scene_path(part.scene), timestep=cfg.scene.timestep_s)
    task = TrackingTask(
        joint=part.joint, amplitude_rad=part.amplitude_rad, time_scale_s=part.time_scale_s,
        error_scale_rad=error_scale_rad, keyframe=part.keyframe, init_noise_rad=init_noise_rad,
        eval_start_s=part.eval_start_s, random=random,
    )  # fmt: skip
    limit = float(part.duration_s) if time_limit is None else time_limit
    return make_environment(physics, task, limit, TRACKING_CONTROL_TIMESTEP, environment_kwargs)


@SUITE.add("benchmarking", "paper", "contact")
def contact(
    time_limit: float | None = None, random: Any = None, env: str = "paper",
    overrides: Sequence[str] = (), cost_scale: float = 1e-3, init_noise_rad: float = 0.0,
    action: str = "torque", inner: str = "prbfnn",
    environment_kwargs: Mapping[str, Any] | None = None,
) -> control.Environment | AdmittanceLevelEnvironment:  # fmt: skip
    """Fig. 1's interaction in MuJoCo with the ``env`` profile of the app (``env=<name>``): the
    contact plugin configured by ``plugin_config``, x_d, S, R, G, depth and duration from
    ``experiment.full_stack`` and ``admittance``; control period ``env.period_s`` by default.
    ``action="admittance"``: the agent commands the outer loop of ``experiment=full_stack``
    (``suite/admittance_level.py``), ``inner`` its inner controller."""
    envs = env_profiles()
    if not isinstance(env, str) or env not in envs:
        raise ConfigError(f"env={env!r} is invalid: allowed is one of {envs}")
    if _admittance(action, inner, overrides):
        over = [f"env={env}", *overrides]
        return admittance_environment(
            "contact", inner, over, time_limit, random, cost_scale, init_noise_rad,
            environment_kwargs,
        )  # fmt: skip
    cfg = app_config([f"env={env}", *overrides])
    part = cfg.experiment.full_stack
    physics = BaxterPhysics.from_scene(
        scene_path(cfg.scene.file),
        plugin_config=plugin_config(cfg.env),
        timestep=cfg.scene.timestep_s,
    )
    if not physics.has_contact:
        raise invalid(
            "scene.file", cfg.scene.file, "a scene with the contact plugin", "for contact"
        )
    task = ContactTask(
        period_s=cfg.env.period_s, force_scale=cfg.env.force_scale, depth_m=part.depth_m,
        G=cfg.admittance.G, S=cfg.admittance.S, R=cfg.admittance.R, cost_scale=cost_scale,
        keyframe=cfg.scene.keyframe, init_noise_rad=init_noise_rad, eval_start_s=part.eval_start_s,
        random=random,
    )  # fmt: skip
    limit = float(part.duration_s) if time_limit is None else time_limit
    return make_environment(physics, task, limit, float(cfg.env.period_s), environment_kwargs)


@SUITE.add("benchmarking", "contact")
def contact_constant(**kwargs: Any) -> control.Environment | AdmittanceLevelEnvironment:
    """``contact`` on ``env=constant`` (eq. (76) frozen at k = 0)."""
    return contact(env="constant", **kwargs)


@SUITE.add("benchmarking", "contact")
def contact_slow(**kwargs: Any) -> control.Environment | AdmittanceLevelEnvironment:
    """``contact`` on ``env=slow`` (eq. (76) varying 20 times more slowly)."""
    return contact(env="slow", **kwargs)


def _admittance(action: Any, inner: Any, overrides: Any) -> bool:
    """Whether the task's action is the admittance's command (``action``, ``inner`` checked)."""
    check_action_option(action)
    check_overrides(overrides)
    if action == "torque" and inner != "prbfnn":
        raise invalid("inner", inner, "'prbfnn' (unused) with action='torque'; "
                      "an inner controller runs with action='admittance'")  # fmt: skip
    return action == "admittance"


def _surface_task(
    task: str, time_limit: float | None, random: Any, env: str, overrides: Sequence[str],
    cost_scale: float, init_noise_rad: float, action: str, inner: str,
    environment_kwargs: Mapping[str, Any] | None,
) -> control.Environment | AdmittanceLevelEnvironment:  # fmt: skip
    """``experiment=<task>`` of the app as a dm_control environment (``suite/surface.py``)."""
    envs = env_profiles()
    if not isinstance(env, str) or env not in envs:
        raise ConfigError(f"env={env!r} is invalid: allowed is one of {envs}")
    if _admittance(action, inner, overrides):
        over = [f"env={env}", *overrides]
        return admittance_environment(
            task, inner, over, time_limit, random, cost_scale, init_noise_rad, environment_kwargs
        )
    cfg = app_config([f"experiment={task}", f"env={env}", *overrides])
    part = cfg.experiment[task]
    physics = BaxterPhysics.from_scene(
        scene_path(part.scene), plugin_config=plugin_config(cfg.env),
        timestep=cfg.scene.timestep_s,
    )  # fmt: skip
    if not physics.has_contact:
        raise invalid(f"experiment.{task}.scene", part.scene, "a scene with the contact plugin")
    surface = SurfaceTask(
        normal=surface_normal(str(part.surface), float(part.tilt_deg)), gap_m=part.gap_m,
        path=part.path, path_speed_m_s=part.path_speed_m_s, path_size_m=part.path_size_m,
        path_start_s=part.path_start_s, path_ramp_s=part.path_ramp_s, period_s=cfg.env.period_s,
        force_scale=cfg.env.force_scale, depth_m=part.depth_m, xd_restart_s=part.xd_restart_s,
        G=cfg.admittance.G, S=cfg.admittance.S, R=cfg.admittance.R, cost_scale=cost_scale,
        keyframe=start_keyframe(part), init_noise_rad=init_noise_rad,
        eval_start_s=part.eval_start_s, random=random,
    )  # fmt: skip
    limit = float(part.duration_s) if time_limit is None else time_limit
    return make_environment(physics, surface, limit, float(cfg.env.period_s), environment_kwargs)


@SUITE.add("benchmarking", "contact", "seven_joint")
def press3d(
    time_limit: float | None = None, random: Any = None, env: str = "paper",
    overrides: Sequence[str] = (), cost_scale: float = 1e-3, init_noise_rad: float = 0.0,
    action: str = "torque", inner: str = "prbfnn",
    environment_kwargs: Mapping[str, Any] | None = None,
) -> control.Environment | AdmittanceLevelEnvironment:  # fmt: skip
    """``experiment=press3d``: all seven joints press the configured surface (``surface``,
    ``tilt_deg``, ``gap_m``, depth, duration from ``experiment.press3d``), the hand's tangential
    position held; the ``env`` profile in the plugin."""
    return _surface_task("press3d", time_limit, random, env, overrides, cost_scale,
                         init_noise_rad, action, inner, environment_kwargs)  # fmt: skip


@SUITE.add("benchmarking", "contact", "seven_joint")
def wipe(
    time_limit: float | None = None, random: Any = None, env: str = "paper",
    overrides: Sequence[str] = (), cost_scale: float = 1e-3, init_noise_rad: float = 0.0,
    action: str = "torque", inner: str = "prbfnn",
    environment_kwargs: Mapping[str, Any] | None = None,
) -> control.Environment | AdmittanceLevelEnvironment:  # fmt: skip
    """``experiment=wipe``: ``press3d`` plus a tangential path on the surface (``path``, speed,
    size from ``experiment.wipe``) against the plugin's friction (``env.friction_*``)."""
    return _surface_task("wipe", time_limit, random, env, overrides, cost_scale,
                         init_noise_rad, action, inner, environment_kwargs)  # fmt: skip


def env_profiles() -> list[str]:
    """The ``env`` options of the app (``configs/env/*.yaml``)."""
    from admittance_bench.assets import config_dir

    return sorted(p.stem for p in (config_dir() / "env").glob("*.yaml"))


ALL_TASKS: tuple[str, ...] = tuple(SUITE)
BENCHMARKING: tuple[str, ...] = tuple(
    name for name in SUITE if name in SUITE.tagged("benchmarking")
)
PAPER: tuple[str, ...] = tuple(name for name in SUITE if name in SUITE.tagged("paper"))


def task_options(task_name: str) -> list[str]:
    """The ``task_kwargs`` a registered task's factory takes (``contact_*``: ``contact``'s but
    ``env``, which they fix)."""
    fixed = task_name.startswith("contact_")
    factory = contact if fixed else SUITE[task_name]
    names = [p for p in inspect.signature(factory).parameters if p != "environment_kwargs"]
    return [p for p in names if not (fixed and p == "env")]


def load(
    task_name: str,
    task_kwargs: Mapping[str, Any] | None = None,
    environment_kwargs: Mapping[str, Any] | None = None,
) -> control.Environment | AdmittanceLevelEnvironment:
    """The environment of a registered task, like ``dm_control.suite.load`` without a domain.

    ``task_kwargs`` go to the task's factory (``time_limit``, ``random``, ``overrides``, ...),
    ``environment_kwargs`` to ``control.Environment``. Unknown names raise ``ConfigError``.
    """
    if not isinstance(task_name, str) or task_name not in SUITE:
        raise ConfigError(
            f"task_name={task_name!r} is invalid: allowed is one of {list(ALL_TASKS)}"
        )
    for name, given in (("task_kwargs", task_kwargs), ("environment_kwargs", environment_kwargs)):
        if given is not None and not isinstance(given, Mapping):
            raise ConfigError(
                f"{name}={given!r} is invalid: allowed is a dict of keyword arguments"
            )
    kwargs = dict(task_kwargs or {})
    allowed = task_options(task_name)
    for key in kwargs:
        if key not in allowed:
            raise invalid("task_kwargs", key, f"one of {allowed} for {task_name!r}")
    check_random(kwargs.get("random"))
    check_overrides(kwargs.get("overrides", ()))
    return SUITE[task_name](environment_kwargs=environment_kwargs, **kwargs)


register_all(ALL_TASKS)  # the Gymnasium ids admittance_bench/<Task>-v0
register_model_level()  # admittance_bench/Admittance-v0 (suite/admittance_env.py)

__all__ = ["ALL_TASKS", "BENCHMARKING", "PAPER", "SUITE", "BaxterPhysics", "ContactTask",
           "SurfaceTask", "TrackingTask", "env_id", "load", "task_options"]  # fmt: skip
