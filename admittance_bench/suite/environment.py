"""The suite's environment: the app's config, the control period check and ``control.Environment``.

Tasks are built from the same composed Hydra config as ``admittance-bench`` (``compose_config``,
then the app's range checks), so ``env=slow`` or ``admittance.S=2`` mean exactly what they mean on
the command line. The control period must be a whole number (>= 1) of physics steps, as in
dm_control; here a bad one fails with a one-line ``ConfigError`` before any episode runs.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

import dm_env
import numpy as np
from dm_control.rl import control
from dm_env import specs
from omegaconf import DictConfig

from admittance_bench.config.validate import validate
from admittance_bench.errors import ConfigError, invalid
from admittance_bench.run.compose import compose_config
from admittance_bench.suite.actions import check_action

ENVIRONMENT_KEYS = ("control_timestep", "n_sub_steps", "flat_observation", "legacy_step")
STEP_TOL = 1e-8  # relative: control_timestep / timestep may be this far from a whole number


def app_config(overrides: Sequence[str]) -> DictConfig:
    """The app's config with these overrides, range-checked (``ConfigError`` naming the key).

    Hydra's composition errors (an unknown option or key, a value of the wrong type) are the
    command line's one line (``launch.preflight.one_line``), prefixed with ``overrides``.
    """
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    from admittance_bench.launch.preflight import one_line

    check_overrides(overrides)
    try:
        with _own_hydra():
            cfg = compose_config(list(overrides))
    except (HydraException, OmegaConfBaseException) as err:
        raise ConfigError(f"overrides: {one_line(err, overrides)}") from None
    validate(cfg)
    return cfg


@contextlib.contextmanager
def _own_hydra() -> Iterator[None]:
    """Compose with the app's own config even inside a running Hydra app (``experiment=train_rl``
    builds a suite task; a user's Hydra script may too): its global Hydra state is set aside and
    put back afterwards."""
    from hydra.core.global_hydra import GlobalHydra

    state = GlobalHydra.instance()
    running = state.hydra if state.is_initialized() else None
    state.clear()
    try:
        yield
    finally:
        state.clear()
        if running is not None:
            state.initialize(running)


def check_overrides(overrides: Any) -> None:
    """``overrides`` is a list (or tuple) of Hydra override strings."""
    if not isinstance(overrides, list | tuple) or not all(isinstance(o, str) for o in overrides):
        raise ConfigError(
            f"overrides={overrides!r} is invalid: allowed is a list of 'key=value' strings"
        )


def check_random(random: Any) -> None:
    """``random`` as dm_control takes it: None, a seed in [0, 2**32 - 1] or a RandomState."""
    if random is None or isinstance(random, np.random.RandomState):
        return
    if isinstance(random, int | np.integer) and not isinstance(random, bool):
        if 0 <= random <= 2**32 - 1:
            return
    raise ConfigError(
        f"random={random!r} is invalid: allowed is None, an integer seed in [0, 2**32 - 1] or a "
        "numpy.random.RandomState"
    )


class Environment(control.Environment):
    """``control.Environment`` that checks its actions, ends an episode whose physics became
    unstable, and whose ``observation_spec`` honours ``flat_observation``.

    - ``step(action)`` raises ``ActionError`` (a ``ValueError``) for a NaN/Inf, a wrong shape or
      a non-real dtype (``suite.actions.check_action``) before MuJoCo sees it; the episode goes on.
    - A ``PhysicsError`` during a step (MuJoCo's instability warnings, from legal actions) ends
      the episode: the step is dm_env's termination (``StepType.LAST``, discount 0, reward 0,
      the observation of the state MuJoCo reset to), ``termination_reason`` says why, and the
      next ``step`` starts a new episode as after any last step.
    - dm_control flattens the observations but returns a task's own (unflattened) spec; here the
      spec is that of the flattened observation (one float64 array ``observations``), so a step
      conforms to its spec in every documented configuration (dm_env's conformance test).
    """

    termination_reason: str | None = None  # why the last episode ended early, else None
    _action_shape: tuple[int, ...] | None = None  # the action spec's shape, read on first step
    _reset_next_step: bool  # control.Environment's

    def reset(self) -> dm_env.TimeStep:
        self.termination_reason = None
        return super().reset()

    def step(self, action: Any) -> dm_env.TimeStep:
        if self._reset_next_step:
            return self.reset()
        if self._action_shape is None:  # the task's spec is fixed: built once, not per step
            self._action_shape = tuple(self.action_spec().shape)
        action = check_action(action, self._action_shape)
        start_s = float(self._physics.data.time)
        try:
            return super().step(action)
        except control.PhysicsError as err:
            self._reset_next_step = True
            self.termination_reason = (
                f"unstable physics in the control step from t={start_s:.4g} s: {err}"
            )
            observation = self._task.get_observation(self._physics)
            if self._flat_observation:
                observation = control.flatten_observation(observation)
            return dm_env.termination(reward=0.0, observation=observation)

    def observation_spec(self) -> Any:
        spec = super().observation_spec()
        if not self._flat_observation:
            return spec
        zeros = type(spec)((name, s.generate_value()) for name, s in spec.items())
        flat = control.flatten_observation(zeros)
        return type(flat)((k, specs.Array(v.shape, v.dtype, name=k)) for k, v in flat.items())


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
    return Environment(physics, task, time_limit=time_limit, n_sub_steps=n, **kwargs)
