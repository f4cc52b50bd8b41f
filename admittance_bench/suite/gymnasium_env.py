"""The suite's tasks as Gymnasium environments, registered as ``admittance_bench/<Task>-v0``."""

from __future__ import annotations

import collections
from collections.abc import Mapping
from typing import Any, SupportsFloat

import gymnasium
import numpy as np
from dm_env import specs
from gymnasium import spaces

from admittance_bench import suite
from admittance_bench.errors import ConfigError, invalid
from admittance_bench.suite.actions import check_action
from admittance_bench.suite.registration import env_id

RENDER_SIZE = (240, 320)  # (height, width) [px] of ``render()``
SEED_MAX = 2**32 - 1  # numpy.random.RandomState's seeds


def space_of(spec: Any) -> spaces.Space[Any]:
    """The Gymnasium space of a dm_env spec: ``BoundedArray`` -> bounded ``Box``, ``Array`` ->
    unbounded ``Box``, a mapping of specs -> ``Dict`` in the same order."""
    if isinstance(spec, Mapping):
        return spaces.Dict(collections.OrderedDict((k, space_of(s)) for k, s in spec.items()))
    if isinstance(spec, specs.BoundedArray):
        low = np.broadcast_to(spec.minimum, spec.shape).astype(spec.dtype)
        high = np.broadcast_to(spec.maximum, spec.shape).astype(spec.dtype)
        return spaces.Box(low, high, shape=spec.shape, dtype=spec.dtype)
    if isinstance(spec, specs.Array):
        return spaces.Box(-np.inf, np.inf, shape=spec.shape, dtype=spec.dtype)
    raise TypeError(f"no Gymnasium space for the dm_env spec {spec!r}")


def _is_flat(spec: Any) -> bool:
    return isinstance(spec, Mapping) and list(spec) == ["observations"]


