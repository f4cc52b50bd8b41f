"""Fig. 1 for many runs at once: ``full_stack.run_stack`` over a ``mujoco.batch``, run for run.

Rows are (stack, run): with the stacks ((baseline_outer, baseline_inner), (outer, inner)) and R
runs, row s R + r is stack s of run r. All rows share one model (the env profile lives in the
plugin's config) and the experiment's settings; runs differ in seed and in the parameters of their
controllers (``batched_groups``). Per physics step the hot path is a fixed number of calls: one
``Batch.step`` (physics, plugin, sensors), CLIK's compiled kinematics and law (``Clik`` on a
``SiteChain``), the compiled hand Jacobian for tau_e = Jᵀ f_e (``point_jacobian`` on the batch's
derived fields), one compiled network step per inner-controller group, and a few array operations
on (B, ...) arrays. The true F(q, q̇, α, α̇) of the metrics
(``InverseDynamics``, mj_inverse) is evaluated per row at the outer rate only, where the single
run records it. Every line mirrors ``run_stack`` / ``PositionLoop.advance`` with (B, ...) arrays
in place of scalars, in the same operation order, so that each row is bit-identical to its run.
"""

from __future__ import annotations

import time as wallclock
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf

from admittance_bench.assets import scene_path
from admittance_bench.config.build import instantiate
from admittance_bench.env.presets import discrete_sequence, plugin_config
from admittance_bench.env.sim import load_model
from admittance_bench.errors import ConfigError, DivergenceError
from admittance_bench.metrics.admittance import admittance_block
from admittance_bench.metrics.tracking import tracking_block
from admittance_bench.run import status
from admittance_bench.run.admittance import lqr_reference_gains
from admittance_bench.run.arm import LEFT_ARM, RIGHT_ARM, ArmHold, InverseDynamics
from admittance_bench.run.batched_groups import OuterGroup, group_rows, row_of
from admittance_bench.run.batched_sim import BatchedSimulation, BatchPoseLog, batch_clik, key_of
from admittance_bench.run.stack_plant import ReferenceSmoother

STACKS = (("baseline_outer", "baseline_inner"), ("outer", "inner"))
StackResult = tuple[dict[str, Any], dict[str, Any], dict[str, np.ndarray]] | DivergenceError


def _smoother_step(omega: float, x: np.ndarray, v: np.ndarray, x_r: np.ndarray, dt: float):
    """``ReferenceSmoother.step`` on (B,) arrays, in place; returns (x_f, x_f')."""
    if omega == 0.0:
        v[:] = (x_r - x) / dt
        x[:] = x_r
        return x.copy(), np.zeros_like(x)
    w = omega
    v += dt * (w * w * (x_r - x) - 2.0 * w * v)
    x += dt * v
    return x.copy(), v.copy()


