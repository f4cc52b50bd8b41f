"""The seven-joint interaction tasks over B runs: ``press3d`` and ``wipe``.

``press3d(cfgs, progress, nthread)`` and ``wipe(...)`` run, for every run of ``cfgs`` (configs
that may share a model), the baseline stack (``baseline_outer`` + ``baseline_inner``) and then
the proposed one (``outer`` + ``inner``), each as one pass of ``task_pass`` over the runs' rows
(one row per run; B = 1 an MjData, B > 1 a ``mujoco.batch``), as ``run.full_stack`` does.

One pass, on ``experiment.<task>.scene`` from its keyframe (``auto``: ``table`` for the table,
``home`` for the wall): the inner loop holds the start pose for ``settle_s``; the surface is then
placed ``gap_m`` ahead of the start pose (the pose CLIK holds, not the hand, which may have
sagged into it) along u = −n, n the configured outward normal (``surface``, ``tilt_deg``:
``run.surface_task``). The outer loop is full_stack's (``run.admittance_step.AdmittanceStep``):
at every sample the outer controller reads the force and the penetration x_k = u · (p_hand −
p_s), learns from (chi_{k−1}, f_{k−1}) → chi_k in scaled units on the rows of its mask, gives
f* = iota chi bounded to ``force_limit_N``, and x_r follows (``reference``), bounded and rate
limited. Per physics step x_r is smoothed, and CLIK (all seven joints, position and orientation
with ``clik.orientation``) tracks the pose p_r = p_home + (x_f − x_r(0)) u + path(t), the start
orientation held, with the velocity feedforward of both for ``clik=dls``; the inner loop gives
all seven torques with tau_e = Jᵀ f_e. f_e is the force on the hand (the normal force and the
plugin's friction) as the ``sensor`` measures it, once per physics step; the series and metrics
keep the true force (``force_N``, ``force_vec_N``, ``friction_vec_N``). The
networks of ``inner=rbfnn`` and ``prbfnn`` are those of ``experiment.<task>.networks`` (it
replaces ``inner.networks`` on the task: ``per_joint``, one network per joint of ``nn_joints``,
by default). The path (``wipe``) is tangential: ``line`` or ``circle``
at ``path_speed_m_s``, from ``path_start_s`` after the contact phase starts.

Rows are independent (one controller instance per group of equal configs), so each row
computes what its run computes alone, to the bit. A row that diverges (``Physics``, or the hand
beyond ``workspace_m`` from its start) is masked and reported with what it recorded until then.
"""

from __future__ import annotations

import time as wallclock
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from omegaconf import DictConfig

from admittance_bench.assets import scene_path
from admittance_bench.config.build import instantiate
from admittance_bench.config.experiment import start_keyframe
from admittance_bench.control.outer.seeding import run_seeds
from admittance_bench.env.arm import ArmHold, InverseDynamics, PoseLog
from admittance_bench.env.physics import physics
from admittance_bench.env.presets import discrete_sequence, plugin_config
from admittance_bench.env.sensor import ForceSensor
from admittance_bench.env.sim import load_model
from admittance_bench.episode import Episode
from admittance_bench.errors import ConfigError, DivergenceError, ModelError
from admittance_bench.metrics.admittance import admittance_block
from admittance_bench.metrics.layout import ROLE_OF_KEY, named, named_stack
from admittance_bench.robot import LEFT_ARM, RIGHT_ARM
from admittance_bench.run import status
from admittance_bench.run.admittance import lqr_reference_gains
from admittance_bench.run.admittance_step import AdmittanceStep
from admittance_bench.run.bounds import Monitor, derive, located, nominal_desired
from admittance_bench.run.full_stack import STACKS, Smoother, _copy, _diag_int, _Rows
from admittance_bench.run.interaction_metrics import seven_joint_tracking, task_block
from admittance_bench.run.rows import group_rows, key_of, row_of
from admittance_bench.run.surface_task import path_offset, surface_normal, tangents
from admittance_bench.run.timing import compile_seconds

SERIES = {"time": (), "x": (), "x_d": (), "x_r": (), "x_f": (), "force": (), "force_N": (),
          "force_target_N": (), "gain": (2,), "stiffness": (), "damping": (), "hand_pos": (3,),
          "path_ref": (3,), "surface_pos": (3,), "surface_normal": (3,), "force_vec_N": (3,),
          "friction_vec_N": (3,), "force_measured_N": (), "force_measured_vec_N": (3,),
          "orientation_error_rad": (), "q": (7,), "q_r": (7,),
          "joint_error": (7,), "F": (7,), "F_hat": (7,), "nodes": ()}  # fmt: skip
