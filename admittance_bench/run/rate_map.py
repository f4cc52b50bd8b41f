"""The error-versus-rate map: every learner on eq. (76) at several rates, model level.

Learners: the online learners of ``LEARNERS``, the frozen-time DARE (``dare``, a model-based
non-learner), and the deep RL agents ``sac`` and ``ppo`` (the ``rl`` extra), trained at each
rate and seed with the ``rl.*`` settings. ``samples_used`` is what a learner learned from.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig

from admittance_bench.config.experiment import DEEP_RL_LEARNERS as DEEP_RL
from admittance_bench.control.admittance import greedy_rollout
from admittance_bench.control.interfaces import OuterController
from admittance_bench.control.outer import (
    CriticBankController,
    CriticController,
    IdentifiedController,
)
from admittance_bench.control.outer.seeding import child_seed, run_seeds
from admittance_bench.errors import ConfigError
from admittance_bench.metrics.admittance import gain_errors, quadratic_cost
from admittance_bench.report.rate_map_table import rate_map_plot, rate_map_table
from admittance_bench.run.admittance import (
    desired_realizations,
    discrete_sequence,
    frozen_dare_gains,
    lqr_reference_gains,
)
from admittance_bench.run.bounds import Monitor, derive
from admittance_bench.run.io import csv_text, write_text_atomic

LEARNERS: dict[str, Callable[[float, float, float], OuterController]] = {
    "critic": lambda S, R, rate: CriticController(S, R),
    "critic_time_local": lambda S, R, rate: CriticController(S, R, time_order=1, forgetting=0.9),
    "critic_bank": lambda S, R, rate: CriticBankController(S, R, rate=rate),
    "identified": lambda S, R, rate: IdentifiedController(S, R),
}
NON_LEARNERS = ("dare",)
SCORES = (
    "gain_rel_error_mean", "gain_rel_error_dare_mean", "gain_norm_rel_error_mean", "cost_ratio",
)  # fmt: skip
COLUMNS = ("learner", "rate", "seed", *SCORES, "samples_used")


def simulate_batch(
    controller: OuterController,
    A_e: np.ndarray,
    B_e: np.ndarray,
    G: float,
    x0: float,
    xd0: float,
    seeds: Sequence[int],
    restart_every: int,
    restart_random: bool,
    monitor: Monitor | None = None,
) -> dict[str, np.ndarray]:
    """``run.admittance.simulate`` for B = len(seeds) rows at once.

    A_e, B_e (K,) are shared by the rows. Returns x, x_d, force (K, B), gain (K, B, 2) and
    alive (B,) bool; a row whose force, gain or state stops being finite, or that crosses a
    bound of ``monitor`` (``run.bounds``), is frozen (it learns nothing more, its later samples
    are NaN) and marked not alive.
    """
    samples, n = A_e.shape[0], len(seeds)
    run_seed = [run_seeds(int(s), 1)[0] for s in seeds]
    controller.reset(n, [child_seed(r, 0) for r in run_seed])
    restarts = [np.random.default_rng(child_seed(r, 1)) for r in run_seed]
    chi = np.tile([x0, xd0], (n, 1)).astype(float)  # (B, 2)
    xs, xds, fs = (np.full((samples, n), np.nan) for _ in range(3))
    gains = np.full((samples, n, 2), np.nan)
    alive = np.ones(n, dtype=bool)
    for k in range(samples):
        if restart_every and k and k % restart_every == 0:
            for b, rng in enumerate(restarts):
                chi[b, 1] = xd0 * rng.standard_normal() if restart_random else xd0
        gain = controller.admittance_gain(k)[:, 0, :]  # (B, 2)
        f = controller.act(chi, k)  # (B, 1)
        chi_next = np.stack([A_e[k] * chi[:, 0] + B_e[k] * f[:, 0], G * chi[:, 1]], axis=1)
        finite = np.isfinite(f[:, 0]) & np.isfinite(chi_next).all(1) & np.isfinite(gain).all(1)
        alive &= finite
        if monitor is not None:
            t = np.full(n, float(k))
            for r, _ in monitor(t, chi[:, 0], chi[:, 1], f[:, 0], f[:, 0], gain, alive):
                alive[r] = False
        controller.update(chi, f, chi_next, k, alive.copy())
        xs[k, alive], xds[k, alive], fs[k, alive] = chi[alive, 0], chi[alive, 1], f[alive, 0]
        gains[k, alive] = gain[alive]
        chi = np.where(alive[:, None], chi_next, 0.0)
    return {"x": xs, "x_d": xds, "force": fs, "gain": gains, "alive": alive}


def score_rows(
    time: np.ndarray,
    gain: np.ndarray,
    x_d: np.ndarray,
    alive: np.ndarray,
    A_e: np.ndarray,
    B_e: np.ndarray,
    refs: tuple[np.ndarray, np.ndarray],
    S: float,
    R: float,
    x0: float,
    eval_start_s: float,
) -> list[dict[str, float]]:
    """The ``SCORES`` of each row; gain (K, B, 2), x_d (K, B); refs = (K_recursion, K_dare)."""
    gain_lqr, gain_dare = refs
    out: list[dict[str, float]] = []
    for b in range(gain.shape[1]):
        if not alive[b]:
            out.append(dict.fromkeys(SCORES, float("nan")))
            continue
        vs_lqr = gain_errors(time, gain[:, b], gain_lqr, eval_start_s)
        vs_dare = gain_errors(time, gain[:, b], gain_dare, eval_start_s)
        x_g, f_g = greedy_rollout(A_e, B_e, x_d[:, b], gain[:, b], x0)
        x_o, f_o = greedy_rollout(A_e, B_e, x_d[:, b], gain_lqr, x0)
        oracle = quadratic_cost(x_o, x_d[:, b], f_o, S, R)
        cost = quadratic_cost(x_g, x_d[:, b], f_g, S, R)
        ratio = cost / oracle if oracle > 0.0 and np.isfinite(cost) else float("nan")
        out.append(
            {
                "gain_rel_error_mean": vs_lqr["gain_rel_error_mean"],
                "gain_rel_error_dare_mean": vs_dare["gain_rel_error_mean"],
                "gain_norm_rel_error_mean": vs_lqr["gain_norm_rel_error_mean"],
                "cost_ratio": ratio,
            }
        )
    return out


def _desired_only(
    samples: int, G: float, x0: float, xd0: float, seeds: Sequence[int], restart: int, rnd: bool
) -> np.ndarray:
    """The x_d realization (K, B) of each seed (what ``simulate_batch`` draws for it)."""
    return desired_realizations(samples, G, xd0, seeds, restart, rnd)


def _deep_rl_cfg(cfg: DictConfig, name: str, rate: float, seed: int) -> DictConfig:
    """The train_rl config of learner ``name`` at ``rate`` and ``seed`` with the map's x_d."""
    run = cfg.copy()
    run.env.rate, run.seed, run.rl.algo = rate, seed, name
    for key in ("x0", "xd0", "xd_restart_s", "xd_restart"):
        run.experiment.admittance[key] = cfg.experiment.rate_map[key]
    return run


