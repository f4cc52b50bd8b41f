"""Sec. IV-A for many runs at once: ``tracking.run_episode`` over a ``mujoco.batch``, run for run.

Rows are (episode, run): with the keys (``baseline_inner``, ``inner``) and R runs, row e R + r is
episode e of run r. All rows share the model (``experiment.tracking.scene``) and the experiment's
settings; runs differ in seed and in their inner controllers' parameters (one vectorized instance
per group of equal configs, ``batched_groups``). The reference q_d(t) is the same for every row
(one time axis), so it is evaluated once per step, as a scalar, exactly as the single run does.
The true F of the metrics (``InverseDynamics``, mj_inverse on one MjData) is evaluated per row at
every step, as the single run records it: the one per-row loop left, and it serves the metrics
only (Figs. 8–10), not the control.
"""

from __future__ import annotations

import time as wallclock
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from omegaconf import DictConfig

from admittance_bench.assets import scene_path
from admittance_bench.config.build import instantiate
from admittance_bench.env.sim import load_model
from admittance_bench.errors import ConfigError, DivergenceError
from admittance_bench.metrics.tracking import tracking_block
from admittance_bench.run import status
from admittance_bench.run.arm import LEFT_ARM, RIGHT_ARM, ArmHold, InverseDynamics
from admittance_bench.run.batched_groups import group_rows, row_of
from admittance_bench.run.batched_sim import BatchedSimulation, BatchPoseLog, key_of
from admittance_bench.run.tracking import desired

KEYS = ("baseline_inner", "inner")
EpisodeResult = tuple[dict[str, Any], dict[str, np.ndarray]] | DivergenceError


def _diag_int(diag: dict[str, Any], key: str) -> int:
    return int(np.asarray(diag.get(key, 0)).reshape(-1)[0])


