"""``admittance_bench/Admittance-v0``: the model level of Sec. IV-B, by the app's option names."""

from __future__ import annotations

from collections.abc import Sequence

from admittance_bench.errors import invalid
from admittance_bench.rl.model_env import (
    DEFAULT_ACTION_SCALE,
    AdmittanceModelEnv,
    cost_ratio,
    episode_cost,
    lqr_policy,
)

__all__ = ["AdmittanceEnv", "cost_ratio", "episode_cost", "lqr_policy"]


class AdmittanceEnv(AdmittanceModelEnv):
    """Args:
    env: an ``env`` option of the app (``configs/env``).
    rate: ``env.rate`` (None: the profile's own).
    overrides: further app overrides (``["admittance.S=2", "experiment.admittance.xd0=0.5"]``).
    render_mode: None (nothing is drawn).
    The others as ``AdmittanceModelEnv``: observe, history, episode_samples, start,
    action_scale, reward_scale.

    ```python
    import gymnasium
    import admittance_bench.suite  # registers the ids

    env = gymnasium.make("admittance_bench/Admittance-v0", env="paper", rate=0.1, observe="phase")
    obs, info = env.reset(seed=0)
    ```

    The environment, its spaces, reward, seeding and which observation makes a stationary MDP are
    described in ``admittance_bench.rl.model_env``; here it is built from an ``env`` option of the
    app
    (``configs/env``), ``env.rate`` and any further app overrides, composed and range-checked as on
    the command line.
    """

    def __init__(
        self, env: str = "paper", rate: float | None = None, overrides: Sequence[str] = (),
        observe: str = "none", history: int = 2, episode_samples: int | None = None,
        start: str = "zero", action_scale: float = DEFAULT_ACTION_SCALE,
        reward_scale: float = 1.0, render_mode: str | None = None,
    ):  # fmt: skip
        from admittance_bench.suite import env_profiles
        from admittance_bench.suite.environment import app_config, check_overrides

        if render_mode is not None:
            raise invalid("render_mode", render_mode, "None (the model level draws nothing)")
        if not isinstance(env, str) or env not in env_profiles():
            raise invalid("env", env, f"one of {env_profiles()}")
        check_overrides(overrides)
        AdmittanceModelEnv.check(observe, history, start, action_scale, reward_scale)
        extra = [] if rate is None else [f"env.rate={float(rate)!r}"]
        cfg = app_config([f"env={env}", *extra, *overrides])
        super().__init__(cfg, observe, history, episode_samples, start, action_scale,
                         reward_scale)  # fmt: skip