def _deep_rl_batch(
    cfg: DictConfig, name: str, rate: float, seeds: Sequence[int], A_e: np.ndarray,
    B_e: np.ndarray, monitor: Monitor, progress: Callable[[str], None],
) -> dict[str, np.ndarray]:  # fmt: skip
    """Per seed: train ``name`` at ``rate``, then its greedy policy over the map's episode."""
    from admittance_bench.control.outer.policy import PolicyController
    from admittance_bench.run.train_rl import train_policy

    part, G = cfg.experiment.rate_map, float(cfg.admittance.G)
    restart = int(round(float(part.xd_restart_s) / float(cfg.env.period_s)))
    runs = []
    for b, seed in enumerate(seeds):
        progress(f"rate_map: training {name} at rate {rate:g}, seed {seed}, "
                 f"{int(cfg.rl.total_steps)} steps")  # fmt: skip
        policy = train_policy(_deep_rl_cfg(cfg, name, rate, seed))
        one = Monitor([monitor.rows[b]], 1, monitor.S, monitor.R)
        runs.append(simulate_batch(
            PolicyController.from_policy(policy), A_e, B_e, G, part.x0, part.xd0, [seed],
            restart, str(part.xd_restart) == "random", one,
        ))  # fmt: skip
    out = {k: np.concatenate([r[k] for r in runs], axis=1) for k in ("x", "x_d", "force")}
    out["gain"] = np.concatenate([r["gain"] for r in runs], axis=1)
    out["alive"] = np.concatenate([r["alive"] for r in runs])
    return out