class AdmittanceBenchEnv(gymnasium.Env[Any, np.ndarray]):
    """One suite task (``task_name``) as a ``gymnasium.Env`` over its dm_env environment.

    Args:
        task_name: a name of ``suite.ALL_TASKS``.
        render_mode: None or ``"rgb_array"``.
        **options: the task factory's keyword arguments except ``random`` (see the module).

    ```python
    import gymnasium
    import admittance_bench.suite  # registers the ids

    env = gymnasium.make("admittance_bench/Contact-v0", env="slow", time_limit=2.0)
    obs, info = env.reset(seed=0)
    ```

    Each environment wraps the dm_env environment of ``suite.load`` (the same physics, task, reward
    and metrics) and takes the same options as the task's factory, as keyword arguments of
    ``gymnasium.make`` (``time_limit``, ``overrides``, ``env``, ``init_noise_rad``, ...,
    ``environment_kwargs``); only ``random`` is replaced by ``reset(seed=...)``. A bad option raises
    the suite's one-line ``ConfigError``.

    - **Spaces** from the dm_env specs: the action a ``Box`` of the motor torques [N m] within the
      ctrlrange (with ``action="admittance"``: the force command a in [-1, 1],
      ``suite/admittance_level.py``); the observation a ``Dict`` of unbounded float64 ``Box`` es
      in the spec's order, or with ``environment_kwargs={"flat_observation": True}`` the one flat
      ``Box``.
    - **Seeding**: ``reset(seed=s)`` seeds the task's ``numpy.random.RandomState`` with s (what
      ``random=s`` does in ``suite.load``), so the same seed gives the same episode as that dm_env
      environment; ``reset()`` continues its stream.
    - **Actions**: ``check_action`` (``suite/actions.py``): a NaN/Inf, a wrong shape or dtype is one
      ``ValueError`` naming the action, before MuJoCo sees it.
    - **Episode end**: the task's time limit truncates (``truncated=True``); unstable physics
      (dm_control's ``PhysicsError``) terminates (``terminated=True``, ``info["reason"]``); the last
      step's ``info`` holds ``episode_metrics``.
    - **Rendering**: ``render_mode="rgb_array"`` draws the scene's free camera with dm_control's
      renderer; without a display the package has chosen EGL or OSMesa (``gl_backend``), and where
      neither loads ``render()`` raises one ``RenderError``.
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 100}

    def __init__(self, task_name: str, render_mode: str | None = None, **options: Any):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise invalid(
                "render_mode", render_mode, f"None or one of {self.metadata['render_modes']}"
            )
        allowed = allowed_options(task_name)
        for key, value in options.items():
            if key == "random":
                raise invalid(key, value, "seeding through env.reset(seed=...)")
            if key not in allowed:
                raise invalid(key, value, f"a keyword among {allowed} for {env_id(task_name)}")
        environment_kwargs = options.pop("environment_kwargs", None)
        self._env = suite.load(task_name, options, environment_kwargs)
        self.task_name = task_name
        self.render_mode = render_mode
        self.action_space = space_of(self._env.action_spec())
        spec = self._env.observation_spec()
        self._flat = _is_flat(spec)
        self.observation_space = space_of(spec["observations"] if self._flat else spec)
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self._env.control_timestep())}
        self._running = False

    @property
    def dm_env(self) -> Any:
        """The wrapped dm_env environment (``physics``, ``task.episode_metrics()``)."""
        return self._env

    def _observation(self, observation: Mapping[str, np.ndarray]) -> Any:
        # the tasks' observations are new float64 arrays at every step: no second copy
        if self._flat:
            return np.asarray(observation["observations"], dtype=np.float64)
        return collections.OrderedDict(
            (k, np.asarray(v, dtype=np.float64)) for k, v in observation.items()
        )

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Start an episode; ``seed`` in [0, 2**32 - 1] seeds the task's random start."""
        if seed is not None and (
            isinstance(seed, bool)
            or not isinstance(seed, int | np.integer)
            or not 0 <= seed <= SEED_MAX
        ):
            raise invalid("seed", seed, "None or an integer in [0, 2**32 - 1]")
        if options:
            raise invalid("options", options, "None (a task's options go to gymnasium.make)")
        super().reset(seed=None if seed is None else int(seed))
        if seed is not None:
            self._env.task.random.seed(int(seed))
        step = self._env.reset()
        self._running = True
        return self._observation(step.observation), {}

    def step(self, action: np.ndarray) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """Hold the torques ``action`` [N m] (7,) over one control step."""
        if not self._running:
            raise invalid("step", "before reset or after the episode ended", "env.reset() first")
        what = getattr(self._env, "action_what", "torques [N m]")
        step = self._env.step(check_action(action, self.action_space.shape or (), what=what))
        info: dict[str, Any] = {}
        terminated = truncated = False
        if step.last():
            terminated = step.discount == 0.0
            truncated = not terminated
            if self._env.termination_reason is not None:
                info["reason"] = self._env.termination_reason
            info["episode_metrics"] = self._env.task.episode_metrics()
            self._running = False
        return self._observation(step.observation), float(step.reward), terminated, truncated, info

    def render(self) -> np.ndarray | None:
        """The free camera's view, (H, W, 3) uint8 (``render_mode="rgb_array"``), else None."""
        if self.render_mode is None:
            return None
        height, width = RENDER_SIZE
        return np.array(self._env.physics.render(height, width, camera_id=-1))

    def close(self) -> None:
        self._env.close()
        self._running = False


def allowed_options(task_name: str) -> list[str]:
    """The keyword arguments ``gymnasium.make`` takes for ``task_name``."""
    if not isinstance(task_name, str) or task_name not in suite.SUITE:
        raise ConfigError(
            f"task_name={task_name!r} is invalid: allowed is one of {list(suite.ALL_TASKS)}"
        )
    return [p for p in suite.task_options(task_name) if p != "random"] + ["environment_kwargs"]
