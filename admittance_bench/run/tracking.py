"""Sec. IV-A over B runs: PRBFNN vs conventional RBFNN torque control of the Baxter right arm.

Joint ``experiment.tracking.joint`` (right_s1) tracks q_d = A sin(t / T_s) from the ``zero`` pose
(the paper's x(0) = 0) while the other right-arm joints are held at their start by the same
controller (q_r constant); the left arm is held by ``ArmHold``. Control at every physics step.
``tracking(cfgs, progress, nthread)`` runs each inner controller (``baseline_inner``, then
``inner``) as one pass of ``episode_pass`` over the runs' rows (one row per run: an MjData for
one, a ``mujoco.batch`` for more); a run whose baseline diverged does not run the second. Every
row computes what its run computes alone, to the bit; a diverging row is masked and reported.
"""

from __future__ import annotations

import time as wallclock
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from omegaconf import DictConfig

from admittance_bench.assets import scene_path
from admittance_bench.config.build import instantiate
from admittance_bench.control.interfaces import InnerController
from admittance_bench.env.arm import ArmHold, InverseDynamics, PoseLog
from admittance_bench.env.physics import physics
from admittance_bench.env.sensor import ForceSensor
from admittance_bench.env.sim import load_model
from admittance_bench.episode import Episode
from admittance_bench.errors import ConfigError, ModelError
from admittance_bench.metrics.layout import ROLE_OF_KEY, named
from admittance_bench.metrics.tracking import tracking_block
from admittance_bench.robot import LEFT_ARM, RIGHT_ARM
from admittance_bench.run import status
from admittance_bench.run.bounds import located
from admittance_bench.run.outcome import Stopped, diverged
from admittance_bench.run.rows import Rows, diag_int, group_rows, key_of, row_of
from admittance_bench.run.stack_names import stack_group
from admittance_bench.run.timing import compile_seconds

KEYS = ("baseline_inner", "inner")
EpisodeResult = tuple[dict[str, Any], Episode]
Outcome = Any  # a part's result for one run, or the Stopped of how it stopped


def desired(t: float, amplitude: float, time_scale: float) -> tuple[float, float, float]:
    """q_d, q̇_d, q̈_d of q_d = A sin(t / T_s) [rad, rad/s, rad/s²]."""
    w = 1.0 / time_scale
    return (
        amplitude * np.sin(w * t),
        amplitude * w * np.cos(w * t),
        -amplitude * w * w * np.sin(w * t),
    )