def _own_cost_ratio(
    traj: dict[str, np.ndarray], A_e: np.ndarray, B_e: np.ndarray, gain_lqr: np.ndarray,
    S: float, R: float, x0: float,
) -> list[float]:  # fmt: skip
    """Per row: the cost (57) of the trajectory itself over the oracle's on its x_d."""
    out = []
    for b in range(traj["x"].shape[1]):
        x_o, f_o = greedy_rollout(A_e, B_e, traj["x_d"][:, b], gain_lqr, x0)
        oracle = quadratic_cost(x_o, traj["x_d"][:, b], f_o, S, R)
        cost = quadratic_cost(traj["x"][:, b], traj["x_d"][:, b], traj["force"][:, b], S, R)
        ok = bool(traj["alive"][b]) and oracle > 0.0 and np.isfinite(cost)
        out.append(cost / oracle if ok else float("nan"))
    return out


def check_deep_rl(cfg: DictConfig) -> None:
    """``ConfigError`` before anything runs if a deep RL learner of the map cannot train."""
    from admittance_bench.rl.skrl_agents import check_config

    part = cfg.experiment.rate_map
    for name in [str(x) for x in part.learners if str(x) in DEEP_RL]:
        if "rl" not in cfg:
            raise ConfigError(
                f"experiment.rate_map.learners={name!r} is invalid here: it needs the rl.* "
                "settings of experiment=rate_map (this config has no rl)"
            )
        for rate in part.rates:
            check_config(_deep_rl_cfg(cfg, name, float(rate), int(cfg.seed)))


