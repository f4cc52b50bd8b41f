"""Training on the full loop: ``Contact-v0`` with ``action="admittance"`` (``rl.task=contact``).

``contact_env(cfg)`` is the Gymnasium environment ``experiment=train_rl rl.task=contact`` trains
on: the suite's ``contact`` task with the agent as the outer loop (``suite/admittance_level.py``)
with the run's ``env`` profile, ``env.rate``, ``sensor``, ``inner`` and
``experiment.full_stack.settle_s``, episodes of ``rl.episode_samples`` outer samples,
one flat observation (x, x_d, force, x_r, time), reward −``rl.reward_scale`` r_{k+1} / 1e-3.

``ContactEvaluator`` scores a greedy policy as ``run.train_rl.Evaluator`` scores one on the model
level: per held-out seed the cost (57) of its episode over that of the LQR's own command on the
same seed (f* = force_scale iota_k chi_k with the gains (27) of the loop's environment sequence,
what ``outer=lqr`` applies), and its gain, the Jacobian (force_limit_N / force_scale) da/dchi of
the command, against (27) from the task's ``eval_start_s``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from omegaconf import DictConfig

from admittance_bench.metrics.admittance import gain_errors

COST_SCALE = 1e-3  # the suite's default: reward = -r / COST_SCALE, times rl.reward_scale


def contact_env(cfg: DictConfig) -> Any:
    """The (unwrapped) Gymnasium ``Contact-v0`` with ``action="admittance"`` of a train_rl run."""
    import gymnasium

    import admittance_bench.suite  # noqa: F401 (registers the ids)
    from admittance_bench.suite.registration import env_id

    period = float(cfg.env.period_s)
    settle = float(cfg.experiment.full_stack.settle_s)
    return gymnasium.make(
        env_id("contact"), action="admittance", env=str(cfg.env.name), inner=str(cfg.inner.name),
        overrides=[f"env.rate={float(cfg.env.rate)!r}", f"sensor={cfg.sensor.name}",
                   f"experiment.full_stack.settle_s={settle!r}"],
        time_limit=int(cfg.rl.episode_samples) * period,
        cost_scale=COST_SCALE / float(cfg.rl.reward_scale),
        environment_kwargs={"flat_observation": True},
    ).unwrapped  # fmt: skip


def run_episode(env: Any, seed: int, policy: Any | None) -> tuple[float, np.ndarray, Any]:
    """One episode from ``reset(seed)`` of ``policy`` (an ``MlpPolicy``; None: the LQR's own f*):
    (its cost (57), its gain per sample (K, 2) in the LQR's units, the task). A diverged
    episode raises its reason (an evaluation that stops stops the training run)."""
    obs, _ = env.reset(seed=seed)
    task = env.dm_env.task
    gains, limit, scale = task.loop.gain_lqr, task.force_limit_N, task.loop.scale
    applied, done, info = [], False, {}
    while not done:
        k = task.k
        if policy is None:  # obs: x, x_d, force, x_r, time
            iota = gains[k]
            a = scale * float(iota @ obs[:2]) / limit
        else:
            a = float(policy.action(obs[None])[0, 0])
            iota = (limit / scale) * policy.jacobian(obs[None])[0, 0, :2]
        applied.append(iota)
        obs, _, terminated, truncated, info = env.step(np.array([a]))
        done = terminated or truncated
    if "reason" in info:
        raise RuntimeError(f"the evaluation episode of seed {seed} stopped: {info['reason']}")
    return float(info["episode_metrics"]["cost"]), np.array(applied), task


class ContactEvaluator:
    """The greedy policy on the held-out seeds of ``rl.eval_seeds`` (see the module)."""

    def __init__(self, cfg: DictConfig):
        self.seeds = [int(s) for s in cfg.rl.eval_seeds]
        self.env = contact_env(cfg)
        self.oracle = {s: run_episode(self.env, s, None)[0] for s in self.seeds}

    def __call__(self, policy: Any) -> list[dict[str, float]]:
        rows = []
        for seed in self.seeds:
            cost, gain, task = run_episode(self.env, seed, policy)
            time = np.arange(len(gain)) * task.period
            start = task.eval_start_s if time[-1] >= task.eval_start_s else float(time[1])
            errors = gain_errors(time, gain, task.loop.gain_lqr[: len(gain)], start)
            rows.append({"seed": seed, "cost_ratio": cost / self.oracle[seed],
                         "gain_rel_error_mean": errors["gain_rel_error_mean"]})  # fmt: skip
        return rows
