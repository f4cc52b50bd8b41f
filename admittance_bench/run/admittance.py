"""Sec. IV-B: critic learning vs LQR on the exact discrete environment model.

The environment is x_{k+1} = A_e(k) x_k + B_e(k) f_k (4) with (A_e, B_e) from the ``env`` config
in normalized units (force scale 1, so ``env=paper`` is eq. (76) as printed), the desired
trajectory x_d(k+1) = G x_d(k) (54), chi = [x; x_d]. Each outer controller chooses f_k, learns
from the transition, and is scored against the time-varying LQR gain of the same step (27).
This environment is the paper's model: bilateral (it may pull), unlike the MuJoCo scene.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from omegaconf import DictConfig

from admittance_bench.config.build import instantiate
from admittance_bench.control.admittance import (
    augmented_system,
    augmented_weights,
    greedy_rollout,
    modified_reference,
)
from admittance_bench.control.interfaces import OuterController
from admittance_bench.control.lqr import dare_doubling, riccati_recursion
from admittance_bench.control.outer.seeding import child_seed, run_seeds
from admittance_bench.env.presets import discrete_sequence
from admittance_bench.episode import Episode
from admittance_bench.errors import DivergenceError
from admittance_bench.metrics.admittance import (
    admittance_block,
    quadratic_cost,
    safeguard_metrics,
)
from admittance_bench.metrics.layout import ROLE_OF_KEY, named
from admittance_bench.run import status
from admittance_bench.run.bounds import Monitor, derive, located
from admittance_bench.run.outcome import Stopped
from admittance_bench.run.stack_names import stack_group

LEARN_ALL = np.ones(1, dtype=bool)  # the one run learns from every transition
UNDEFINED_WITH_ZERO_LQR_GAIN = (
    "gain_rel_error_mean", "gain_rel_error_final", "gain_norm_rel_error_mean",
)  # fmt: skip


def lqr_reference_gains(
    A_e: np.ndarray, B_e: np.ndarray, S: float, R: float, G: float
) -> np.ndarray:
    """The time-varying LQR gain (27) from P(0) = 0 along the environment's sequence. (K, 2)"""
    A_bar, B_bar = augmented_system(A_e, B_e, G)  # (K, 2, 2), (K, 2, 1)
    Q, R_bar = augmented_weights(S, R)
    return riccati_recursion(A_bar, B_bar, Q, R_bar)[:, 0, :]


def frozen_dare_gains(A_e: np.ndarray, B_e: np.ndarray, S: float, R: float, G: float) -> np.ndarray:
    """The frozen-time DARE (26) gain of every sample's model (A_e(k), B_e(k)). (K, 2)"""
    A_bar, B_bar = augmented_system(A_e, B_e, G)
    Q, R_bar = augmented_weights(S, R)
    return dare_doubling(A_bar, B_bar, Q, R_bar)[0][:, 0, :]


def desired_realizations(
    samples: int, G: float, xd0: float, seeds: Sequence[int], restart: int, random: bool
) -> np.ndarray:
    """The x_d realization (K, B) of each seed: what ``simulate`` draws for it (restarts every
    ``restart`` > 0 samples from the seed's own stream when ``random``, else at xd0)."""
    xd = np.zeros((samples, len(seeds)))
    rngs = [np.random.default_rng(child_seed(run_seeds(int(s), 1)[0], 1)) for s in seeds]
    cur = np.full(len(seeds), float(xd0))
    for k in range(samples):
        if restart and k and k % restart == 0:
            cur = np.array([xd0 * r.standard_normal() if random else xd0 for r in rngs])
        xd[k] = cur
        cur = G * cur
    return xd


def simulate(
    controller: OuterController,
    A_e: np.ndarray,
    B_e: np.ndarray,
    G: float,
    x0: float,
    xd0: float,
    seed: int,
    restart_every: int = 0,
    restart_random: bool = True,
    group: str = "admittance",
    period: float = 1.0,
    monitor: Monitor | None = None,
) -> dict[str, np.ndarray] | Stopped:
    """One closed-loop episode of an outer controller on the discrete model (one run).

    Every ``restart_every`` > 0 samples the desired trajectory restarts: x_d ~ N(0, xd0^2) from
    the run's own stream (``restart_random``) or x_d = xd0. The restart is not a transition:
    the controller learns from chi_{k+1} = A_bar chi_k + B_bar f_k, then x_d jumps. The
    controller's noise and the restarts come from two children of ``seed``, as in
    experiments/outer_loop, so the same seed gives the same episode there and here. A
    ``monitor`` (``run.bounds``) stops the episode as diverged at the first bound it crosses;
    a stopped episode is returned as its ``Stopped``, with samples 0 .. k-1.
    """
    samples = A_e.shape[0]
    run_seed = run_seeds(seed, 1)[0]
    controller.reset(1, [child_seed(run_seed, 0)])
    restarts = np.random.default_rng(child_seed(run_seed, 1))
    chi = np.array([[x0, xd0]])  # (1, 2)
    xs, xds, fs = np.zeros(samples), np.zeros(samples), np.zeros(samples)
    gains = np.zeros((samples, 2))
    k = 0
    try:
        for k in range(samples):
            if restart_every and k and k % restart_every == 0:
                chi[0, 1] = xd0 * restarts.standard_normal() if restart_random else xd0
            gains[k] = controller.admittance_gain(k)[0, 0]
            f = controller.act(chi, k)  # (1, 1)
            chi_next = np.array([[A_e[k] * chi[0, 0] + B_e[k] * f[0, 0], G * chi[0, 1]]])
            if not (
                np.isfinite(f).all() and np.isfinite(chi_next).all() and np.isfinite(gains[k]).all()
            ):
                raise DivergenceError(
                    f"non-finite force, gain or state at sample {k} (t={k * period:.4f} s)"
                )
            if monitor is not None:
                crossed = monitor(
                    np.array([k * period]), chi[:, 0], chi[:, 1], f[:, 0], f[:, 0], gains[k : k + 1]
                )
                if crossed:
                    raise DivergenceError(located(crossed[0][1], group, k))
            controller.update(chi, f, chi_next, k, LEARN_ALL)
            xs[k], xds[k], fs[k] = chi[0, 0], chi[0, 1], f[0, 0]
            chi = chi_next
    except BaseException as err:  # diverged or interrupted at sample k: keep 0 .. k-1
        series = {"time": np.arange(k) * period, "x": xs, "x_d": xds, "force": fs, "gain": gains}
        return Stopped(err, group, status.rows(series, k, group), k, k * period)
    return {"x": xs, "x_d": xds, "force": fs, "gain": gains}