StackResult = tuple[dict[str, Any], dict[str, Any], dict[str, Any], Episode]
Outcome = Any

SETTLING = -2  # the sample a row diverged in while settling


def task_pass(
    task: str, cfgs: Sequence[DictConfig], outer_key: str, inner_key: str,
    progress: Callable[[str], None], nthread: int = 1,
) -> list[StackResult | BaseException]:  # fmt: skip
    """One stack of ``task`` for every run r, one row each: per run (admittance block, tracking
    block, task block, series), or the stop with its partial series attached."""
    cfg, n = cfgs[0], len(cfgs)
    part, env = cfg.experiment[task], cfg.env
    model = load_model(
        scene_path(str(part.scene)), plugin_config=plugin_config(env),
        timestep=cfg.scene.timestep_s,
    )  # fmt: skip
    sim = physics(model, n, RIGHT_ARM, nthread)
    if not sim.has_contact:
        raise ConfigError(
            f"experiment.{task}.scene={part.scene!r} is invalid: allowed is a scene with the "
            "contact plugin"
        )
    sim.qvel_limit = float(cfg.scene.max_joint_speed_rad_s)
    sim.torque_hold_s = float(cfg.bounds.torque_hold_s)
    sim.reset(start_keyframe(part))
    start = sim.one.data

    dt, period = float(model.opt.timestep), float(env.period_s)
    # the controllers read the force through the sensor; the series and metrics keep the true one
    sensor = ForceSensor.from_config(cfg.sensor, n, [int(c.seed) for c in cfgs], dt)
    substeps = int(round(period / dt))
    samples = int(round(part.duration_s / period))
    settle = int(round(part.settle_s / period))
    restart = int(round(part.xd_restart_s / period))
    scale = float(env.force_scale)
    S, R, G = float(cfg.admittance.S), float(cfg.admittance.R), float(cfg.admittance.G)
    A_all, B_all = discrete_sequence(env, settle + samples)
    A_e, B_e = A_all[settle:], B_all[settle:]
    gain_lqr = lqr_reference_gains(A_e, B_e, S, R, G)
    bounds = derive(
        cfg.bounds, A_e, B_e, gain_lqr, nominal_desired(samples, G, float(part.depth_m), restart),
        S, R, 0.0, restart, scale, workspace=True,
    )  # fmt: skip
    monitor = Monitor(bounds, n, S, R, " m")

    def env_model(k: int) -> tuple[np.ndarray, np.ndarray]:
        return np.asarray(A_e[k]), np.asarray(B_e[k])

    nn_joints = [RIGHT_ARM.index(str(name)) for name in part.nn_joints]
    outers: list[_Rows] = []
    inners: list[_Rows] = []
    for _, rows in group_rows([key_of(c[outer_key]) for c in cfgs]):
        node = cfgs[int(rows[0])][outer_key]
        outer = instantiate(node, outer_key, env_model=env_model, S=S, R=R, G=G, period=period)
        outer.reset(rows.size, [run_seeds(int(cfgs[int(r)].seed), 1)[0] for r in rows])
        outers.append(_Rows(rows, n, outer))
    for _, rows in group_rows([key_of(c[inner_key]) for c in cfgs]):
        node = cfgs[int(rows[0])][inner_key]
        inner = instantiate(
            node, inner_key, nn_joints=nn_joints, joints=list(RIGHT_ARM), model=model,
            networks=str(part.networks),
        )  # fmt: skip
        inner.reset(rows.size, int(cfgs[int(rows[0])].seed) if rows.size == 1 else 0)
        inners.append(_Rows(rows, n, inner))
    clik = instantiate(cfg.clik, "clik", model=model, joints=list(RIGHT_ARM), site="right_hand")
    q_start = start.qpos[sim.qpos_adr].copy()
    clik.reset(np.tile(q_start, (n, 1)), hold=np.tile(start.qpos, (n, 1)))
    dls, oriented = clik.method == "dls", bool(clik.orientation)
    p_home, quat_home = clik.forward_kinematics(clik.q_r)  # the pose CLIK holds (B, 3), (B, 4)
    rot_home = clik.chain.solve(clik.hold, clik.q_r)[1].copy()  # (B, 3, 3)

    hold = ArmHold(model, LEFT_ARM)
    hold.reset(start)
    oracle = InverseDynamics(model, sim.qpos_adr, sim.dof_adr)
    kp = np.zeros((n, 7))
    for g in inners:
        kp[g.rows] = g.ctrl.telemetry().kp
    spent = np.zeros(n)
    rate = cfg.recorder.robot_rate_hz if cfg.recorder.enabled else 0
    poses = PoseLog(model, n, part.duration_s, rate)

    normal = surface_normal(str(part.surface), float(part.tilt_deg))  # (3,) outward
    u = np.tile(-normal, (n, 1))  # interaction direction (B, 3)
    t1, t2 = tangents(normal)
    x0 = np.zeros(n)
    smoother = Smoother(float(part.smoothing_rad_s), n)
    out = {name: np.zeros((n, samples, *shape)) for name, shape in SERIES.items()}
    died_at = np.full(n, -1)
    died_poses = np.zeros(n, dtype=int)
    marked = [0]
    ctrl = np.zeros((n, model.nu))
    tau = np.empty((n, 7))
    path_t0 = [np.inf]  # the path's time origin [s from the contact phase's start]
    path = str(part.path)
    speed, size, ramp = float(part.path_speed_m_s), float(part.path_size_m), float(part.path_ramp_s)
    dx = np.zeros((n, 6 if oriented else 3))

    def mark_dead(k: int) -> None:
        if sim.dead != marked[0]:
            new = (~sim.alive) & (died_at == -1)
            died_at[new], died_poses[new] = k, poses.count
            marked[0] = sim.dead

    def true_force() -> tuple[np.ndarray, np.ndarray]:
        """The normal force and the friction on the hand [N] (B, 3) each."""
        return sim.contact()[:, 0:1] * u, sim.friction()

    def advance(x_r: np.ndarray, k: int, record: bool, measured: np.ndarray | None = None) -> None:
        """One outer period toward x_r [m] (B,); at sample k when ``record``. ``measured``: the
        sensor's reading of this first step, taken by the outer loop (B, 3) [N]."""
        for sub in range(substeps):
            x_f, v_f = smoother.step(x_r, dt)
            offset, v_path = path_offset(path, (k * substeps + sub) * dt - path_t0[0], speed,
                                         size, ramp, t1, t2)  # fmt: skip
            p_r = p_home + offset + (x_f - x0)[:, None] * u
            if dls:
                dx[:, :3] = v_f[:, None] * u + v_path
            q_r, dq_r, ddq_r = clik.step(p_r, dt, dx_r=dx if dls else None,
                                         quat_r=quat_home if oriented else None)  # fmt: skip
            q, dq = sim.q(), sim.dq()
            F_n, F_t = true_force()
            F_e = measured if sub == 0 and measured is not None else sensor.read(F_n + F_t)
            J = sim.hand_jacobian()
            tau_e = np.matmul(J.transpose(0, 2, 1), F_e[:, :, None])[:, :, 0]  # J^T f_e (61)
            for g in inners:
                c0, t0 = compile_seconds(), wallclock.perf_counter()
                t = g.take
                tau[g.sel] = g.ctrl.torque(t(q), t(dq), t(q_r), t(dq_r), t(ddq_r), t(tau_e), dt)
                took = wallclock.perf_counter() - t0 - (compile_seconds() - c0)  # no compiling
                spent[g.sel] += took / g.rows.size
            if record and sub == 0:
                dalpha = ddq_r + kp * (dq_r - dq)
                for b in np.flatnonzero(sim.alive).tolist():
                    out["F"][b, k] = oracle(sim.qpos[b], sim.qvel[b], dalpha[b])
                for g in inners:
                    tel = g.ctrl.telemetry()
                    out["F_hat"][g.rows, k] = 0.0 if tel.estimate is None else tel.estimate
                    if tel.nodes is not None:
                        out["nodes"][g.rows, k] = tel.nodes
                out["joint_error"][:, k] = q_r - q
                out["q_r"][:, k] = q_r
                out["x_f"][:, k] = x_f
                out["path_ref"][:, k] = p_home + offset
                out["force_vec_N"][:, k], out["friction_vec_N"][:, k] = F_n, F_t
                out["force_measured_vec_N"][:, k] = F_e
            if record:
                poses(k * substeps + sub, sim)
            ctrl[:, hold.actuator] = hold.torque_of(sim.qpos, sim.qvel, sim.qfrc_bias)
            sim.step(tau, ctrl)
            mark_dead(k if record else SETTLING)
            if sim.dead == n:
                return

    labels = [f"{task}/{c[outer_key].name}+{c[inner_key].name}" for c in cfgs]
    k, phase = 0, SETTLING
    try:
        with np.errstate(all="ignore"):
            for _ in range(settle):
                advance(np.zeros(n), 0, False)
                if not sim.alive.any():
                    break
            t_start = sim.time
            surface = model.site("compliant_surface").id
            live = np.flatnonzero(sim.alive)
            points = p_home + float(part.gap_m) * u  # where the task puts it: off the pose held
            sim.place_surface(live, "compliant_surface", points[live], u[live])
            p_s = sim.site_xpos[:, surface].copy()
            x_home = np.matmul((p_home - p_s)[:, None, :], u[:, :, None])[:, 0, 0]
            x0[:] = x_home
            smoother.x[:], smoother.v[:] = x_home, 0.0
            spent[:] = 0.0
            path_t0[0] = float(part.path_start_s)
            outer_step = AdmittanceStep(part, outers, x_home, period, scale)
            x_r = outer_step.x_r
            x_d = float(part.depth_m)
            phase = 0
            for k in range(samples if sim.alive.any() else 0):
                reading = sim.contact()  # (B, 5)
                F_n, F_t = true_force()
                F_true = F_n + F_t
                F_meas = sensor.read(F_true)  # this step's reading, also the inner loop's
                # the measured force along u: f + u . (F_meas - F_true) (f itself when ideal)
                f_meas = reading[:, 0] if sensor.ideal else (
                    reading[:, 0] + np.sum(u * (F_meas - F_true), axis=1)
                )  # fmt: skip
                hand = sim.hand_position()
                x = np.matmul((hand - p_s)[:, None, :], u[:, :, None])[:, 0, 0]
                alive = sim.alive.copy()
                restarted = bool(restart) and k % restart == 0
                x_r = outer_step(k, x, x_d, f_meas, alive, restarted)
                iota, f_clip = outer_step.iota, outer_step.f_clip
                out["time"][:, k], out["x"][:, k] = sim.time - t_start, x
                out["x_d"][:, k], out["x_r"][:, k] = x_d, x_r
                out["force"][:, k], out["force_N"][:, k] = reading[:, 0] / scale, reading[:, 0]
                out["force_measured_N"][:, k] = f_meas
                out["force_target_N"][:, k] = f_clip * scale
                out["gain"][:, k] = iota[:, 0]
                out["stiffness"][:, k], out["damping"][:, k] = reading[:, 2], reading[:, 3]
                out["hand_pos"][:, k], out["q"][:, k] = hand, sim.q()
                out["surface_pos"][:, k] = sim.site_xpos[:, surface]
                out["surface_normal"][:, k] = -u
                out["orientation_error_rad"][:, k] = _angle(sim.site_xmat[:, sim.site], rot_home)
                advance(np.where(sim.alive, x_r, x_home), k, True, F_meas)
                far = sim.alive & (np.linalg.norm(hand - p_home, axis=1) > part.workspace_m)
                for b in np.flatnonzero(far).tolist():
                    sim.kill(b, f"hand left the workspace at t={float(sim.time[b]):.3f} s")
                crossed = monitor(sim.time - t_start, x, out["x_d"][:, k], out["force"][:, k],
                                  reading[:, 0], out["gain"][:, k], sim.alive)  # fmt: skip
                for b, why in crossed:
                    sim.kill(b, why)
                mark_dead(k)
                if not sim.alive.any():
                    break
                x_d = float(part.depth_m) if restart and (k + 1) % restart == 0 else G * x_d
                if k and k % max(1, samples // 4) == 0:
                    size_note = f" ({n} rows)" if n > 1 else ""
                    progress(
                        f"{task}: {labels[0].split('/', 1)[1]}{size_note} "
                        f"{float(sim.time.max() - t_start.max()):.1f}/{part.duration_s:.1f} s"
                    )
    except (ConfigError, ModelError):
        raise
    except BaseException as err:
        stopped: list[StackResult | BaseException] = []
        for b in range(n):
            e = err if b == 0 else _copy(err)
            if phase == SETTLING:
                status.attach(e, {}, None, None, f"{labels[b]} (settling)")
            else:
                kept = status.rows({name: v[b] for name, v in out.items()}, k, labels[b])
                status.attach(
                    e, kept | poses.series(b, group=labels[b]), k, (k + 1) * period, labels[b]
                )
            stopped.append(e)
        return stopped

    results: list[StackResult | BaseException] = []
    eval_start = float(part.eval_start_s)
    for b, c in enumerate(cfgs):
        label = labels[b]
        rows_out = {name: values[b] for name, values in out.items()}
        if not sim.alive[b]:
            k_b = int(died_at[b])
            diverged = DivergenceError(located(sim.reasons[b], label, k_b))
            if k_b == SETTLING:
                status.attach(diverged, {}, None, None, f"{label} (settling)")
            else:
                kept = status.rows(rows_out, k_b, label) | poses.series(
                    b, int(died_poses[b]), labels[b]
                )
                status.attach(diverged, kept, k_b, (k_b + 1) * period, label)
            results.append(diverged)
            continue
        adm = admittance_block(
            rows_out["time"], rows_out["x"], rows_out["x_d"], rows_out["force"],
            rows_out["gain"], S, R, gain_lqr=None if c[outer_key].name == "lqr" else gain_lqr,
            eval_start_s=eval_start,
        )  # fmt: skip
        for key in ("force_rms_N", "force_peak_abs_N", "force_final_abs_N"):
            adm[key] = adm[key] * scale
        go = next(g for g in outers if b in g.rows)
        adm["diagnostics"] = row_of(go.ctrl.diagnostics(), go.index(b), go.rows.size)
        gi = next(g for g in inners if b in g.rows)
        diag = row_of(gi.ctrl.diagnostics(), gi.index(b), gi.rows.size)
        us = 1e6 * spent[b] / (samples * substeps) if cfg.experiment.record_timings else None
        trk = seven_joint_tracking(
            rows_out["time"], rows_out["q_r"], rows_out["q"], rows_out["F"], rows_out["F_hat"],
            eval_start, _diag_int(diag, "nodes_initial"), _diag_int(diag, "nodes_added"),
            _diag_int(diag, "nodes_pruned"), us,
        )  # fmt: skip
        job = task_block(rows_out, eval_start)
        series = {f"{label}/{name}": values for name, values in rows_out.items()}
        series[f"{label}/gain_lqr"] = gain_lqr
        results.append((adm, trk, job, series | poses.series(b, group=labels[b])))
    return results


def _angle(xmat: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """The rotation angle [rad] (B,) between site orientations xmat (B, 9) and rot (B, 3, 3)."""
    rel = np.einsum("bij,bik->bjk", rot, xmat.reshape(-1, 3, 3))
    cos = (np.trace(rel, axis1=1, axis2=2) - 1.0) / 2.0
    return np.arccos(np.clip(cos, -1.0, 1.0))


def interaction(
    task: str, cfgs: Sequence[DictConfig], progress: Callable[[str], None], nthread: int = 1
) -> list[Outcome]:
    """Both stacks of ``task`` for every run: per run ({task: ...} metrics block, episode), or
    the exception that stopped it, with the finished stack's blocks and series attached."""
    n = len(cfgs)
    adm: list[dict[str, Any]] = [{} for _ in range(n)]
    trk: list[dict[str, Any]] = [{} for _ in range(n)]
    job: list[dict[str, Any]] = [{} for _ in range(n)]
    episodes: list[Episode] = [{} for _ in range(n)]
    blocks: list[dict[str, Any]] = []
    for c, a, t, j in zip(cfgs, adm, trk, job, strict=True):
        block: dict[str, Any] = {task: {"admittance": a, "tracking": t, "task": j}}
        if c.experiment.name == task:
            block |= {"admittance": a, "tracking": t}
        blocks.append(block)
    outcomes: list[Outcome] = [None] * n
    going = list(range(n))
    for outer_key, inner_key in STACKS:
        if not going:
            break
        done = task_pass(task, [cfgs[r] for r in going], outer_key, inner_key, progress, nthread)
        still = []
        for r, res in zip(going, done, strict=True):
            if isinstance(res, BaseException):
                status.attach(
                    res, episodes[r], None, None, metrics=blocks[r] if episodes[r] else None
                )
                outcomes[r] = res
                continue
            outer_name, inner_name = str(cfgs[r][outer_key].name), str(cfgs[r][inner_key].name)
            role = ROLE_OF_KEY[outer_key]
            adm[r][role], trk[r][role] = named(outer_name, res[0]), named(inner_name, res[1])
            job[r][role] = named_stack(outer_name, inner_name, res[2])
            episodes[r].update(res[3])
            still.append(r)
        going = still
    for r in going:
        outcomes[r] = (blocks[r], episodes[r])
    return outcomes


def press3d(
    cfgs: Sequence[DictConfig], progress: Callable[[str], None], nthread: int = 1
) -> list[Outcome]:
    """``experiment=press3d``: the hand presses the configured surface (``interaction``)."""
    return interaction("press3d", cfgs, progress, nthread)


def wipe(
    cfgs: Sequence[DictConfig], progress: Callable[[str], None], nthread: int = 1
) -> list[Outcome]:
    """``experiment=wipe``: press3d with a tangential path (``interaction``)."""
    return interaction("wipe", cfgs, progress, nthread)