def episode_pass(
    cfgs: Sequence[DictConfig], key: str, progress: Callable[[str], None], nthread: int = 1
) -> list[EpisodeResult | Stopped]:
    """The episode of ``cfgs[r][key]`` for every run r, one row each: per run (metrics block,
    series), or how it stopped (``Stopped``, with its series until then)."""
    cfg, n = cfgs[0], len(cfgs)
    part = cfg.experiment.tracking
    model, sim, hold = _physics(cfg, n, nthread)
    start = sim.one.data
    oracle = InverseDynamics(model, sim.qpos_adr, sim.dof_adr)
    j = RIGHT_ARM.index(part.joint)
    groups = _groups(cfgs, key, j, model)

    dt = float(model.opt.timestep)
    steps = int(round(part.duration_s / dt))
    q_hold = np.tile(start.qpos[sim.qpos_adr], (n, 1))
    n_w = int(part.weights_logged)
    # free motion: the true force on the hand is 0; the controllers read the sensor's reading
    sensor = ForceSensor.from_config(cfg.sensor, n, [int(c.seed) for c in cfgs], dt)
    no_force = np.zeros((n, 3))
    out = _series(n, steps, n_w, not sensor.ideal)
    kp = np.zeros((n, 7))
    for g in groups:
        kp[g.rows] = g.ctrl.telemetry().kp
    tau_e = np.zeros((n, 7))
    tau = np.empty((n, 7))
    ctrl_full = np.zeros((n, model.nu))
    rate = cfg.recorder.robot_rate_hz if cfg.recorder.enabled else 0
    poses = PoseLog(model, n, part.duration_s, rate)
    spent = np.zeros(n)
    died_at = np.full(n, -1)  # the step in which a row diverged
    died_poses = np.zeros(n, dtype=int)  # its poses recorded until then
    report_every = max(1, min(steps // 4, int(round(5.0 / dt))))  # a line per 5 s at least
    other = KEYS[1 - KEYS.index(key)] if key in KEYS else key
    labels = [stack_group("tracking", c, (key,), (other,)) for c in cfgs]
    amplitude, time_scale = float(part.amplitude_rad), float(part.time_scale_s)
    every_row = np.arange(n)
    marked = 0  # rows dead when last looked
    i = 0
    try:
        with np.errstate(all="ignore"):  # dead rows may hold NaN; they are not stepped any more
            for i in range(steps):
                if sim.dead == n:
                    break
                alive = np.flatnonzero(sim.alive) if sim.dead else every_row
                t = float(sim.time[alive[0]])  # every live row is at the same time
                q, dq = sim.q(), sim.dq()
                q_r, dq_r, ddq_r = q_hold.copy(), np.zeros((n, 7)), np.zeros((n, 7))
                q_r[:, j], dq_r[:, j], ddq_r[:, j] = desired(t, amplitude, time_scale)
                if not sensor.ideal:  # tau_e = J^T f_e (61) of the measured force
                    F_meas = sensor.read(no_force)
                    J = sim.hand_jacobian()  # (B, 3, 7)
                    tau_e = np.matmul(J.transpose(0, 2, 1), F_meas[:, :, None])[:, :, 0]
                    out["force_measured_N"][:, i] = F_meas
                # the first call is the warm-up (first touch of the kernels' data): not timed
                _torques(groups, (q, dq, q_r, dq_r, ddq_r, tau_e), dt, tau, spent if i else None)
                dalpha = ddq_r + kp * (dq_r - dq)
                for b in alive.tolist():
                    out["F"][b, i] = oracle(sim.qpos[b], sim.qvel[b], dalpha[b])[j]
                out["time"][:, i], out["q"][:, i], out["q_d"][:, i] = t, q, q_r
                out["joint_error"][:, i] = q_r[:, j] - q[:, j]
                _telemetry(out, groups, i, j, n_w)
                poses(i, sim)
                ctrl_full[:, hold.actuator] = hold.torque_of(sim.qpos, sim.qvel, sim.qfrc_bias)
                sim.step(tau, ctrl_full)
                if sim.dead != marked:  # a row died in this step
                    new = (~sim.alive) & (died_at < 0)
                    died_at[new], died_poses[new] = i, poses.count
                    marked = sim.dead
                if (i + 1) % report_every == 0:
                    size = f" ({n} rows)" if n > 1 else ""
                    progress(
                        f"tracking: {cfgs[0][key].name}{size} {t + dt:.1f}/{part.duration_s:.1f} s"
                    )
    except (ConfigError, ModelError):
        raise
    except BaseException as err:  # interrupted or a bug at step i: keep rows 0 .. i-1
        stopped: list[EpisodeResult | Stopped] = []
        for b in range(n):
            kept = status.rows({name: v[b] for name, v in out.items()}, i, labels[b])
            kept |= poses.series(b, group=labels[b])
            stopped.append(Stopped(err, labels[b], kept, i, (i + 1) * dt))
        return stopped
    dead = (died_at, died_poses)
    return [_result(cfg, b, sim, out, groups, labels[b], poses, dead, spent[b]) for b in range(n)]


def _physics(cfg: DictConfig, n: int, nthread: int) -> tuple[Any, Any, ArmHold]:
    """The tracking scene's model, its physics over n rows at the keyframe, the left arm's hold."""
    part = cfg.experiment.tracking
    model = load_model(scene_path(part.scene), timestep=cfg.scene.timestep_s)
    sim = physics(model, n, RIGHT_ARM, nthread)
    sim.qvel_limit = float(cfg.scene.max_joint_speed_rad_s)
    sim.torque_hold_s = float(cfg.bounds.torque_hold_s)
    sim.reset(part.keyframe)
    hold = ArmHold(model, LEFT_ARM)
    hold.reset(sim.one.data)
    return model, sim, hold


def _series(n: int, steps: int, n_w: int, sensed: bool) -> dict[str, np.ndarray]:
    """The episode's series (B, steps, ...), zero; ``sensed``: with the measured force."""
    shapes = {"time": (), "q": (7,), "q_d": (7,), "joint_error": (), "F": (), "F_hat": (),
              "nodes": (), "weights": (n_w,)}  # fmt: skip
    if sensed:
        shapes["force_measured_N"] = (3,)
    return {name: np.zeros((n, steps, *shape)) for name, shape in shapes.items()}


def _torques(
    groups: Sequence[Rows], state: tuple[np.ndarray, ...], dt: float, tau: np.ndarray,
    spent: np.ndarray | None,
) -> None:  # fmt: skip
    """Every group's torques into tau (B, 7) from (q, q̇, q_r, q̇_r, q̈_r, tau_e); their time
    without compiling added to ``spent`` (B,) [s] unless None."""
    for g in groups:
        c0, t0 = compile_seconds(), wallclock.perf_counter()
        tau[g.sel] = g.ctrl.torque(*(g.take(a) for a in state), dt)
        took = wallclock.perf_counter() - t0 - (compile_seconds() - c0)
        if spent is not None:
            spent[g.sel] += took / g.rows.size


def _groups(cfgs: Sequence[DictConfig], key: str, j: int, model: Any) -> list[Rows]:
    """The inner controllers of ``key``, one per group of equal configs."""
    groups: list[Rows] = []
    for _, rows in group_rows([key_of(c[key]) for c in cfgs]):
        node = cfgs[int(rows[0])][key]
        ctrl = instantiate_inner(node, key, j, model)
        ctrl.reset(rows.size, int(cfgs[int(rows[0])].seed) if rows.size == 1 else 0)
        groups.append(Rows(rows, len(cfgs), ctrl))
    return groups


def _telemetry(
    out: dict[str, np.ndarray], groups: Sequence[Rows], i: int, j: int, n_w: int
) -> None:
    """Step i's estimate of joint j, nodes and first ``n_w`` weights of every group."""
    for g in groups:
        tel = g.ctrl.telemetry()
        out["F_hat"][g.rows, i] = np.nan if tel.estimate is None else tel.estimate[:, j]
        if tel.nodes is not None:
            out["nodes"][g.rows, i] = tel.nodes
        if tel.weights is not None:
            w = tel.weights[:, :, j]
            out["weights"][g.rows, i, : min(n_w, w.shape[1])] = w[:, :n_w]


def _result(
    cfg: DictConfig, b: int, sim: Any, out: dict[str, np.ndarray], groups: Sequence[Rows],
    group: str, poses: PoseLog, dead: tuple[np.ndarray, np.ndarray], spent: float,
) -> EpisodeResult | Stopped:  # fmt: skip
    """Run b's block and series, or its divergence with the rows 0 .. i-1 of the step i it
    stopped in."""
    part = cfg.experiment.tracking
    dt = float(sim.model.opt.timestep)
    series = {name: values[b] for name, values in out.items()}
    steps = len(series["time"])
    j = RIGHT_ARM.index(part.joint)
    if not sim.alive[b]:
        i_b = int(dead[0][b])
        kept = status.rows(series, i_b, group) | poses.series(b, int(dead[1][b]), group)
        reason = located(sim.reasons[b], group, i_b)
        return diverged(reason, group, series=kept, step=i_b, time_s=(i_b + 1) * dt)
    g = next(g for g in groups if b in g.rows)
    diag = row_of(g.ctrl.diagnostics(), g.index(b), g.rows.size)
    record = bool(cfg.experiment.record_timings)
    us = 1e6 * spent / max(steps - 1, 1) if record else float("nan")
    F_hat = series["F_hat"] if np.isfinite(series["F_hat"]).all() else np.zeros(steps)
    block = tracking_block(
        series["time"], series["q_d"][:, j], series["q"][:, j], series["F"], F_hat,
        float(part.eval_start_s),
        nodes_initial=diag_int(diag, "nodes_initial"),
        nodes_added=diag_int(diag, "nodes_added"),
        nodes_pruned=diag_int(diag, "nodes_pruned"), controller_us_per_step=us,
    )  # fmt: skip
    if not record:
        block["controller_us_per_step"] = None
    named = {f"{group}/{name}": values for name, values in series.items()}
    return block, named | poses.series(b, group=group)


def instantiate_inner(node: DictConfig, key: str, j: int, model: Any) -> InnerController:
    """The inner controller of config ``node`` for the tracked joint j (index among the arm's)."""
    ctrl: InnerController = instantiate(node, key, nn_joints=[j], joints=list(RIGHT_ARM),
                                        model=model)  # fmt: skip
    return ctrl


def tracking(
    cfgs: Sequence[DictConfig], progress: Callable[[str], None], nthread: int = 1
) -> list[Outcome]:
    """Both episodes for every run: per run ({"tracking": ...}, episode), or how it stopped
    (``Stopped``), with the finished episode's block and series."""
    n = len(cfgs)
    blocks: list[dict[str, Any]] = [{} for _ in range(n)]
    episodes: list[Episode] = [{} for _ in range(n)]
    outcomes: list[Outcome] = [None] * n
    going = list(range(n))
    for key in KEYS:
        if not going:
            break
        done = episode_pass([cfgs[r] for r in going], key, progress, nthread)
        still = []
        for r, res in zip(going, done, strict=True):
            if isinstance(res, Stopped):  # the episodes after it never run
                block = {"tracking": blocks[r]} if blocks[r] and episodes[r] else None
                outcomes[r] = res.after(episodes[r], block)
                continue
            blocks[r][ROLE_OF_KEY[key]] = named(str(cfgs[r][key].name), res[0])
            episodes[r].update(res[1])
            still.append(r)
        going = still
    for r in going:
        outcomes[r] = ({"tracking": blocks[r]}, episodes[r])
    return outcomes