def run_episodes_batched(
    cfgs: Sequence[DictConfig],
    progress: Callable[[str], None],
    keys: Sequence[str] = KEYS,
    nthread: int = 1,
) -> list[list[EpisodeResult]]:
    """``run_episode(cfgs[r], keys[e])`` for every run r and key e, in one batch.

    Returns results[r][e]: (metrics block, series) as ``run_episode`` returns them, or the
    message of the ``DivergenceError`` the single run raises.
    """
    cfg, n_runs = cfgs[0], len(cfgs)
    part = cfg.experiment.tracking
    if part.joint not in RIGHT_ARM:
        raise ConfigError(
            f"experiment.tracking.joint={part.joint!r} is invalid: "
            f"allowed is one of {list(RIGHT_ARM)}"
        )
    model = load_model(scene_path(part.scene), timestep=cfg.scene.timestep_s)
    n = n_runs * len(keys)
    sim = BatchedSimulation(model, n, RIGHT_ARM, nthread=nthread)
    sim.qvel_limit = float(getattr(cfg.scene, "max_joint_speed_rad_s", np.inf))
    sim.reset(part.keyframe)
    one = sim.one.data
    hold = ArmHold(model, LEFT_ARM)
    hold.reset(one)
    oracle = InverseDynamics(model, sim.qpos_adr, sim.dof_adr)
    j = RIGHT_ARM.index(part.joint)
    groups: list[tuple[np.ndarray, Any, DictConfig]] = []
    for e, key in enumerate(keys):
        for _, rows in group_rows([key_of(c[key]) for c in cfgs]):
            node = cfgs[int(rows[0])][key]
            ctrl = instantiate(node, key, nn_joints=[j], joints=list(RIGHT_ARM), model=model)
            ctrl.reset(rows.size, int(cfgs[int(rows[0])].seed) if rows.size == 1 else 0)
            groups.append((e * n_runs + rows, ctrl, node))

    dt = float(model.opt.timestep)
    steps = int(round(part.duration_s / dt))
    q_hold = np.tile(one.qpos[sim.qpos_adr], (n, 1))
    n_w = int(part.weights_logged)
    shapes = {"time": (), "q": (7,), "q_d": (7,), "joint_error": (), "F": (), "F_hat": (),
              "nodes": (), "weights": (n_w,)}  # fmt: skip
    out = {name: np.zeros((n, steps, *shape)) for name, shape in shapes.items()}
    kp = np.zeros((n, 7))
    for rows, ctrl, _ in groups:
        kp[rows] = np.asarray(getattr(ctrl, "kp", np.zeros(7)))
    tau_e = np.zeros((n, 7))
    rate = cfg.recorder.robot_rate_hz if cfg.recorder.enabled else 0
    poses = BatchPoseLog(model, n, part.duration_s, rate)
    spent = np.zeros(n)
    died_at = np.full(n, -1)  # the step in which a row diverged
    died_poses = np.zeros(n, dtype=int)  # its poses recorded until then
    report_every = max(1, min(steps // 4, int(round(5.0 / dt))))
    with np.errstate(all="ignore"):  # dead rows may hold NaN; they are not stepped any more
        for i in range(steps):
            alive = np.flatnonzero(sim.alive)
            if alive.size == 0:
                break
            t = float(sim.time_rows[alive[0]])  # every live row is at the same time
            q, dq = sim.q(), sim.dq()
            q_r, dq_r, ddq_r = q_hold.copy(), np.zeros((n, 7)), np.zeros((n, 7))
            q_r[:, j], dq_r[:, j], ddq_r[:, j] = desired(t, part.amplitude_rad, part.time_scale_s)
            tau = np.empty((n, 7))
            for rows, ctrl, _ in groups:
                t0 = wallclock.perf_counter()
                tau[rows] = ctrl.torque(q[rows], dq[rows], q_r[rows], dq_r[rows], ddq_r[rows],
                                        tau_e[rows], dt)  # fmt: skip
                spent[rows] += (wallclock.perf_counter() - t0) / rows.size
            dalpha = ddq_r + kp * (dq_r - dq)
            for b in alive:
                out["F"][b, i] = oracle(sim.qpos[b], sim.qvel[b], dalpha[b])[j]
            out["time"][:, i], out["q"][:, i], out["q_d"][:, i] = t, q, q_r
            out["joint_error"][:, i] = q_r[:, j] - q[:, j]
            for rows, ctrl, _ in groups:
                estimate = getattr(ctrl, "estimate", None)
                out["F_hat"][rows, i] = np.nan if estimate is None else estimate[:, j]
                if hasattr(ctrl, "node_count"):
                    out["nodes"][rows, i] = ctrl.node_count()
                weights = getattr(ctrl, "weights", None)
                if weights is not None:
                    w = weights[:, :, j]
                    out["weights"][rows, i, : min(n_w, w.shape[1])] = w[:, :n_w]
            poses(i, sim)
            ctrl_full = np.zeros((n, model.nu))
            e = hold.q_hold - sim.qpos[:, hold.qpos_adr]
            ctrl_full[:, hold.actuator] = (
                hold.kp * e - hold.kd * sim.qvel[:, hold.dof_adr] + sim.qfrc_bias[:, hold.dof_adr]
            )
            sim.step(tau, ctrl_full)
            new = (~sim.alive) & (died_at < 0)
            died_at[new], died_poses[new] = i, poses.count
            if (i + 1) % report_every == 0:
                progress(f"tracking (batched, {n} rows): {t + dt:.1f}/{part.duration_s:.1f} s")

    unset = DivergenceError("not run")  # every slot is filled below
    results: list[list[EpisodeResult]] = [[unset] * len(keys) for _ in range(n_runs)]
    for rows, ctrl, node in groups:
        diag_all = ctrl.diagnostics() if hasattr(ctrl, "diagnostics") else {}
        for i_row, b in enumerate(rows.tolist()):
            e, r = divmod(b, n_runs)
            group = f"tracking/{node.name}"
            if not sim.alive[b]:  # as run_episode raises: rows 0 .. i-1, where it stopped
                err = DivergenceError(sim.reasons[b])
                i = int(died_at[b])
                kept = status.rows({name: values[b] for name, values in out.items()}, i, group)
                status.attach(
                    err, kept | poses.series(b, int(died_poses[b])), i, (i + 1) * dt, group
                )
                results[r][e] = err
                continue
            diag = row_of(diag_all, i_row, rows.size)
            series = {name: values[b] for name, values in out.items()}
            record = bool(cfg.experiment.record_timings)
            us = 1e6 * spent[b] / steps if record else float("nan")
            F_hat = series["F_hat"] if np.isfinite(series["F_hat"]).all() else np.zeros(steps)
            block = tracking_block(
                series["time"], series["q_d"][:, j], series["q"][:, j], series["F"], F_hat,
                float(part.eval_start_s),
                nodes_initial=_diag_int(diag, "nodes_initial"),
                nodes_added=_diag_int(diag, "nodes_added"),
                nodes_pruned=_diag_int(diag, "nodes_pruned"), controller_us_per_step=us,
            )  # fmt: skip
            if not record:
                block["controller_us_per_step"] = None
            results[r][e] = (
                block,
                {f"{group}/{name}": values for name, values in series.items()} | poses.series(b),
            )
    return results


def tracking_blocks(
    cfgs: Sequence[DictConfig], progress: Callable[[str], None], nthread: int = 1
) -> list[tuple[dict[str, Any], dict[str, Any]] | DivergenceError]:
    """``run_tracking`` for each run: ({"tracking": ...}, episode), or the ``DivergenceError`` it
    raises, with the same partial series, metrics and location attached (``status.attach``)."""
    out: list[tuple[dict[str, Any], dict[str, Any]] | DivergenceError] = []
    for c, per_key in zip(cfgs, run_episodes_batched(cfgs, progress, KEYS, nthread), strict=True):
        block: dict[str, Any] = {}
        episode: dict[str, Any] = {}
        for key, res in zip(KEYS, per_key, strict=True):
            if isinstance(res, DivergenceError):  # the episodes after it never ran
                status.attach(
                    res, episode, None, None, metrics={"tracking": block} if block else None
                )
                out.append(res)
                break
            block[str(c[key].name)] = res[0]
            episode.update(res[1])
        else:
            out.append(({"tracking": block}, episode))
    return out
