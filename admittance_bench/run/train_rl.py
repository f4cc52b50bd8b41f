"""``experiment=train_rl``: SAC or PPO (skrl) on ``Admittance-v0``, scored against LQR."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig

from admittance_bench.control.admittance import greedy_rollout
from admittance_bench.control.outer.policy import PolicyController
from admittance_bench.env.presets import discrete_sequence
from admittance_bench.metrics.admittance import gain_errors, quadratic_cost
from admittance_bench.report.learning_curve import curve_plot, train_rl_table
from admittance_bench.rl import checkpoint as ckpt
from admittance_bench.rl.model_env import AdmittanceModelEnv
from admittance_bench.rl.skrl_agents import ENV_OPTIONS, check_config
from admittance_bench.run.admittance import lqr_reference_gains, simulate
from admittance_bench.run.io import csv_text, write_text_atomic
from admittance_bench.run.outcome import Stopped

CURVE_COLUMNS = ("step", "seed", "cost_ratio", "gain_rel_error_mean")


def _contact(cfg: DictConfig) -> bool:
    return str(cfg.rl.get("task", "admittance")) == "contact"


def _env(cfg: DictConfig) -> Any:
    """Admittance-v0 of the run's config, or Contact-v0 with action="admittance" (``rl.task``)."""
    if _contact(cfg):
        from admittance_bench.rl.contact_env import contact_env

        return contact_env(cfg)
    return AdmittanceModelEnv(cfg, **{k: cfg.rl[k] for k in ENV_OPTIONS})


def _settings(cfg: DictConfig) -> dict[str, Any]:
    rl = cfg.rl
    common = {"discount_factor": float(rl.discount), "learning_rate": float(rl.learning_rate)}
    if str(rl.algo) == "sac":
        start = int(rl.learning_starts)
        return common | {"batch_size": int(rl.batch_size), "learning_starts": start,
                         "random_timesteps": start}  # fmt: skip
    return common | {"rollouts": int(rl.rollouts), "learning_epochs": int(rl.learning_epochs),
                     "mini_batches": int(rl.mini_batches)}  # fmt: skip


def _meta(cfg: DictConfig) -> dict[str, Any]:
    """What ``policy.json`` says of the policy: its observation, scale and training."""
    rl = cfg.rl
    return {
        "algo": str(rl.algo), "observe": str(rl.observe), "history": int(rl.history),
        "action_scale": float(rl.action_scale), "output": "tanh", "env": str(cfg.env.name),
        "rate": float(cfg.env.rate), "seed": int(cfg.seed), "total_steps": int(rl.total_steps),
        "task": str(rl.get("task", "admittance")),
    }  # fmt: skip


class Evaluator:
    """The greedy policy on the held-out seeds over experiment.admittance's episode."""

    def __init__(self, cfg: DictConfig):
        part = cfg.experiment.admittance
        self.period = float(cfg.env.period_s)
        self.samples = int(round(float(part.duration_s) / self.period))
        self.S, self.R, self.G = (float(cfg.admittance[k]) for k in ("S", "R", "G"))
        self.A_e, self.B_e = discrete_sequence(cfg.env, self.samples)
        self.gain_lqr = lqr_reference_gains(self.A_e, self.B_e, self.S, self.R, self.G)
        self.part, self.seeds = part, [int(s) for s in cfg.rl.eval_seeds]
        self.restart = int(round(float(part.xd_restart_s) / self.period))
        self.time = np.arange(self.samples) * self.period

    def __call__(self, policy: ckpt.MlpPolicy) -> list[dict[str, float]]:
        rows = []
        for seed in self.seeds:
            traj = simulate(
                PolicyController.from_policy(policy), self.A_e, self.B_e, self.G,
                self.part.x0, self.part.xd0, seed, self.restart,
                str(self.part.xd_restart) == "random", group="train_rl", period=self.period,
            )  # fmt: skip
            if isinstance(traj, Stopped):  # an evaluation that stops stops the training run
                raise traj.error
            cost = quadratic_cost(traj["x"], traj["x_d"], traj["force"], self.S, self.R)
            x_o, f_o = greedy_rollout(self.A_e, self.B_e, traj["x_d"], self.gain_lqr, self.part.x0)
            oracle = quadratic_cost(x_o, traj["x_d"], f_o, self.S, self.R)
            errors = gain_errors(
                self.time, traj["gain"], self.gain_lqr, float(self.part.eval_start_s)
            )
            rows.append({"seed": seed, "cost_ratio": cost / oracle,
                         "gain_rel_error_mean": errors["gain_rel_error_mean"]})  # fmt: skip
        return rows


