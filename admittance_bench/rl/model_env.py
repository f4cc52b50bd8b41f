"""The model level of Sec. IV-B as a Gymnasium environment (``admittance_bench/Admittance-v0``)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any, SupportsFloat

import gymnasium
import numpy as np
from gymnasium import spaces
from omegaconf import DictConfig

from admittance_bench.control.outer.seeding import child_seed, run_seeds
from admittance_bench.env.presets import discrete_sequence
from admittance_bench.errors import ConfigError, invalid
from admittance_bench.rl.observation import (
    OBSERVE,
    cycle_samples,
    observation_size,
    phase_angle,
)

STARTS = ("zero", "random")
DEFAULT_ACTION_SCALE = 4.0


def stage_cost(S: float, R: float, x: float, x_d: float, f: float) -> float:
    """The summand of (57): chi^T S_bar chi + R f^2 = S (x - x_d)^2 + R f^2 (f normalized)."""
    return S * (x - x_d) ** 2 + R * f**2


def check_options(observe: Any, history: Any) -> None:
    if observe not in OBSERVE:
        raise invalid("observe", observe, f"one of {list(OBSERVE)}")
    if not (isinstance(history, int) and not isinstance(history, bool) and history >= 1):
        raise invalid("history", history, "an integer >= 1")


def _check_scales(action_scale: Any, reward_scale: Any, start: Any) -> None:
    if start not in STARTS:
        raise invalid("start", start, f"one of {list(STARTS)}")
    for key, value in (("action_scale", action_scale), ("reward_scale", reward_scale)):
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise invalid(key, value, "a finite number > 0")


class AdmittanceModelEnv(gymnasium.Env[np.ndarray, np.ndarray]):
    """The model-level admittance problem of Sec. IV-B (see the module) of a composed, checked
    app config (``env``, ``admittance``, ``experiment.admittance``).

    Args:
        cfg: the app's config.
        observe: ``none``, ``phase`` or ``transitions``; history: transitions observed.
        episode_samples: steps per episode (None: the app's ``experiment.admittance`` duration).
        start: ``zero`` or ``random`` (the episode's first sample k).
        action_scale: f = action_scale a [normalized force units], > 0.
        reward_scale: reward = -reward_scale r_k, > 0.

    ```python
    import gymnasium
    import admittance_bench.suite  # registers the ids

    env = gymnasium.make("admittance_bench/Admittance-v0", env="paper", rate=0.1, observe="phase")
    obs, info = env.reset(seed=0)
    ```

    The environment is the one ``experiment=admittance`` and ``experiment=rate_map`` run the
    learners
    on: x_{k+1} = A_e(k) x_k + B_e(k) f_k (4) of the ``env`` profile in normalized units
    (``env.presets.discrete_sequence``), the desired trajectory x_d(k+1) = G x_d(k) (54), x(0) = x0
    and
    x_d(0) = xd0, and x_d restarting every ``xd_restart_s`` (x_d ~ N(0, xd0^2), or x_d = xd0 for
    ``xd_restart=fixed``), all from ``experiment.admittance`` and ``admittance`` of the app's
    config.
    The ``sensor`` group does not apply here: at the model level the force is the action and x is
    read exactly (the sensor acts in the MuJoCo tasks).

    - **Action**: a in [-1, 1] (1,), the force f = ``action_scale`` a [normalized force units];
      ``action_scale`` = 4 by default, about 5 times the largest |f| the LQR oracle applies at
      ``env=paper`` with x_d ~ N(0, 1) (|iota| <= 0.82). An action outside [-1, 1] is clipped.
    - **Observation** (float64): chi = (x, x_d), and with ``observe``:
      ``phase``: (sin, cos) of the profile's angle 0.05 ``env.rate`` k of eq. (76) (``env=paper``
      only); ``transitions``: the last ``history`` (x_{k-i}, f_{k-i}), i = 1 .. history (zeros
      before the episode's start).
    - **Reward**: -``reward_scale`` r_k, r_k = S (x_k - x_d,k)^2 + R f_k^2 the stage cost of (57);
      ``info["cost"]`` is r_k unscaled, ``info["k"]`` the profile's sample index k of the step and
      ``info["force"]`` f_k.
    - **Episode**: ``episode_samples`` steps (default ``experiment.admittance.duration_s`` /
      ``env.period_s``), then truncated; never terminated. ``start="zero"`` starts at k = 0 (as the
      app does); ``start="random"`` at a k drawn uniformly over one cycle of eq. (76)
      (``env=paper``;
      other profiles start at 0), so that a training episode shorter than a cycle sees every phase.
    - **Seeding**: ``reset(seed=s)`` draws the restarts of x_d from the stream
      ``run.admittance.simulate`` uses for seed s, so a policy run from ``start="zero"`` meets the
      x_d realization that the app's learners meet with ``seed=s``; ``reset()`` continues the
      streams.

    Which observation makes the problem a stationary MDP: the dynamics at sample k depend on k only
    through eq. (76)'s angle theta_k = 0.05 rate k, which advances by a constant each step, so
    (x, x_d, sin theta_k, cos theta_k) is a Markov state of a stationary MDP (the x_d restarts are
    state-independent noise) whose optimal policy is memoryless. ``observe=none`` leaves theta out:
    the problem is time-varying, and no memoryless policy can follow the LQR gain. ``transitions``
    gives a history from which the local (a_e, b_e) can be estimated (two transitions fix the two
    unknowns of x_{k+1} = a_e x_k + b_e f_k when they change slowly), an approximate Markov state
    only. With ``env=constant`` chi alone is already a Markov state.
    """

    metadata: dict[str, Any] = {"render_modes": []}

    @staticmethod
    def check(observe: Any, history: Any, start: Any, action_scale: Any, reward_scale: Any) -> None:
        """``ConfigError`` on an option out of its range (those that need no config)."""
        check_options(observe, history)
        _check_scales(action_scale, reward_scale, start)

    def __init__(
        self, cfg: DictConfig, observe: str = "none", history: int = 2,
        episode_samples: int | None = None, start: str = "zero",
        action_scale: float = DEFAULT_ACTION_SCALE, reward_scale: float = 1.0,
    ):  # fmt: skip
        self.check(observe, history, start, action_scale, reward_scale)
        part = cfg.experiment.admittance
        self.period = float(cfg.env.period_s)
        self.profile, self.rate = str(cfg.env.profile), float(cfg.env.rate)
        self.S, self.R, self.G = (float(cfg.admittance[k]) for k in ("S", "R", "G"))
        self.x0, self.xd0 = float(part.x0), float(part.xd0)
        self.restart_every = int(round(float(part.xd_restart_s) / self.period))
        self.restart_random = str(part.xd_restart) == "random"
        if episode_samples is None:
            episode_samples = int(round(float(part.duration_s) / self.period))
        if not (isinstance(episode_samples, int) and episode_samples >= 1):
            raise invalid("episode_samples", episode_samples, "an integer >= 1")
        cycle = cycle_samples(self.profile, self.rate)
        if observe == "phase" and cycle is None:
            raise ConfigError(
                f"observe='phase' is invalid with env.profile={self.profile!r} and "
                f"env.rate={self.rate!r}: allowed is a periodic profile (paper with rate > 0)"
            )
        self.observe, self.history, self.start = observe, history, start
        self.samples = episode_samples
        self.max_start = int(math.ceil(cycle)) if start == "random" and cycle else 0
        self.A_e, self.B_e = discrete_sequence(cfg.env, self.max_start + self.samples)
        self.action_scale, self.reward_scale = float(action_scale), float(reward_scale)
        size = observation_size(observe, history)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float64)
        self.render_mode = None
        self._restarts: np.random.Generator | None = None
        self._running = False

    def _observation(self) -> np.ndarray:
        chi = [self._x, self._xd]
        if self.observe == "phase":
            theta = float(phase_angle(self.rate, self._k0 + self._j))
            chi += [math.sin(theta), math.cos(theta)]
        elif self.observe == "transitions":
            chi += [v for pair in self._past for v in pair]
        return np.array(chi, dtype=np.float64)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode at x0, xd0; ``seed`` (an integer >= 0) seeds the x_d restarts and
        the start (see the module)."""
        if seed is not None and (
            isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0
        ):
            raise invalid("seed", seed, "None or an integer >= 0")
        if options:
            raise invalid("options", options, "None (the options go to gymnasium.make)")
        super().reset(seed=None if seed is None else int(seed))
        if seed is not None:
            self._restarts = np.random.default_rng(child_seed(run_seeds(int(seed), 1)[0], 1))
        elif self._restarts is None:
            self._restarts = np.random.default_rng(int(self.np_random.integers(2**63)))
        self._k0 = int(self.np_random.integers(self.max_start)) if self.max_start else 0
        self._j = 0
        self._x, self._xd = self.x0, self.xd0
        self._past = [(0.0, 0.0)] * self.history
        self._running = True
        return self._observation(), {"k": self._k0}

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        """Apply f = action_scale clip(a, -1, 1) over one sample."""
        if not self._running:
            raise invalid("step", "before reset or after the episode ended", "env.reset() first")
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != (1,) or not np.isfinite(a).all():
            raise invalid("action", np.asarray(action).tolist(), "a finite array of shape (1,)")
        f = self.action_scale * float(np.clip(a[0], -1.0, 1.0))
        k = self._k0 + self._j
        x, xd = self._x, self._xd
        cost = stage_cost(self.S, self.R, x, xd, f)
        self._x = float(self.A_e[k] * x + self.B_e[k] * f)
        self._xd = self.G * xd
        self._past = [(x, f), *self._past[:-1]]
        self._j += 1
        assert self._restarts is not None
        if self.restart_every and self._j % self.restart_every == 0:
            restart = self._restarts.standard_normal() if self.restart_random else 1.0
            self._xd = self.xd0 * float(restart)
        truncated = self._j >= self.samples
        self._running = not truncated
        info = {"cost": cost, "k": k, "force": f}
        return self._observation(), -self.reward_scale * cost, False, truncated, info


Policy = Callable[[np.ndarray, int], float]
"""(observation, k) -> action a in [-1, 1]."""


def lqr_policy(env: AdmittanceModelEnv) -> Policy:
    """The oracle: the recursion (27)'s gain K_k of the env's own sequence, a = K_k chi / scale.

    Defined for ``start="zero"`` episodes (the app's oracle starts its recursion at k = 0)."""
    from admittance_bench.run.admittance import lqr_reference_gains

    gains = lqr_reference_gains(env.A_e, env.B_e, env.S, env.R, env.G)

    def act(obs: np.ndarray, k: int) -> float:
        return float(gains[k] @ obs[:2]) / env.action_scale

    return act


def episode_cost(env: AdmittanceModelEnv, policy: Policy, seed: int) -> float:
    """The cost (57) (sum of ``info["cost"]``) of one episode of ``policy`` from ``reset(seed)``."""
    obs, info = env.reset(seed=seed)
    k, total, done = int(info["k"]), 0.0, False
    while not done:
        obs, _, terminated, truncated, info = env.step(np.array([policy(obs, k)]))
        total += float(info["cost"])
        k, done = int(info["k"]) + 1, terminated or truncated
    return total


def cost_ratio(
    env: AdmittanceModelEnv, policy: Policy, seeds: Sequence[int], oracle: Policy | None = None
) -> list[float]:
    """Per seed: the cost (57) of ``policy`` over that of the LQR oracle on the same episode
    (the same x_d realization; ``env`` should start at zero)."""
    oracle = lqr_policy(env) if oracle is None else oracle
    return [episode_cost(env, policy, s) / episode_cost(env, oracle, s) for s in seeds]
