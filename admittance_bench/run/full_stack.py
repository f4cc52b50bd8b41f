"""Fig. 1 in MuJoCo over B runs: contact plugin, outer admittance loop, CLIK, inner torque loop.

``full_stack(cfgs, progress, nthread)`` runs, for every run of ``cfgs`` (configs that may share a
model, ``run.groups``), the baseline stack (``baseline_outer`` + ``baseline_inner``) and then the
proposed one (``outer`` + ``inner``), each as one pass of ``stack_pass`` over the runs' rows (one
row per run; B = 1 is a single run on an MjData, B > 1 a ``mujoco.batch``). A run whose baseline
diverged does not run the proposed stack.

One pass (one outer period ``env.period_s`` per sample k, ``substeps`` physics steps per period):
the inner loop first holds the start pose for ``settle_s`` (and learns gravity there); the surface
is then placed ``surface_gap_m`` ahead of the hand along u (direction ``motion``: the hand's
motion for the active joint). At every sample the outer loop
(``run.admittance_step.AdmittanceStep``: learning on its mask, f* = iota chi + exploration, the
modified reference x_r) reads the penetration x_k = u · (p_hand − p_s) and the measured force.
Per physics step a critically damped filter (``smoothing_rad_s``) smooths x_r, CLIK turns
p_r = p_home + (x_r − x_r(0)) u into q_r, the inner loop gives the torques with tau_e = Jᵀ f_e,
and with ``hold_others`` the right arm's inactive joints are held by PD + true bias
(``ArmHold``) instead.

Rows are independent: every controller is vectorized over its rows (one instance per group of
equal configs), so each row computes what its run computes alone, to the bit. A row that diverges
(``Physics``, or the hand beyond 0.5 m) is masked and reported with what it recorded until then.
"""

from __future__ import annotations

import time as wallclock
from collections.abc import Callable, Sequence
from typing import Any

import numba
import numpy as np
from omegaconf import DictConfig

from admittance_bench.assets import scene_path
from admittance_bench.config.build import instantiate
from admittance_bench.control.admittance import greedy_rollout, modified_reference
from admittance_bench.control.outer.seeding import child_seed, run_seeds
from admittance_bench.env.arm import ArmHold, InverseDynamics, PoseLog
from admittance_bench.env.physics import physics
from admittance_bench.env.presets import discrete_sequence, plugin_config
from admittance_bench.env.sensor import ForceSensor
from admittance_bench.env.sim import load_model
from admittance_bench.episode import Episode
from admittance_bench.errors import ConfigError, DivergenceError, ModelError
from admittance_bench.metrics.admittance import admittance_block, quadratic_cost, safeguard_metrics
from admittance_bench.metrics.layout import ROLE_OF_KEY, named
from admittance_bench.metrics.tracking import tracking_block
from admittance_bench.robot import LEFT_ARM, RIGHT_ARM
from admittance_bench.run import status
from admittance_bench.run.admittance import frozen_dare_gains, lqr_reference_gains
from admittance_bench.run.admittance_step import AdmittanceStep
from admittance_bench.run.bounds import Monitor, derive, located, nominal_desired, replay_crosses
from admittance_bench.run.rows import group_rows, key_of, row_of
from admittance_bench.run.timing import compile_seconds

STACKS = (("baseline_outer", "baseline_inner"), ("outer", "inner"))
SERIES = {"time": (), "x": (), "x_d": (), "x_r": (), "x_f": (), "force": (), "force_N": (),
          "gain": (2,), "stiffness": (), "damping": (), "hand_pos": (3,), "q": (7,), "q_r": (7,),
          "joint_error": (), "F": (), "F_hat": (), "nodes": (),
          "force_measured_N": ()}  # fmt: skip
StackResult = tuple[dict[str, Any], dict[str, Any], Episode]
Outcome = Any  # a part's result for one run, or the BaseException that stopped it

SETTLING = -2  # the sample a row diverged in while settling
FORCE_KEYS = ("force_rms_N", "force_peak_abs_N", "force_final_abs_N")  # normalized -> N