def run_stacks_batched(
    cfgs: Sequence[DictConfig],
    progress: Callable[[str], None],
    stacks: Sequence[tuple[str, str]] = STACKS,
    nthread: int = 1,
) -> list[list[StackResult]]:
    """``run_stack(cfgs[r], *stacks[s])`` for every run r and stack s, in one batch.

    Returns results[r][s]: (admittance block, tracking block, series) as ``run_stack`` returns
    them, or the message of the ``DivergenceError`` the single run raises.
    """
    cfg, n_runs, n_stacks = cfgs[0], len(cfgs), len(stacks)
    part, env = cfg.experiment.full_stack, cfg.env
    ReferenceSmoother(float(part.smoothing_rad_s), 0.0)  # validates it as the single run does
    if part.reference not in ("solve", "integral"):
        raise ConfigError(
            f"experiment.full_stack.reference={part.reference!r} is invalid: "
            "allowed is one of ['solve', 'integral']"
        )
    for key in ("length_scale_m", "integral_gain"):
        if not float(part[key]) > 0:
            raise ConfigError(
                f"experiment.full_stack.{key}={part[key]!r} is invalid: allowed is > 0"
            )
    for key in ("settle_s", "surface_gap_m", "reference_lowpass_s", "rate_limit_m_s"):
        if not float(part[key]) >= 0:
            raise ConfigError(
                f"experiment.full_stack.{key}={part[key]!r} is invalid: allowed is >= 0"
            )
    model = load_model(
        scene_path(cfg.scene.file), plugin_config=plugin_config(env), timestep=cfg.scene.timestep_s
    )
    n = n_runs * n_stacks
    sim = BatchedSimulation(model, n, RIGHT_ARM, nthread=nthread)
    if not sim.has_contact:
        raise ConfigError(
            f"scene.file={cfg.scene.file!r} is invalid for full_stack: "
            "allowed is a scene with the contact plugin"
        )
    sim.qvel_limit = float(getattr(cfg.scene, "max_joint_speed_rad_s", np.inf))
    sim.reset(cfg.scene.keyframe)
    one = sim.one.data  # the start state every row shares

    dt, period = float(model.opt.timestep), float(env.period_s)
    substeps = int(round(period / dt))
    samples = int(round(part.duration_s / period))
    settle = int(round(part.settle_s / period))
    restart = int(round(part.xd_restart_s / period))
    scale, ell = float(env.force_scale), float(part.length_scale_m)
    S, R, G = float(cfg.admittance.S), float(cfg.admittance.R), float(cfg.admittance.G)
    A_all, B_all = discrete_sequence(env, settle + samples)
    A_e, B_e = A_all[settle:], B_all[settle:]
    gain_lqr = lqr_reference_gains(A_e, B_e, S, R, G)

    def env_model(k: int) -> tuple[np.ndarray, np.ndarray]:
        return np.asarray(A_e[k]), np.asarray(B_e[k])

    def stack_rows(s: int, rows: np.ndarray) -> np.ndarray:
        return s * n_runs + rows

    outers: list[tuple[np.ndarray, OuterGroup]] = []
    inners: list[tuple[np.ndarray, Any]] = []
    active = [str(name) for name in part.active_joints]
    if not active or any(name not in RIGHT_ARM for name in active):
        raise ConfigError(
            f"experiment.full_stack.active_joints={active!r} is invalid: "
            f"allowed is a non-empty subset of {list(RIGHT_ARM)}"
        )
    cols = np.array([RIGHT_ARM.index(name) for name in active])
    j = RIGHT_ARM.index(cfg.experiment.tracking.joint)
    for s, (outer_key, inner_key) in enumerate(stacks):
        for _, rows in group_rows([key_of(c[outer_key]) for c in cfgs]):
            node = cfgs[int(rows[0])][outer_key]

            def make(node: DictConfig = node, key: str = outer_key) -> Any:
                return instantiate(node, key, env_model=env_model, S=S, R=R, G=G, period=period)

            group = OuterGroup(make, rows.size)
            group.reset([int(cfgs[int(r)].seed) for r in rows])
            outers.append((stack_rows(s, rows), group))
        for _, rows in group_rows([key_of(c[inner_key]) for c in cfgs]):
            node = cfgs[int(rows[0])][inner_key]
            inner = instantiate(node, inner_key, nn_joints=[j], joints=list(RIGHT_ARM), model=model)
            inner.reset(rows.size, int(cfgs[int(rows[0])].seed) if rows.size == 1 else 0)
            inners.append((stack_rows(s, rows), inner))
    clik = batch_clik(cfg.clik, model, active, nthread)
    q_start = one.qpos[sim.qpos_adr].copy()
    clik.reset(np.tile(q_start[cols], (n, 1)), hold=np.tile(one.qpos, (n, 1)))
    dls = getattr(clik, "method", "") == "dls"

    hold = ArmHold(model, LEFT_ARM)
    hold.reset(one)
    held = [i for i in range(len(RIGHT_ARM)) if i not in set(cols.tolist())]
    held = held if bool(part.get("hold_others", False)) else []
    hold_right = ArmHold(model, tuple(RIGHT_ARM[i] for i in held))
    hold_right.reset(one)
    held_idx = np.array(held, dtype=int)
    oracle = InverseDynamics(model, sim.qpos_adr, sim.dof_adr)
    kp = np.zeros((n, 7))
    for rows, inner in inners:
        kp[rows] = np.asarray(getattr(inner, "kp", np.zeros(7)))
    spent = np.zeros(n)  # inner-loop wall time per row [s] (a group's time shared by its rows)
    rate = cfg.recorder.robot_rate_hz if cfg.recorder.enabled else 0
    poses = BatchPoseLog(model, n, part.duration_s, rate)

    # the position loop's state (PositionLoop.__init__ / aim), per row
    u = np.zeros((n, 3))
    p0 = sim.hand_position()
    x0 = np.zeros(n)
    xs, vs = np.zeros(n), np.zeros(n)
    omega = float(part.smoothing_rad_s)
    q0 = np.tile(q_start, (n, 1))
    rec_rows: dict[str, np.ndarray] | None = None

    settling = -2  # died_at of a row that diverged while settling
    died_at = np.full(n, -1)  # the outer sample in which a row diverged
    died_poses = np.zeros(n, dtype=int)  # its poses recorded until then

    def mark_dead(k: int) -> None:
        new = (~sim.alive) & (died_at == -1)
        died_at[new], died_poses[new] = k, poses.count

    def advance(x_r: np.ndarray, k: int, record: bool, log_poses: bool) -> None:
        for sub in range(substeps):
            x_f, v_f = _smoother_step(omega, xs, vs, x_r, dt)
            p_f = p0 + (x_f - x0)[:, None] * u
            dx = v_f[:, None] * u if dls else None
            qa, dqa, ddqa = clik.step(p_f, dt, dx_r=dx)
            q_r, dq_r, ddq_r = q0.copy(), np.zeros((n, 7)), np.zeros((n, 7))
            q_r[:, cols], dq_r[:, cols], ddq_r[:, cols] = qa, dqa, ddqa
            q, dq = sim.q(), sim.dq()
            F_e = sim.contact()[:, 0:1] * u  # (B, 3)
            J = sim.hand_jacobian()  # (B, 3, 7)
            tau_e = np.matmul(np.swapaxes(J, 1, 2), F_e[:, :, None])[:, :, 0]  # J^T f_e (61)
            tau = np.empty((n, 7))
            for rows, inner in inners:
                t0 = wallclock.perf_counter()
                tau[rows] = inner.torque(q[rows], dq[rows], q_r[rows], dq_r[rows], ddq_r[rows],
                                         tau_e[rows], dt)  # fmt: skip
                spent[rows] += (wallclock.perf_counter() - t0) / rows.size
            if held_idx.size:
                tau[:, held_idx] = hold_right_torque() - tau_e[:, held_idx]
            if record and sub == 0:
                assert rec_rows is not None
                dalpha = ddq_r + kp * (dq_r - dq)
                for b in np.flatnonzero(sim.alive):
                    rec_rows["F"][b, k] = oracle(sim.qpos[b], sim.qvel[b], dalpha[b])[j]
                for rows, inner in inners:
                    est = getattr(inner, "estimate", None)
                    rec_rows["F_hat"][rows, k] = 0.0 if est is None else est[:, j]
                    if hasattr(inner, "node_count"):
                        rec_rows["nodes"][rows, k] = inner.node_count()
                rec_rows["joint_error"][:, k] = q_r[:, j] - q[:, j]
                rec_rows["q_r"][:, k] = q_r
                rec_rows["x_f"][:, k] = x_f
            if log_poses:
                poses(k * substeps + sub, sim)
            ctrl = np.zeros((n, model.nu))
            ctrl[:, hold.actuator] = arm_hold_torque(hold)
            sim.step(tau, ctrl)
            mark_dead(k if record else settling)

    def arm_hold_torque(h: ArmHold) -> np.ndarray:
        """``ArmHold.torque`` on the batch's (B, ...) fields."""
        e = h.q_hold - sim.qpos[:, h.qpos_adr]
        return h.kp * e - h.kd * sim.qvel[:, h.dof_adr] + sim.qfrc_bias[:, h.dof_adr]

    def hold_right_torque() -> np.ndarray:
        return arm_hold_torque(hold_right)

    p_home = sim.hand_position()
    with np.errstate(all="ignore"):  # dead rows may hold NaN; they are not stepped any more
        for _ in range(settle):
            advance(np.zeros(n), 0, False, False)
        t_start = sim.time
        p_now = sim.hand_position()
        surface = model.site("compliant_surface").id
        if part.direction == "motion":
            if len(active) != 1:
                raise ConfigError(
                    f"experiment.full_stack.direction='motion' is invalid with {len(active)} "
                    "active joints: allowed is one active joint, or direction=scene"
                )
            motion = sim.hand_jacobian()[:, :, cols[0]]  # (B, 3)
            norm = np.array([np.linalg.norm(m) for m in motion])
            points = p_now + part.surface_gap_m * motion / norm[:, None]
            live = np.flatnonzero(sim.alive)
            sim.place_surface(live, "compliant_surface", points[live], motion[live])
        elif part.direction != "scene":
            raise ConfigError(
                f"experiment.full_stack.direction={part.direction!r} is invalid: "
                "allowed is 'motion' or 'scene'"
            )
        p_s = sim.site_xpos[:, surface].copy()
        u[:] = -sim.site_xmat[:, surface].reshape(n, 3, 3)[:, :, 2]
        x_home = np.matmul((p_home - p_s)[:, None, :], u[:, :, None])[:, 0, 0]
        p0[:] = p_home
        x0[:] = x_home
        xs[:], vs[:] = x_home, 0.0
        spent[:] = 0.0
        x_r = x_home.copy()
        x_lo = np.minimum(x_home, float(part.min_depth_m))
        x_d = float(part.depth_m)
        step_max = float(part.rate_limit_m_s) * period if part.rate_limit_m_s > 0 else np.inf
        lowpass = period / (period + float(part.reference_lowpass_s))
        names = {"time": (), "x": (), "x_d": (), "x_r": (), "x_f": (), "force": (), "force_N": (),
                 "gain": (2,), "stiffness": (), "damping": (), "hand_pos": (3,), "q": (7,),
                 "q_r": (7,), "joint_error": (), "F": (), "F_hat": (), "nodes": ()}  # fmt: skip
        rec_rows = {name: np.zeros((n, samples, *shape)) for name, shape in names.items()}
        out = rec_rows
        chi_prev = f_prev = None
        touched = np.zeros(n, dtype=bool)
        iota = np.zeros((n, 1, 2))
        f_star = np.zeros(n)
        for k in range(samples):
            reading = sim.contact()  # (B, 5)
            f_norm = reading[:, 0] / scale
            x = np.matmul((sim.hand_position() - p_s)[:, None, :], u[:, :, None])[:, 0, 0]
            alive = sim.alive.copy()
            chi = np.stack([x, np.full(n, x_d)], axis=1)
            chi = np.where(alive[:, None], chi, 0.0)  # dead rows: harmless zeros
            f_now = np.where(alive, f_norm, 0.0)[:, None]
            touching = reading[:, 0] < 0.0
            restarted = bool(restart) and k % restart == 0
            in_model = (touching & touched) | (not part.learn_in_contact_only)
            learn = in_model & alive & (chi_prev is not None) & (not restarted)
            for rows, group in outers:
                if chi_prev is not None and f_prev is not None:
                    group.update(chi_prev[rows] / ell, f_prev[rows] / ell, chi[rows] / ell, k - 1,
                                 learn[rows])  # fmt: skip
                iota[rows] = group.admittance_gain(k)
                f_star[rows] = ell * group.act(chi[rows] / ell, k)[:, 0]
            lim = part.force_limit_N / scale
            f_clip = np.clip(f_star, -lim, lim)
            if part.reference == "solve":
                i_x = iota[:, 0, 0]
                ok = np.abs(i_x) > part.iota_x_min
                target = np.where(ok, x + (f_norm - f_clip) / np.where(ok, i_x, 1.0), x_d)
                target = x_r + lowpass * (target - x_r)
            else:
                target = x_r + part.integral_gain * (f_norm - f_clip)
            x_r = np.clip(x_r + np.clip(target - x_r, -step_max, step_max), x_lo, part.max_depth_m)
            out["time"][:, k], out["x"][:, k] = sim.time - t_start, x
            out["x_d"][:, k], out["x_r"][:, k] = x_d, x_r
            out["force"][:, k], out["force_N"][:, k] = f_norm, reading[:, 0]
            out["gain"][:, k] = iota[:, 0]
            out["stiffness"][:, k], out["damping"][:, k] = reading[:, 2], reading[:, 3]
            out["hand_pos"][:, k], out["q"][:, k] = sim.hand_position(), sim.q()
            advance(np.where(sim.alive, x_r, x_home), k, True, bool(rate))
            far = sim.alive & (np.abs(x) > 0.5)
            for b in np.flatnonzero(far).tolist():
                t = float(sim.time_rows[b])
                sim.kill(
                    np.array([b]), [f"hand left the workspace (x = {x[b]:.3f} m) at t={t:.3f} s"]
                )
            mark_dead(k)
            chi_prev, f_prev, touched = chi, f_now, touching
            x_d = float(part.depth_m) if restart and (k + 1) % restart == 0 else G * x_d
            if k and k % max(1, samples // 4) == 0:
                progress(
                    f"full_stack (batched, {n} rows): "
                    f"{float(sim.time_rows.max() - t_start[0]):.1f}/{part.duration_s:.1f} s"
                )

    unset = DivergenceError("not run")  # every slot is filled below
    results: list[list[StackResult]] = [[unset] * n_stacks for _ in range(n_runs)]
    for s, (outer_key, inner_key) in enumerate(stacks):
        for r, c in enumerate(cfgs):
            b = int(s * n_runs + r)
            label = f"full_stack/{c[outer_key].name}+{c[inner_key].name}"
            rows_out = {name: values[b] for name, values in out.items()}
            if not sim.alive[b]:  # as run_stack stops: rows 0 .. k-1 of sample k, or settling
                err = DivergenceError(sim.reasons[b])
                k = int(died_at[b])
                if k == settling:
                    status.attach(err, {}, None, None, f"{label} (settling)")
                else:
                    kept = status.rows(rows_out, k, label) | poses.series(b, int(died_poses[b]))
                    status.attach(err, kept, k, (k + 1) * period, label)
                results[r][s] = err
                continue
            adm = admittance_block(
                rows_out["time"], rows_out["x"], rows_out["x_d"], rows_out["force"],
                rows_out["gain"], S, R, gain_lqr=None if c[outer_key].name == "lqr" else gain_lqr,
                eval_start_s=float(part.eval_start_s),
            )  # fmt: skip
            for key in ("force_rms_N", "force_peak_abs_N", "force_final_abs_N"):
                adm[key] = adm[key] * scale
            group_o = next(((rows, g) for rows, g in outers if b in rows))
            i_o = int(np.flatnonzero(group_o[0] == b)[0])
            if group_o[1].has_diagnostics():
                adm["diagnostics"] = group_o[1].diagnostics(i_o)
            rows_i, inner = next(((rows, g) for rows, g in inners if b in rows))
            i_i = int(np.flatnonzero(rows_i == b)[0])
            diag = inner.diagnostics() if hasattr(inner, "diagnostics") else {}
            diag = row_of(diag, i_i, rows_i.size)
            us = 1e6 * spent[b] / (samples * substeps) if cfg.experiment.record_timings else None
            trk = tracking_block(
                rows_out["time"], rows_out["q_r"][:, j], rows_out["q"][:, j], rows_out["F"],
                rows_out["F_hat"], float(part.eval_start_s),
                nodes_initial=int(np.asarray(diag.get("nodes_initial", 0)).reshape(-1)[0]),
                nodes_added=int(np.asarray(diag.get("nodes_added", 0)).reshape(-1)[0]),
                nodes_pruned=int(np.asarray(diag.get("nodes_pruned", 0)).reshape(-1)[0]),
                controller_us_per_step=us if us is not None else float("nan"),
            )  # fmt: skip
            if us is None:
                trk["controller_us_per_step"] = None
            series = {f"{label}/{name}": values for name, values in rows_out.items()}
            series[f"{label}/gain_lqr"] = gain_lqr
            results[r][s] = (adm, trk, series | poses.series(b))
    return results


def full_stack_blocks(
    cfgs: Sequence[DictConfig], progress: Callable[[str], None], nthread: int = 1
) -> list[tuple[dict[str, Any], dict[str, Any]] | DivergenceError]:
    """``run_full_stack`` for each run: (metrics block, episode), or the ``DivergenceError`` it
    raises, with the same partial series, finished blocks and location attached."""
    results = run_stacks_batched(cfgs, progress, STACKS, nthread)
    out: list[tuple[dict[str, Any], dict[str, Any]] | DivergenceError] = []
    for c, per_stack in zip(cfgs, results, strict=True):
        adm: dict[str, Any] = {}
        trk: dict[str, Any] = {}
        episode: dict[str, Any] = {}
        block: dict[str, Any] = {"full_stack": {"admittance": adm, "tracking": trk}}
        if c.experiment.name == "full_stack":
            block |= {"admittance": adm, "tracking": trk}
        for (outer_key, inner_key), res in zip(STACKS, per_stack, strict=True):
            if isinstance(res, DivergenceError):  # the stacks after it never ran
                status.attach(res, episode, None, None, metrics=block if episode else None)
                out.append(res)
                break
            adm[str(c[outer_key].name)], trk[str(c[inner_key].name)] = res[0], res[1]
            episode.update(res[2])
        else:
            out.append((block, episode))
    return out


__all__ = ["STACKS", "full_stack_blocks", "run_stacks_batched", "OmegaConf"]
