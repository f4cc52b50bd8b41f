"""The suite's environment: the app's config, the control period check and ``control.Environment``.

Tasks are built from the same composed Hydra config as ``admittance-bench`` (``compose_config``,
then the app's range checks), so ``env=slow`` or ``admittance.S=2`` mean exactly what they mean on
the command line. The control period must be a whole number (>= 1) of physics steps, as in
dm_control; here a bad one fails with a one-line ``ConfigError`` before any episode runs.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from dm_control.rl import control
from omegaconf import DictConfig

from admittance_bench.config.validate import validate
from admittance_bench.errors import invalid
from admittance_bench.run.compose import compose_config

ENVIRONMENT_KEYS = ("control_timestep", "n_sub_steps", "flat_observation", "legacy_step")
STEP_TOL = 1e-8  # relative: control_timestep / timestep may be this far from a whole number


def app_config(overrides: Sequence[str]) -> DictConfig:
    """The app's config with these overrides, range-checked (``ConfigError`` naming the key)."""
    if isinstance(overrides, str):
        raise invalid("overrides", overrides, "a list of 'key=value' strings")
    cfg = compose_config(list(overrides))
    validate(cfg)
    return cfg


def sub_steps(
    physics_timestep: float, control_timestep: float | None = None, n_sub_steps: int | None = None
) -> int:
    """Physics steps per control step: ``n_sub_steps``, or control_timestep [s] / timestep [s]."""
    if control_timestep is not None and n_sub_steps is not None:
        raise invalid(
            "environment_kwargs",
            {"control_timestep": control_timestep, "n_sub_steps": n_sub_steps},
            "one of control_timestep and n_sub_steps",
        )
    if n_sub_steps is not None:
        if isinstance(n_sub_steps, bool) or not isinstance(n_sub_steps, int) or n_sub_steps < 1:
            raise invalid("n_sub_steps", n_sub_steps, "an integer >= 1")
        return n_sub_steps
    if control_timestep is None:
        return 1
    ratio = control_timestep / physics_timestep if _finite(control_timestep) else math.nan
    n = round(ratio) if math.isfinite(ratio) else 0
    if n < 1 or abs(ratio - n) > STEP_TOL * n:
        raise invalid(
            "control_timestep",
            control_timestep,
            f"a whole multiple (>= 1) of the physics timestep {physics_timestep!r} s",
        )
    return n


def _finite(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def make_environment(
    physics: control.Physics,
    task: control.Task,
    time_limit: float,
    default_control_timestep: float,
    environment_kwargs: Mapping[str, Any] | None = None,
) -> control.Environment:
    """``control.Environment`` over ``physics`` and ``task``; episodes of round(T / dt_c) steps.

    Args:
        time_limit: episode length T [s] (> 0, or ``inf``), rounded to whole control steps.
        default_control_timestep: dt_c [s] unless ``environment_kwargs`` sets ``control_timestep``
            or ``n_sub_steps``.
        environment_kwargs: ``control_timestep`` [s], ``n_sub_steps``, ``flat_observation``,
            ``legacy_step`` of ``control.Environment``.
    """
    kwargs = dict(environment_kwargs or {})
    for key in kwargs:
        if key not in ENVIRONMENT_KEYS:
            raise invalid("environment_kwargs", key, f"one of {list(ENVIRONMENT_KEYS)}")
    if "control_timestep" not in kwargs and "n_sub_steps" not in kwargs:
        kwargs["control_timestep"] = default_control_timestep
    n = sub_steps(
        physics.timestep(), kwargs.pop("control_timestep", None), kwargs.pop("n_sub_steps", None)
    )
    if not (isinstance(time_limit, int | float) and time_limit > 0 and not math.isnan(time_limit)):
        raise invalid("time_limit", time_limit, "a duration > 0 [s] or inf")
    dt_c = physics.timestep() * n
    if math.isfinite(time_limit):
        # dm_control ends the episode at the first step count >= time_limit / dt_c; half a step
        # below the whole count keeps float rounding from adding or dropping a step
        steps = max(1, round(time_limit / dt_c))
        time_limit = (steps - 0.5) * dt_c
    return control.Environment(physics, task, time_limit=time_limit, n_sub_steps=n, **kwargs)