class Smoother:
    """x_f'' = ω² (x_r − x_f) − 2 ω x_f' (critically damped) over (B,) rows, semi-implicit Euler
    over dt [s]; ω = 0 passes the held x_r through."""

    def __init__(self, omega: float, n: int):
        self.omega, self.x, self.v = float(omega), np.zeros(n), np.zeros(n)

    def step(self, x_r: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Advance toward x_r [m] (B,); returns (x_f [m], x_f' [m/s]) (B,), new arrays."""
        x_f, v_f = np.empty_like(self.x), np.empty_like(self.v)
        _smoother_step(self.x, self.v, x_r, self.omega, dt, x_f, v_f)
        return x_f, v_f


@numba.njit(cache=True)
def _smoother_step(
    x: np.ndarray, v: np.ndarray, x_r: np.ndarray, omega: float, dt: float,
    x_f: np.ndarray, v_f: np.ndarray,
) -> None:  # fmt: skip
    """``Smoother.step`` in place on x, v (B,); x_f, v_f (B,) get the filter's output."""
    for b in range(x.size):
        if omega == 0.0:
            v[b] = (x_r[b] - x[b]) / dt
            x[b] = x_r[b]
            v_f[b] = 0.0
        else:
            v[b] += dt * (omega * omega * (x_r[b] - x[b]) - 2.0 * omega * v[b])
            x[b] += dt * v[b]
            v_f[b] = v[b]
        x_f[b] = x[b]


class _Rows:
    """A controller over some rows of B: ``sel`` indexes them (a slice when they are all rows),
    ``take(a)`` is a's part for it (a itself if all)."""

    def __init__(self, rows: np.ndarray, n: int, ctrl: Any):
        self.rows, self.ctrl = rows, ctrl
        self.whole = rows.size == n and bool((rows == np.arange(n)).all())
        self.sel: slice | np.ndarray = slice(None) if self.whole else rows

    def take(self, a: np.ndarray) -> np.ndarray:
        return a if self.whole else a[self.rows]

    def index(self, b: int) -> int:
        """Row b's index within the group's rows."""
        return int(np.flatnonzero(self.rows == b)[0])


def stack_pass(
    cfgs: Sequence[DictConfig], outer_key: str, inner_key: str, progress: Callable[[str], None],
    nthread: int = 1,
) -> list[StackResult | BaseException]:  # fmt: skip
    """One stack (``cfgs[r][outer_key]`` + ``cfgs[r][inner_key]``) for every run r, one row each.

    Returns per run (admittance block, tracking block, series), or the ``DivergenceError`` (or
    the interruption, or the error) that stopped it, with its partial series attached
    (``status.attach``). A config or model error is raised.
    """
    cfg, n = cfgs[0], len(cfgs)
    part, env = cfg.experiment.full_stack, cfg.env
    model = load_model(
        scene_path(cfg.scene.file), plugin_config=plugin_config(env), timestep=cfg.scene.timestep_s
    )
    sim = physics(model, n, RIGHT_ARM, nthread)
    if not sim.has_contact:
        raise ConfigError(
            f"scene.file={cfg.scene.file!r} is invalid for full_stack: "
            "allowed is a scene with the contact plugin"
        )
    sim.qvel_limit = float(cfg.scene.max_joint_speed_rad_s)
    sim.torque_hold_s = float(cfg.bounds.torque_hold_s)
    sim.reset(cfg.scene.keyframe)
    start = sim.one.data  # the start state every row shares

    dt, period = float(model.opt.timestep), float(env.period_s)
    # the controllers read the force through the sensor; the series and metrics keep the true one
    sensor = ForceSensor.from_config(cfg.sensor, n, [int(c.seed) for c in cfgs], dt)
    friction = bool(env.get("friction_viscous", 0.0) or env.get("friction_coulomb", 0.0))

    def true_force() -> np.ndarray:
        """The force on the hand [N] (B, 3): f along u, plus the tangential friction."""
        F = sim.contact()[:, 0:1] * u
        return F + sim.friction() if friction else F

    substeps = int(round(period / dt))
    samples = int(round(part.duration_s / period))
    settle = int(round(part.settle_s / period))
    restart = int(round(part.xd_restart_s / period))
    scale = float(env.force_scale)
    S, R, G = float(cfg.admittance.S), float(cfg.admittance.R), float(cfg.admittance.G)
    A_all, B_all = discrete_sequence(env, settle + samples)
    A_e, B_e = A_all[settle:], B_all[settle:]  # what the outer loop sees from its first sample
    gain_lqr = lqr_reference_gains(A_e, B_e, S, R, G)
    gain_dare = frozen_dare_gains(A_e, B_e, S, R, G)
    bounds = derive(
        cfg.bounds, A_e, B_e, gain_lqr, nominal_desired(samples, G, float(part.depth_m), restart),
        S, R, 0.0, restart, scale, workspace=True,
    )  # fmt: skip
    monitor = Monitor(bounds, n, S, R, " m")

    def env_model(k: int) -> tuple[np.ndarray, np.ndarray]:
        return np.asarray(A_e[k]), np.asarray(B_e[k])

    active = [str(name) for name in part.active_joints]
    cols = np.array([RIGHT_ARM.index(name) for name in active])  # active joints among the arm's
    j = RIGHT_ARM.index(cfg.experiment.tracking.joint)
    outers: list[_Rows] = []
    inners: list[_Rows] = []
    for _, rows in group_rows([key_of(c[outer_key]) for c in cfgs]):
        node = cfgs[int(rows[0])][outer_key]

        def make(node: DictConfig = node) -> Any:
            return instantiate(node, outer_key, env_model=env_model, S=S, R=R, G=G, period=period)

        outer = make()
        outer.reset(rows.size, [run_seeds(int(cfgs[int(r)].seed), 1)[0] for r in rows])
        outers.append(_Rows(rows, n, outer))
    for _, rows in group_rows([key_of(c[inner_key]) for c in cfgs]):
        node = cfgs[int(rows[0])][inner_key]
        inner = instantiate(node, inner_key, nn_joints=[j], joints=list(RIGHT_ARM), model=model)
        inner.reset(rows.size, int(cfgs[int(rows[0])].seed) if rows.size == 1 else 0)
        inners.append(_Rows(rows, n, inner))
    clik = instantiate(cfg.clik, "clik", model=model, joints=active, site="right_hand")
    q_start = start.qpos[sim.qpos_adr].copy()
    clik.reset(np.tile(q_start[cols], (n, 1)), hold=np.tile(start.qpos, (n, 1)))
    dls = clik.method == "dls"

    hold = ArmHold(model, LEFT_ARM)
    hold.reset(start)
    held = [i for i in range(len(RIGHT_ARM)) if i not in set(cols.tolist())]
    held = held if bool(part.hold_others) else []
    hold_right = ArmHold(model, tuple(RIGHT_ARM[i] for i in held))
    hold_right.reset(start)
    held_idx = np.array(held, dtype=int)
    oracle = InverseDynamics(model, sim.qpos_adr, sim.dof_adr)
    kp = np.zeros((n, 7))
    for g in inners:
        kp[g.rows] = g.ctrl.telemetry().kp
    spent = np.zeros(n)  # inner-loop wall time per row [s] (a group's time shared by its rows)
    rate = cfg.recorder.robot_rate_hz if cfg.recorder.enabled else 0
    poses = PoseLog(model, n, part.duration_s, rate)

    u = np.zeros((n, 3))  # interaction direction per row
    push = part.exploration == "torque"  # the outer loop's exploration enters the torques
    push_N = np.zeros(n)  # its push at the hand along u [N], set every outer sample
    averaged = part.transitions == "averaged"  # the learners see the period's means
    p_s = np.zeros((n, 3))  # the surface's point once placed
    sums = np.zeros((2, n))  # over the period: penetration [m], measured force along u [N]
    held_contact = np.ones(n, dtype=bool)  # the hand touched at every step of the period
    p0 = sim.hand_position()
    x0 = np.zeros(n)
    smoother = Smoother(float(part.smoothing_rad_s), n)
    q0 = np.tile(q_start, (n, 1))
    out = {name: np.zeros((n, samples, *shape)) for name, shape in SERIES.items()}
    died_at = np.full(n, -1)  # the outer sample in which a row diverged
    died_poses = np.zeros(n, dtype=int)  # its poses recorded until then
    marked = [0]  # rows dead when mark_dead last looked
    ctrl = np.zeros((n, model.nu))  # the left arm's hold torques (the rest: the arm's)
    tau = np.empty((n, 7))

    def mark_dead(k: int) -> None:
        if sim.dead != marked[0]:  # a row died since the last call
            new = (~sim.alive) & (died_at == -1)
            died_at[new], died_poses[new] = k, poses.count
            marked[0] = sim.dead

    def advance(x_r: np.ndarray, k: int, record: bool, measured: np.ndarray | None = None) -> None:
        """One outer period toward x_r [m] (B,); at sample k when ``record``. ``measured``: the
        sensor's reading of this first step, taken by the outer loop (B, 3) [N]."""
        # the joint reference: q0 (q̇, q̈ 0) on the inactive joints, CLIK's on the active ones
        q_r, dq_r, ddq_r = q0.copy(), np.zeros((n, 7)), np.zeros((n, 7))
        for sub in range(substeps):
            x_f, v_f = smoother.step(x_r, dt)
            p_f = p0 + (x_f - x0)[:, None] * u
            dx = v_f[:, None] * u if dls else None
            qa, dqa, ddqa = clik.step(p_f, dt, dx_r=dx)
            q_r[:, cols], dq_r[:, cols], ddq_r[:, cols] = qa, dqa, ddqa
            q, dq = sim.q(), sim.dq()
            F_e = measured if sub == 0 and measured is not None else sensor.read(true_force())
            if averaged and record and sub > 0:  # steps 1 .. substeps - 1; the next sample
                # adds its own reading: step i's state with the force its step applies
                f_u = np.sum(u * F_e, axis=1)
                sums[0] += np.sum((sim.hand_position() - p_s) * u, axis=1)
                sums[1] += f_u
                held_contact[:] &= f_u < 0.0
            J = sim.hand_jacobian()  # (B, 3, 7)
            tau_e = np.matmul(J.transpose(0, 2, 1), F_e[:, :, None])[:, :, 0]  # J^T f_e (61)
            if push:  # the exploration push at the hand, J^T (push_N u), with tau_e's sign
                F_p = push_N[:, None] * u
                tau_e = tau_e - np.matmul(J.transpose(0, 2, 1), F_p[:, :, None])[:, :, 0]
            for g in inners:
                c0, t0 = compile_seconds(), wallclock.perf_counter()
                t = g.take
                tau[g.sel] = g.ctrl.torque(t(q), t(dq), t(q_r), t(dq_r), t(ddq_r), t(tau_e), dt)
                took = wallclock.perf_counter() - t0 - (compile_seconds() - c0)  # no compiling
                spent[g.sel] += took / g.rows.size
            if held_idx.size:
                tau[:, held_idx] = (
                    hold_right.torque_of(sim.qpos, sim.qvel, sim.qfrc_bias) - tau_e[:, held_idx]
                )
            if record and sub == 0:
                dalpha = ddq_r + kp * (dq_r - dq)
                for b in np.flatnonzero(sim.alive).tolist():
                    out["F"][b, k] = oracle(sim.qpos[b], sim.qvel[b], dalpha[b])[j]
                for g in inners:
                    tel = g.ctrl.telemetry()
                    out["F_hat"][g.rows, k] = 0.0 if tel.estimate is None else tel.estimate[:, j]
                    if tel.nodes is not None:
                        out["nodes"][g.rows, k] = tel.nodes
                out["joint_error"][:, k] = q_r[:, j] - q[:, j]
                out["q_r"][:, k] = q_r
                out["x_f"][:, k] = x_f
            if record:
                poses(k * substeps + sub, sim)
            ctrl[:, hold.actuator] = hold.torque_of(sim.qpos, sim.qvel, sim.qfrc_bias)
            sim.step(tau, ctrl)
            mark_dead(k if record else SETTLING)
            if sim.dead == n:
                return

    # x_d's restarts: depth_m, or depth_m |z| with z ~ N(0, 1) from each run's own stream
    # (a child of its seed apart from the controllers')
    restarts = [np.random.default_rng(child_seed(run_seeds(int(c.seed), 1)[0], 1)) for c in cfgs]

    def restart_depths() -> np.ndarray:
        depth = float(part.depth_m)
        if part.xd_restart == "fixed":
            return np.full(n, depth)
        return np.array([depth * abs(float(r.standard_normal())) for r in restarts])

    labels = [f"full_stack/{c[outer_key].name}+{c[inner_key].name}" for c in cfgs]
    k, phase = 0, SETTLING
    p_home = sim.hand_position()
    try:
        with np.errstate(all="ignore"):  # dead rows may hold NaN; they are not stepped any more
            for _ in range(settle):
                advance(np.zeros(n), 0, False)
                if not sim.alive.any():
                    break
            t_start = sim.time
            p_now = sim.hand_position()
            surface = model.site("compliant_surface").id
            if part.direction == "motion":
                motion = sim.hand_jacobian()[:, :, cols[0]]  # (B, 3)
                norm = np.array([np.linalg.norm(m) for m in motion])
                points = p_now + part.surface_gap_m * motion / norm[:, None]
                live = np.flatnonzero(sim.alive)
                sim.place_surface(live, "compliant_surface", points[live], motion[live])
            p_s[:] = sim.site_xpos[:, surface]
            u[:] = -sim.site_xmat[:, surface].reshape(n, 3, 3)[:, :, 2]  # into the environment
            x_home = np.matmul((p_home - p_s)[:, None, :], u[:, :, None])[:, 0, 0]
            p0[:] = p_home
            x0[:] = x_home
            smoother.x[:], smoother.v[:] = x_home, 0.0  # at rest where CLIK holds: no jump
            spent[:] = 0.0  # time the inner loop takes during the episode only
            outer_step = AdmittanceStep(part, outers, x_home, period, scale)
            x_r = outer_step.x_r
            x_d = np.full(n, float(part.depth_m))
            phase = 0
            for k in range(samples if sim.alive.any() else 0):
                reading = sim.contact()  # (B, 5)
                F_true = true_force()
                F_meas = sensor.read(F_true)  # this step's reading, also the inner loop's
                # the measured force along u: f + u . (F_meas - F_true) (f itself when ideal)
                f_meas = reading[:, 0] if sensor.ideal else (
                    reading[:, 0] + np.sum(u * (F_meas - F_true), axis=1)
                )  # fmt: skip
                x = np.matmul((sim.hand_position() - p_s)[:, None, :], u[:, :, None])[:, 0, 0]
                alive = sim.alive.copy()
                restarted = bool(restart) and k % restart == 0  # x_d jumped
                f_u = np.sum(u * F_meas, axis=1)  # the last step of the period just ended
                held_contact[:] &= f_u < 0.0
                means = ((sums[0] + x) / substeps, (sums[1] + f_u) / substeps, held_contact.copy())
                x_r = outer_step(k, x, x_d, f_meas, alive, restarted, means if averaged else None)
                sums[:], held_contact[:] = 0.0, True
                iota = outer_step.iota
                push_N[:] = outer_step.push_N
                out["time"][:, k], out["x"][:, k] = sim.time - t_start, x
                out["x_d"][:, k], out["x_r"][:, k] = x_d, x_r
                out["force"][:, k], out["force_N"][:, k] = reading[:, 0] / scale, reading[:, 0]
                out["force_measured_N"][:, k] = f_meas
                out["gain"][:, k] = iota[:, 0]
                out["stiffness"][:, k], out["damping"][:, k] = reading[:, 2], reading[:, 3]
                out["hand_pos"][:, k], out["q"][:, k] = sim.hand_position(), sim.q()
                advance(np.where(sim.alive, x_r, x_home), k, True, F_meas)
                t_k = sim.time - t_start
                crossed = monitor(t_k, x, out["x_d"][:, k], out["force"][:, k], reading[:, 0],
                                  out["gain"][:, k], sim.alive)  # fmt: skip
                for b, why in crossed:
                    sim.kill(b, why)
                mark_dead(k)
                if not sim.alive.any():
                    break
                x_d = restart_depths() if restart and (k + 1) % restart == 0 else G * x_d
                if k and k % max(1, samples // 4) == 0:
                    size = f" ({n} rows)" if n > 1 else ""
                    progress(
                        f"full_stack: {labels[0].split('/', 1)[1]}{size} "
                        f"{float(sim.time.max() - t_start.max()):.1f}/{part.duration_s:.1f} s"
                    )
    except (ConfigError, ModelError):
        raise
    except BaseException as err:  # interrupted, or a bug: every live row stops here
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
    for b, c in enumerate(cfgs):
        label = labels[b]
        rows_out = {name: values[b] for name, values in out.items()}
        if not sim.alive[b]:  # rows 0 .. k-1 of the sample k it stopped in, or settling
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
        learner = c[outer_key].name != "lqr"
        greedy = None
        stable = True
        if learner:  # the gains replayed on model (4) without exploration, and the oracle's
            x_g, f_g = greedy_rollout(A_e, B_e, rows_out["x_d"], rows_out["gain"], 0.0)
            x_o, f_o = greedy_rollout(A_e, B_e, rows_out["x_d"], gain_lqr, 0.0)
            greedy = (x_g, f_g, quadratic_cost(x_o, rows_out["x_d"], f_o, S, R))
            # unstable: the replay would itself have crossed the model's bounds
            model_bounds = derive(cfg.bounds, A_e, B_e, gain_lqr, rows_out["x_d"], S, R, 0.0,
                                  restart)  # fmt: skip
            stable = not replay_crosses(model_bounds, x_g, rows_out["x_d"], f_g, S, R)
        adm = admittance_block(
            rows_out["time"], rows_out["x"], rows_out["x_d"], rows_out["force"],
            rows_out["gain"], S, R, gain_lqr=gain_lqr if learner else None,
            eval_start_s=float(part.eval_start_s), gain_dare=gain_dare if learner else None,
            greedy=greedy,
        )  # fmt: skip
        for key in FORCE_KEYS:
            for name in (key, f"greedy_{key}"):
                if adm.get(name) is not None:
                    adm[name] = adm[name] * scale
        # the replay on model (4), not on the loop's environment: named apart from cost_ratio
        ratio = adm.pop("cost_ratio", None)
        adm["model_replay"] = None if not learner else "stable" if stable else "unstable"
        adm["model_replay_cost_ratio"] = ratio if stable else None
        go = next(g for g in outers if b in g.rows)
        adm["diagnostics"] = row_of(go.ctrl.diagnostics(), go.index(b), go.rows.size)
        adm |= safeguard_metrics(adm["diagnostics"], period)
        gi = next(g for g in inners if b in g.rows)
        diag = row_of(gi.ctrl.diagnostics(), gi.index(b), gi.rows.size)
        us = 1e6 * spent[b] / (samples * substeps) if cfg.experiment.record_timings else None
        trk = tracking_block(
            rows_out["time"], rows_out["q_r"][:, j], rows_out["q"][:, j], rows_out["F"],
            rows_out["F_hat"], float(part.eval_start_s),
            nodes_initial=_diag_int(diag, "nodes_initial"),
            nodes_added=_diag_int(diag, "nodes_added"),
            nodes_pruned=_diag_int(diag, "nodes_pruned"),
            controller_us_per_step=us if us is not None else float("nan"),
        )  # fmt: skip
        if us is None:
            trk["controller_us_per_step"] = None
        series = {f"{label}/{name}": values for name, values in rows_out.items()}
        series[f"{label}/gain_lqr"] = gain_lqr
        if learner:  # the replays the metrics score (greedy_*, cost_ratio), in N, for the recording
            series[f"{label}/greedy_force_N"] = f_g * scale
            series[f"{label}/oracle_force_N"] = f_o * scale
            iota = rows_out["gain"][:, None, :]
            series[f"{label}/greedy_x_r"] = modified_reference(f_g, rows_out["x_d"], iota)[0]
        results.append((adm, trk, series | poses.series(b, group=labels[b])))
    return results


def _diag_int(diag: dict[str, Any], key: str) -> int:
    return int(np.asarray(diag.get(key, 0)).reshape(-1)[0])


def _copy(err: BaseException) -> BaseException:
    """A copy of ``err`` for another run (each run's error carries its own partial record)."""
    twin = type(err).__new__(type(err))
    twin.__dict__.update({k: v for k, v in vars(err).items() if k not in status.ATTACHED})
    twin.args = err.args
    return twin


def full_stack(
    cfgs: Sequence[DictConfig], progress: Callable[[str], None], nthread: int = 1
) -> list[Outcome]:
    """Both stacks for every run: per run ({"full_stack": ...} metrics block, episode), or the
    exception that stopped it, with the finished stack's blocks and series attached."""
    n = len(cfgs)
    adm: list[dict[str, Any]] = [{} for _ in range(n)]
    trk: list[dict[str, Any]] = [{} for _ in range(n)]
    episodes: list[Episode] = [{} for _ in range(n)]
    blocks: list[dict[str, Any]] = []
    for c, a, t in zip(cfgs, adm, trk, strict=True):
        block: dict[str, Any] = {"full_stack": {"admittance": a, "tracking": t}}
        if c.experiment.name == "full_stack":
            block |= {"admittance": a, "tracking": t}
        blocks.append(block)
    outcomes: list[Outcome] = [None] * n
    going = list(range(n))
    for outer_key, inner_key in STACKS:
        if not going:
            break
        done = stack_pass([cfgs[r] for r in going], outer_key, inner_key, progress, nthread)
        still = []
        for r, res in zip(going, done, strict=True):
            if isinstance(res, BaseException):  # the stacks after it never run
                status.attach(
                    res, episodes[r], None, None, metrics=blocks[r] if episodes[r] else None
                )
                outcomes[r] = res
                continue
            role = ROLE_OF_KEY[outer_key]
            adm[r][role] = named(str(cfgs[r][outer_key].name), res[0])
            trk[r][role] = named(str(cfgs[r][inner_key].name), res[1])
            episodes[r].update(res[2])
            still.append(r)
        going = still
    for r in going:
        outcomes[r] = (blocks[r], episodes[r])
    return outcomes