def run_train_rl(
    cfg: DictConfig, progress: Callable[[str], None]
) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """Training runs ``rl.total_steps`` steps of the environment built from the run's own config
    (``env``, ``admittance``, ``experiment.admittance``) with the ``rl`` options (``observe``,
    ``episode_samples``, ``start``, ...). Every ``rl.eval_every`` steps the greedy policy (the
    policy's mean, no exploration) runs ``run.admittance.simulate`` over ``experiment.admittance``'s
    episode from k = 0 on each held-out seed of ``rl.eval_seeds`` (x_d restarts of that seed, as in
    the app), and is scored as the app scores a learner: ``cost_ratio`` = its cost (57) over the
    cost
    of the LQR oracle's greedy replay (the recursion (27)) on the same x_d realization;
    ``gain_rel_error_mean`` of its gain, the Jacobian d f / d chi (``control.outer.policy``),
    against
    (27) over [eval_start_s, end]. With ``rl.task=contact`` the environment is ``Contact-v0`` with
    ``action="admittance"`` and the scores those of ``rl.contact_env.ContactEvaluator`` (the full
    loop's episodes of ``rl.episode_samples`` samples against the LQR's own command).
    Files: ``policy.npz`` and ``policy.json`` (the checkpoint,
    ``rl.checkpoint``), ``learning_curve.csv`` (step, seed, cost_ratio, gain_rel_error_mean) and
    ``learning_curve.png``.
    """
    from admittance_bench.rl.skrl_agents import train

    check_config(cfg)
    rl = cfg.rl
    algo, total = str(rl.algo), int(rl.total_steps)
    meta = _meta(cfg)
    evaluate: Any = Evaluator(cfg)
    if _contact(cfg):
        from admittance_bench.rl.contact_env import ContactEvaluator

        evaluate = ContactEvaluator(cfg)
    curve: list[dict[str, float]] = []
    latest: list[ckpt.MlpPolicy] = []
    started = time.perf_counter()

    def on_eval(step: int, weights: list[np.ndarray], biases: list[np.ndarray]) -> None:
        policy = ckpt.MlpPolicy(tuple(weights), tuple(biases), meta)
        rows = evaluate(policy)
        curve.extend({"step": step, **r} for r in rows)
        latest[:] = [policy]
        ratio = np.mean([r["cost_ratio"] for r in rows])
        progress(
            f"train_rl: {algo} step {step}/{total}, greedy cost ratio to LQR {ratio:.4f} "
            f"(held-out seeds {evaluate.seeds}), {time.perf_counter() - started:.0f} s"
        )

    train(algo, lambda: _env(cfg), int(cfg.seed), total, _settings(cfg), int(rl.eval_every),
          on_eval)  # fmt: skip
    wall = time.perf_counter() - started
    final = [r for r in curve if r["step"] == total]
    block: dict[str, Any] = {
        "algo": algo, "task": meta["task"], "observe": str(rl.observe), "samples_used": total,
        "episodes_used": -(-total // int(rl.episode_samples)),
        "eval_seeds": evaluate.seeds,
        "cost_ratio": float(np.mean([r["cost_ratio"] for r in final])),
        "cost_ratio_std": float(np.std([r["cost_ratio"] for r in final])),
        "gain_rel_error_mean": float(np.mean([r["gain_rel_error_mean"] for r in final])),
        "train_time_s": wall if bool(cfg.experiment.get("record_timings", True)) else None,
        "curve": curve,
        "_policy": latest[0],
    }  # fmt: skip
    return {"train_rl": block}, {}


def train_policy(cfg: DictConfig) -> ckpt.MlpPolicy:
    """The greedy policy after ``rl.total_steps`` steps of ``rl.algo`` on the env of ``cfg``,
    without the learning curve's evaluations (``experiment=rate_map``'s deep RL learners)."""
    from admittance_bench.rl.skrl_agents import train

    check_config(cfg)
    rl, total, meta = cfg.rl, int(cfg.rl.total_steps), _meta(cfg)
    latest: list[ckpt.MlpPolicy] = []

    def keep(step: int, weights: list[np.ndarray], biases: list[np.ndarray]) -> None:
        latest[:] = [ckpt.MlpPolicy(tuple(weights), tuple(biases), meta)]

    train(str(rl.algo), lambda: _env(cfg), int(cfg.seed), total, _settings(cfg), total, keep)
    return latest[0]


def curve_csv(curve: list[dict[str, Any]]) -> str:
    return csv_text(curve, CURVE_COLUMNS)


def write_train_rl(run_dir: Path, block: dict[str, Any], record: bool = False) -> str:
    """Write the checkpoint and the learning curve into run_dir (removing the policy from the
    block, which goes to metrics.json), and with ``record`` the ``recording.rrd`` of
    ``record.train_rl`` (the learning curve as a panel); returns the Markdown summary."""
    ckpt.save(run_dir, block.pop("_policy"))
    write_text_atomic(run_dir / "learning_curve.csv", curve_csv(block["curve"]))
    curve_plot(block, run_dir / "learning_curve.png")
    table = train_rl_table(block)
    if record:
        from admittance_bench.record.train_rl import record_train_rl

        record_train_rl(run_dir / "recording.rrd", block, table, run_dir / "learning_curve.png")
    return table
