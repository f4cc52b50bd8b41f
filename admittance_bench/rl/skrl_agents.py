"""SAC and PPO of skrl (JAX backend) on ``admittance_bench/Admittance-v0``: models, agents, loop.

The policy is a Gaussian over the one action with a state-independent log std; its mean is a
multilayer perceptron (``HIDDEN`` tanh units, a tanh output), the greedy policy that
``rl.checkpoint`` exports. SAC's two critics Q(obs, a) and PPO's value V(obs) are perceptrons of
the same size. Everything random (network initialization, the agents' sampling, the minibatches,
the environment's episodes) follows from the seed: ``skrl.utils.set_seed`` seeds skrl's JAX key,
numpy and ``random``; SAC's uniform random actions before ``learning_starts`` come from a
generator seeded with the seed. The first training episode resets with the seed skrl's
Gymnasium wrapper derives from that key (the sum of its two words); the later episodes continue
the environment's own generators (the start phase and the x_d restarts), so the whole sequence
of training episodes follows from the run's seed.

PPO's advantages (generalized advantage estimation) are computed by ``_gae_scan``, a
``jax.lax.scan`` over the rollout in place of skrl's Python loop, which ``jax.jit`` unrolls:
the same recursion in the same order, but compiled once in well under a second instead of
minutes for a rollout of a few hundred steps.

Needs the ``rl`` extra (``pip install -e ".[rl]"``): skrl, jax, flax, optax.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from omegaconf import DictConfig

from admittance_bench.errors import ConfigError, invalid

HIDDEN = (64, 64)
ALGOS = ("sac", "ppo")
TASKS = ("admittance", "contact")  # rl.task: Admittance-v0, or Contact-v0 with action="admittance"
ENV_OPTIONS = ("observe", "history", "episode_samples", "start", "action_scale", "reward_scale")


def check_config(cfg: DictConfig) -> None:
    """``ConfigError`` if ``experiment=train_rl`` cannot start: ``rl.algo``, the environment's
    options (``rl.observe`` with the run's ``env``, ...), the library (the ``rl`` extra)."""
    from admittance_bench.rl.model_env import AdmittanceModelEnv

    if str(cfg.rl.algo) not in ALGOS:
        raise invalid("rl.algo", cfg.rl.algo, f"one of {list(ALGOS)}")
    if str(cfg.rl.algo) == "sac" and int(cfg.rl.learning_starts) < int(cfg.rl.batch_size):
        # a smaller replay memory gives minibatches of a new size at every step, each one a
        # new compilation of the update (seconds per step)
        raise invalid(
            "rl.learning_starts", cfg.rl.learning_starts,
            f"an integer >= rl.batch_size = {cfg.rl.batch_size} for sac",
        )  # fmt: skip
    task = str(cfg.rl.get("task", "admittance"))
    if task not in TASKS:
        raise invalid("rl.task", task, f"one of {list(TASKS)}")
    try:
        AdmittanceModelEnv(cfg, **{k: cfg.rl[k] for k in ENV_OPTIONS})
    except ConfigError as err:
        raise ConfigError(f"rl.{err}") from None
    if task == "contact" and str(cfg.rl.observe) != "none":
        raise invalid("rl.observe", cfg.rl.observe, "none with rl.task=contact (the task's own "
                      "observation: x, x_d, force, x_r, time)")  # fmt: skip
    try:
        import skrl  # noqa: F401
    except ImportError:
        raise invalid(
            "rl.algo", cfg.rl.algo, "an algorithm of an installed RL library",
            'skrl is not installed: pip install -e ".[rl]"',
        ) from None  # fmt: skip


def _models(algo: str, obs_space: Any, act_space: Any) -> dict[str, Any]:
    import flax.linen as nn
    import jax.numpy as jnp
    from skrl.models.jax import DeterministicMixin, GaussianMixin, Model

    class Actor(GaussianMixin, Model):
        def __init__(self, observation_space: Any, action_space: Any, **kwargs: Any) -> None:
            Model.__init__(
                self, observation_space=observation_space, action_space=action_space, **kwargs
            )
            GaussianMixin.__init__(
                self, clip_actions=True, clip_log_std=True, min_log_std=-5.0, max_log_std=1.0
            )

        @nn.compact
        def __call__(self, inputs: dict[str, Any], role: str) -> Any:
            h = inputs["observations"]
            for width in HIDDEN:
                h = nn.tanh(nn.Dense(width)(h))
            mean = nn.tanh(nn.Dense(1)(h))  # within the action bounds, as skrl's examples
            log_std = self.param("log_std", lambda _: jnp.full(1, -0.5))
            return mean, {"log_std": log_std}

    class Critic(DeterministicMixin, Model):
        """V(obs) (PPO's value)."""

        def __init__(self, observation_space: Any, action_space: Any, **kwargs: Any) -> None:
            Model.__init__(
                self, observation_space=observation_space, action_space=action_space, **kwargs
            )
            DeterministicMixin.__init__(self)

        def features(self, inputs: dict[str, Any]) -> Any:
            return inputs["observations"]

        @nn.compact
        def __call__(self, inputs: dict[str, Any], role: str) -> Any:
            h = self.features(inputs)
            for width in HIDDEN:
                h = nn.tanh(nn.Dense(width)(h))
            return nn.Dense(1)(h), {}

    class QCritic(Critic):
        """Q(obs, a) (SAC's critics)."""

        def __init__(self, observation_space: Any, action_space: Any, **kwargs: Any) -> None:
            Critic.__init__(self, observation_space, action_space, **kwargs)  # flax: not inherited

        def features(self, inputs: dict[str, Any]) -> Any:
            return jnp.concatenate([inputs["observations"], inputs["taken_actions"]], axis=-1)

    models: dict[str, Any] = {"policy": Actor(obs_space, act_space)}
    if algo == "sac":
        for role in ("critic_1", "critic_2", "target_critic_1", "target_critic_2"):
            models[role] = QCritic(obs_space, act_space)
    else:
        models["value"] = Critic(obs_space, act_space)
    dummy = {
        "observations": jnp.zeros((1, obs_space.shape[0]), dtype=jnp.float32),
        "taken_actions": jnp.zeros((1, act_space.shape[0]), dtype=jnp.float32),
    }
    for role, model in models.items():
        model.init_state_dict(dict(dummy), role=role)
    return models


def _gae_scan(
    rewards: Any, terminated: Any, truncated: Any, values: Any, last_values: Any,
    discount_factor: float = 0.99, lambda_coefficient: float = 0.95,
    time_limit_bootstrap: bool = False,
) -> tuple[Any, Any]:  # fmt: skip
    """skrl's ``_compute_gae`` (returns, normalized advantages) as a scan, step for step:
    A_i = r_i - V_i + gamma not_done_i (V_{i+1} + lambda A_{i+1}), V_n = last_values."""
    import jax
    import jax.numpy as jnp

    done = jnp.logical_or(terminated, truncated) if time_limit_bootstrap else terminated
    not_done = jnp.logical_not(done)
    next_values = jnp.concatenate([values[1:], last_values.reshape((1, *values.shape[1:]))])

    def back(advantage: Any, i: Any) -> tuple[Any, Any]:
        advantage = (
            rewards[i]
            - values[i]
            + discount_factor * not_done[i] * (next_values[i] + lambda_coefficient * advantage)
        )
        return advantage, advantage

    start = jnp.zeros(rewards.shape[1:], dtype=rewards.dtype)
    _, advantages = jax.lax.scan(back, start, jnp.arange(rewards.shape[0]), reverse=True)
    returns = advantages + values
    advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
    return returns, advantages


def make_agent(algo: str, env: Any, total_steps: int, settings: dict[str, Any]) -> Any:
    """The skrl agent of ``algo`` for the (wrapped) env, with ``settings`` over its defaults."""
    from skrl.memories.jax import RandomMemory

    models = _models(algo, env.observation_space, env.action_space)
    off = {"write_interval": 0, "checkpoint_interval": 0}
    if algo == "sac":
        from skrl.agents.jax.sac import SAC, SAC_CFG

        sac = SAC_CFG(**settings)
        sac.experiment.write_interval, sac.experiment.checkpoint_interval = 0, 0
        memory = RandomMemory(memory_size=total_steps, num_envs=1)
        return SAC(models=models, memory=memory, observation_space=env.observation_space,
                   action_space=env.action_space, cfg=sac)  # fmt: skip
    import jax
    from skrl.agents.jax.ppo import PPO, PPO_CFG
    from skrl.agents.jax.ppo import ppo as ppo_module

    if not hasattr(ppo_module, "skrl_compute_gae"):  # keep the library's own, once
        ppo_module.skrl_compute_gae = ppo_module._compute_gae
    ppo_module._compute_gae = jax.jit(_gae_scan, static_argnames=("time_limit_bootstrap",))

    ppo = PPO_CFG(**settings)
    ppo.experiment.write_interval, ppo.experiment.checkpoint_interval = off.values()
    memory = RandomMemory(memory_size=int(ppo.rollouts), num_envs=1)
    return PPO(models=models, memory=memory, observation_space=env.observation_space,
               action_space=env.action_space, cfg=ppo)  # fmt: skip


def greedy_layers(agent: Any) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """The policy mean's layers as (W (out, in), b (out,)) lists, from the flax parameters."""
    params = agent.policy.state_dict.params["params"]
    dense = sorted((k for k in params if k.startswith("Dense_")), key=lambda k: int(k[6:]))
    weights = [np.asarray(params[k]["kernel"], dtype=float).T for k in dense]
    biases = [np.asarray(params[k]["bias"], dtype=float) for k in dense]
    return weights, biases


def train(
    algo: str, make_env: Callable[[], Any], seed: int, total_steps: int,
    settings: dict[str, Any], every: int,
    on_eval: Callable[[int, list[np.ndarray], list[np.ndarray]], None],
) -> Any:  # fmt: skip
    """Train ``algo`` for ``total_steps`` env steps; every ``every`` steps (and at the end)
    ``on_eval(step, weights, biases)`` with the current greedy policy. Returns the agent."""
    import jax.numpy as jnp
    from skrl import logger
    from skrl.envs.wrappers.jax import wrap_env
    from skrl.utils import set_seed

    logger.setLevel("WARNING")
    set_seed(int(seed))
    env = wrap_env(make_env(), wrapper="gymnasium", verbose=False)
    # SAC's uniform random actions are drawn here, from the seed: skrl's ``random_act`` samples
    # a copy of the action space's generator (one action, the same at every step, from an
    # unseeded generator: a new value in every run)
    warmup = int(settings.get("random_timesteps", 0))
    settings = {**settings, "random_timesteps": 0} if "random_timesteps" in settings else settings
    uniform = np.random.default_rng([int(seed), 1])
    low, high = (
        np.asarray(b, dtype=np.float32) for b in (env.action_space.low, env.action_space.high)
    )
    agent = make_agent(algo, env, total_steps, settings)
    agent.init()
    agent.enable_training_mode(True)
    episode = 0
    obs, _ = env.reset()  # seeded from skrl's key (set_seed), then continued
    on_eval(0, *greedy_layers(agent))
    for step in range(total_steps):
        agent.pre_interaction(timestep=step, timesteps=total_steps)
        if step < warmup:
            actions = jnp.asarray(uniform.uniform(low, high)[None].astype(np.float32))
        else:
            actions, _ = agent.act(obs, None, timestep=step, timesteps=total_steps)
        next_obs, rewards, terminated, truncated, infos = env.step(actions)
        agent.record_transition(
            observations=obs, states=None, actions=actions, rewards=rewards,
            next_observations=next_obs, next_states=None, terminated=terminated,
            truncated=truncated, infos=infos, timestep=step, timesteps=total_steps,
        )  # fmt: skip
        agent.post_interaction(timestep=step, timesteps=total_steps)
        if bool(jnp.any(terminated)) or bool(jnp.any(truncated)):
            episode += 1
            obs, _ = env.reset()
        else:
            obs = next_obs
        if (step + 1) % every == 0 or step + 1 == total_steps:
            on_eval(step + 1, *greedy_layers(agent))
    return agent