def run_rate_map(
    cfg: DictConfig, progress: Callable[[str], None]
) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """For each rate r of ``experiment.rate_map.rates`` (``env.rate``: 1 = the paper's 0.05
    rad/sample)
    and each learner of ``experiment.rate_map.learners``, the seeds run as one batch of B rows on
    the
    exact discrete model x_{k+1} = A_e(k) x_k + B_e(k) f_k of ``run.admittance`` (restarts of x_d as
    there; row b of a batch draws what ``run.admittance.simulate`` draws with its seed). Each row is
    scored over [eval_start_s, end] by:

    - ``gain_rel_error_mean``: mean ||iota_k - K_k|| / ||K_k||, iota_k the gain applied at k
    (learned
      from the transitions up to k - 1), K_k the recursion (27) from P(0) = 0;
    - ``gain_rel_error_dare_mean``: the same against the frozen-time DARE (26) of sample k;
    - ``gain_norm_rel_error_mean``: mean | ||iota_k|| - ||K_k|| | / ||K_k||;
    - ``cost_ratio``: cost (57) of the greedy replay of iota (no exploration) over that of the
    oracle
      LQR (the recursion's gains), on the same x_d realization (NaN where the oracle's cost is 0 or
      the replay diverges).

    Learners (``LEARNERS``): ``critic`` (the paper's algorithm), ``critic_time_local`` (time-local
    critic of order 1, forgetting 0.9), ``critic_bank`` (32 critics over the phase of eq. (76)'s
    cycle at that rate), ``identified`` (environment row, order 2); ``dare`` is the
    frozen-time DARE of each sample, a model-based non-learner. A row whose state diverges is
    reported with NaN scores and counted in ``diverged``. Files: ``rate_map.{csv,md,png}`` and, with
    the recorder on, ``recording.rrd`` (``record.rate_map``).
    """
    part = cfg.experiment.rate_map
    period = float(cfg.env.period_s)
    samples = int(round(float(part.duration_s) / period))
    S, R, G = float(cfg.admittance.S), float(cfg.admittance.R), float(cfg.admittance.G)
    seeds = [int(cfg.seed) + i for i in range(int(part.seeds))]
    restart = int(round(float(part.xd_restart_s) / period))
    rnd = str(part.xd_restart) == "random"
    time = np.arange(samples) * period
    rows: list[dict[str, Any]] = []
    diverged: dict[str, int] = {}
    check_deep_rl(cfg)
    for rate in [float(r) for r in part.rates]:
        env = cfg.env.copy()
        env.rate = rate
        A_e, B_e = discrete_sequence(env, samples)
        refs = (lqr_reference_gains(A_e, B_e, S, R, G), frozen_dare_gains(A_e, B_e, S, R, G))
        for learner in part.learners:
            name = str(learner)
            progress(
                f"rate_map: {name} at rate {rate:g} over {samples} samples, {len(seeds)} seeds"
            )
            if name == "dare":
                x_d = _desired_only(samples, G, part.x0, part.xd0, seeds, restart, rnd)
                gain = np.broadcast_to(refs[1][:, None, :], (samples, len(seeds), 2))
                alive = np.ones(len(seeds), dtype=bool)
            else:
                x_d = _desired_only(samples, G, part.x0, part.xd0, seeds, restart, rnd)
                bounds = [
                    derive(cfg.bounds, A_e, B_e, refs[0], x_d[:, b], S, R, part.x0, restart)
                    for b in range(len(seeds))
                ]
                monitor = Monitor(bounds, len(seeds), S, R)
                if name in DEEP_RL:
                    traj = _deep_rl_batch(cfg, name, rate, seeds, A_e, B_e, monitor, progress)
                else:
                    traj = simulate_batch(
                        LEARNERS[name](S, R, rate), A_e, B_e, G, part.x0, part.xd0, seeds,
                        restart, rnd, monitor,
                    )  # fmt: skip
                x_d, gain, alive = traj["x_d"], traj["gain"], traj["alive"]
            diverged[name] = diverged.get(name, 0) + int((~alive).sum())
            scores = score_rows(
                time, gain, x_d, alive, A_e, B_e, refs, S, R, part.x0, float(part.eval_start_s)
            )
            if name in DEEP_RL:
                own = _own_cost_ratio(traj, A_e, B_e, refs[0], S, R, part.x0)
                for sc, ratio in zip(scores, own, strict=True):
                    sc["cost_ratio"] = ratio
            used = 0 if name in NON_LEARNERS else samples
            used = int(cfg.rl.total_steps) if name in DEEP_RL else used
            for seed, sc in zip(seeds, scores, strict=True):
                rows.append(
                    {"learner": name, "rate": rate, "seed": seed, **sc, "samples_used": used}
                )
    block = {"rows": rows, "summary": summarize(rows), "diverged": diverged}
    return {"rate_map": block}, {}


def summarize(rows: list[dict[str, Any]]) -> dict[str, dict[str, dict[str, list[float]]]]:
    """learner -> rate (str) -> score -> [mean, std] over seeds (NaN rows left out)."""
    out: dict[str, dict[str, dict[str, list[float]]]] = {}
    for row in rows:
        out.setdefault(row["learner"], {}).setdefault(repr(row["rate"]), {})
    for learner, by_rate in out.items():
        for rate in by_rate:
            mine = [r for r in rows if r["learner"] == learner and repr(r["rate"]) == rate]
            for score in SCORES:
                v = np.array([r[score] for r in mine], dtype=float)
                v = v[np.isfinite(v)]
                stats = [float(v.mean()), float(v.std())] if v.size else [float("nan")] * 2
                by_rate[rate][score] = stats
    return out


def rate_map_csv(rows: list[dict[str, Any]]) -> str:
    return csv_text(rows, COLUMNS)


def write_rate_map(run_dir: Path, block: dict[str, Any], record: bool = False) -> str:
    """Write rate_map.csv, rate_map.md and rate_map.png into run_dir, and with ``record`` the
    recording.rrd of ``record.rate_map`` (a panel of the map); returns the Markdown."""
    table = rate_map_table(block)
    write_text_atomic(run_dir / "rate_map.csv", rate_map_csv(block["rows"]))
    write_text_atomic(run_dir / "rate_map.md", table)
    rate_map_plot(block, run_dir / "rate_map.png")
    if record:
        from admittance_bench.record.rate_map import record_rate_map

        record_rate_map(run_dir / "recording.rrd", block, table, run_dir / "rate_map.png")
    return table