def run_admittance(
    cfg: DictConfig, progress: Callable[[str], None]
) -> tuple[dict[str, Any], Episode] | Stopped:
    part = cfg.experiment.admittance
    period = float(cfg.env.period_s)
    samples = int(round(part.duration_s / period))
    S, R, G = float(cfg.admittance.S), float(cfg.admittance.R), float(cfg.admittance.G)
    A_e, B_e = discrete_sequence(cfg.env, samples)
    gain_lqr = lqr_reference_gains(A_e, B_e, S, R, G)
    gain_dare = frozen_dare_gains(A_e, B_e, S, R, G)
    time = np.arange(samples) * period

    def env_model(k: int) -> tuple[np.ndarray, np.ndarray]:
        return np.asarray(A_e[k]), np.asarray(B_e[k])

    restart = int(round(part.xd_restart_s / period))
    x_d = desired_realizations(
        samples, G, part.xd0, [int(cfg.seed)], restart, part.xd_restart == "random"
    )[:, 0]
    bounds = derive(cfg.bounds, A_e, B_e, gain_lqr, x_d, S, R, part.x0, restart)
    block: dict[str, Any] = {}
    episode: Episode = {}
    for key in ("baseline_outer", "outer"):
        node = cfg[key]
        controller: OuterController = instantiate(
            node, key, env_model=env_model, S=S, R=R, G=G, period=period
        )
        progress(f"admittance: {node.name} over {samples} samples")
        other = "outer" if key == "baseline_outer" else "baseline_outer"
        group = stack_group("admittance", cfg, (key,), (other,))
        traj = simulate(
            controller, A_e, B_e, G, part.x0, part.xd0, int(cfg.seed), restart,
            part.xd_restart == "random", group=group, period=period,
            monitor=Monitor(bounds, 1, S, R),
        )  # fmt: skip
        if isinstance(traj, Stopped):  # with the episodes that finished
            return traj.after(episode, {"admittance": block} if block else None)
        x_r, _ = modified_reference(traj["force"], traj["x_d"], traj["gain"][:, None, :])
        # the relative gain errors are undefined where the LQR gain is zero (S = 0): null
        window = time >= float(part.eval_start_s)
        defined = bool(np.linalg.norm(gain_lqr[window], axis=1).all())
        reference = None if node.name == "lqr" or not defined else gain_lqr
        x_g, f_g = greedy_rollout(A_e, B_e, traj["x_d"], traj["gain"], part.x0)
        x_o, f_o = greedy_rollout(A_e, B_e, traj["x_d"], gain_lqr, part.x0)
        oracle = quadratic_cost(x_o, traj["x_d"], f_o, S, R)
        metrics = admittance_block(
            time, traj["x"], traj["x_d"], traj["force"], traj["gain"], S, R,
            gain_lqr=reference, eval_start_s=float(part.eval_start_s),
            gain_dare=None if reference is None else gain_dare, greedy=(x_g, f_g, oracle),
        )  # fmt: skip
        if node.name != "lqr" and not defined:
            metrics |= dict.fromkeys(UNDEFINED_WITH_ZERO_LQR_GAIN) | {
                "eval_start_s": float(part.eval_start_s)
            }
        metrics["diagnostics"] = controller.diagnostics()
        metrics |= safeguard_metrics(metrics["diagnostics"], period)
        block[ROLE_OF_KEY[key]] = named(str(node.name), metrics)
        episode[f"{group}/time"] = time
        episode.update({f"{group}/{k}": v for k, v in traj.items()})
        episode[f"{group}/x_r"] = x_r
        episode[f"{group}/gain_lqr"] = gain_lqr
        # the replays the metrics score (greedy_*, cost_ratio), for the recording's Figs. 13-16
        episode[f"{group}/greedy_force"], episode[f"{group}/oracle_force"] = f_g, f_o
        episode[f"{group}/greedy_x_r"] = modified_reference(
            f_g, traj["x_d"], traj["gain"][:, None, :]
        )[0]
    return {"admittance": block}, episode
