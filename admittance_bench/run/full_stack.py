"""Fig. 1 in MuJoCo: contact plugin, outer admittance loop, CLIK, inner NN torque loop.

The contact plugin is the environment (``env`` config, forces in N). At every outer sample k (period
``env.period_s``, a whole number of physics steps) the outer controller reads the measured force and
the hand position along the interaction direction u (into the surface), x_k = u · (p_hand − p_s)
(> 0 inside), forms chi_k = [x_k; x_d,k] in the paper's normalized units (force / force_scale) and
learns from (chi_{k−1}, f_{k−1}) → chi_k; only the LQR baseline reads the environment's true
(A_e, B_e). The admittance model gives the modified reference x_r (``reference``):

- ``solve``: f_e = iota_x x_r + iota_d x_d + e solved for x_r with the measured force f_e, e being
  the exploration the controller adds (``act`` − iota chi); i.e. x_r = x + (f_e − f*)/iota_x with
  f* = act(chi), the admittance model (58) read as in the reproduction notes;
- ``integral``: x_r(k+1) = x_r(k) + k_f (f_e − f*) (force tracking, robust for small iota_x).

CLIK turns p_r = p_0 + (x_r − x_0) u into q_r at every physics step, and the inner loop produces
the torques with tau_e = Jᵀ F_e from the measured contact force.
"""

from __future__ import annotations

import time as wallclock
from collections.abc import Callable
from typing import Any

import numpy as np
from omegaconf import DictConfig

from admittance_bench.assets import scene_path
from admittance_bench.config.environment import plugin_config
from admittance_bench.env.sim import Simulation, load_model
from admittance_bench.errors import ConfigError, DivergenceError
from admittance_bench.metrics.admittance import admittance_block
from admittance_bench.metrics.tracking import tracking_block
from admittance_bench.run.admittance import discrete_sequence, lqr_reference_gains
from admittance_bench.run.arm import LEFT_ARM, RIGHT_ARM, ArmHold, InverseDynamics, PoseLog
from admittance_bench.run.build import instantiate
from admittance_bench.run.trajectory import Episode

REFERENCES = ("solve", "integral")


def run_stack(
    cfg: DictConfig, outer_key: str, inner_key: str, progress: Callable[[str], None]
) -> tuple[dict[str, Any], dict[str, Any], Episode]:
    """One full-stack episode; returns (admittance block, tracking block, series)."""
    part = cfg.experiment.full_stack
    if part.reference not in REFERENCES:
        raise ConfigError(f"experiment.full_stack.reference={part.reference!r} is invalid: allowed is one of {list(REFERENCES)}")
    env = cfg.env
    model = load_model(
        scene_path(cfg.scene.file), plugin_config=plugin_config(env), timestep=cfg.scene.timestep_s
    )
    sim = Simulation(model, RIGHT_ARM)
    if not sim.has_contact:
        raise ConfigError(f"scene.file={cfg.scene.file!r} is invalid for full_stack: allowed is a scene with the contact plugin")
    sim.reset(cfg.scene.keyframe)
    hold = ArmHold(model, LEFT_ARM)
    hold.reset(sim.data)
    oracle = InverseDynamics(model, sim.qpos_adr, sim.dof_adr)

    dt = float(model.opt.timestep)
    period = float(env.period_s)
    substeps = int(round(period / dt))
    samples = int(round(part.duration_s / period))
    settle = int(round(part.settle_s / period))  # samples before the outer loop starts
    restart = int(round(part.xd_restart_s / period))
    scale = float(env.force_scale)
    S, R, G = float(cfg.admittance.S), float(cfg.admittance.R), float(cfg.admittance.G)
    A_all, B_all = discrete_sequence(env, settle + samples)
    A_e, B_e = A_all[settle:], B_all[settle:]  # what the outer loop sees from its first sample
    gain_lqr = lqr_reference_gains(A_e, B_e, S, R, G)

    def env_model(k: int) -> tuple[np.ndarray, np.ndarray]:
        return np.asarray(A_e[k]), np.asarray(B_e[k])

    outer = instantiate(cfg[outer_key], outer_key, env_model=env_model, S=S, R=R, G=G, period=period)
    outer.reset(1, int(cfg.seed))
    active = [str(name) for name in part.active_joints]
    unknown = [name for name in active if name not in RIGHT_ARM]
    if unknown or not active:
        raise ConfigError(f"experiment.full_stack.active_joints={active!r} is invalid: allowed is a non-empty subset of {list(RIGHT_ARM)}")
    cols = np.array([RIGHT_ARM.index(name) for name in active])  # active joints among the arm's
    clik = instantiate(cfg.clik, "clik", model=model, joints=active, site="right_hand")
    q0 = sim.q()
    clik.reset(q0[cols][None], hold=sim.data.qpos.copy())
    j = RIGHT_ARM.index(cfg.experiment.tracking.joint)
    inner = instantiate(cfg[inner_key], inner_key, nn_joints=[j], joints=list(RIGHT_ARM), model=model)
    inner.reset(1, int(cfg.seed))

    x_d = float(part.depth_m)
    u = np.zeros(3)  # interaction direction, set once the surface is placed
    kp = np.asarray(getattr(inner, "kp", np.zeros(7)))
    poses = PoseLog(model, part.duration_s, cfg.recorder.robot_rate_hz if cfg.recorder.enabled else 0)

    def physics_steps(p_r: np.ndarray, k: int, rec: dict[str, np.ndarray] | None) -> float:
        """One outer period of CLIK + inner loop + physics; returns the inner loop's time [s]."""
        spent = 0.0
        for sub in range(substeps):
            qa, dqa, ddqa = clik.step(p_r, dt)
            q_r, dq_r, ddq_r = q0[None].copy(), np.zeros((1, 7)), np.zeros((1, 7))
            q_r[:, cols], dq_r[:, cols], ddq_r[:, cols] = qa, dqa, ddqa
            q, dq = sim.q(), sim.dq()
            F_e = sim.contact()[0] * u  # measured force on the hand [N] (3,)
            tau_e = (sim.hand_jacobian().T @ F_e)[None]  # tau_e = J^T f_e (61)
            t0 = wallclock.perf_counter()
            tau = inner.torque(q[None], dq[None], q_r, dq_r, ddq_r, tau_e, dt)[0]
            spent += wallclock.perf_counter() - t0
            if rec is not None and sub == 0:
                dalpha = ddq_r[0] + kp * (dq_r[0] - dq)
                rec["F"][k] = oracle(sim.data.qpos, sim.data.qvel, dalpha)[j]
                est = getattr(inner, "estimate", None)
                rec["F_hat"][k] = 0.0 if est is None else est[0, j]
                rec["joint_error"][k] = q_r[0, j] - q[j]
                if hasattr(inner, "node_count"):
                    rec["nodes"][k] = inner.node_count()[0]
            if rec is not None:
                poses(k * substeps + sub, sim.data)
            ctrl = np.zeros(model.nu)
            ctrl[hold.actuator] = hold.torque(sim.data)
            sim.step(tau, ctrl)
        return spent

    # the inner loop learns to hold the arm at its start before the interaction begins; the
    # surface is then placed surface_gap_m ahead of where the hand has settled
    p_home = sim.hand_position()
    for _ in range(settle):
        physics_steps(p_home[None], 0, None)
    t_start = sim.time
    p0 = sim.hand_position()
    if part.direction == "motion":
        if len(active) != 1:
            raise ConfigError(f"experiment.full_stack.direction='motion' is invalid with {len(active)} active joints: allowed is one active joint, or direction=scene")
        motion = sim.hand_jacobian()[:, cols[0]]
        sim.place_surface("compliant_surface", p0 + part.surface_gap_m * motion / np.linalg.norm(motion), motion)
    elif part.direction != "scene":
        raise ConfigError(f"experiment.full_stack.direction={part.direction!r} is invalid: allowed is 'motion' or 'scene'")
    surface = model.site("compliant_surface").id
    p_s = sim.data.site_xpos[surface].copy()
    u = -sim.data.site_xmat[surface].reshape(3, 3)[:, 2]  # into the environment
    x0 = float(u @ (p0 - p_s))
    x_r = x0

    names = {"time": (), "x": (), "x_d": (), "x_r": (), "force": (), "force_N": (), "gain": (2,),
             "stiffness": (), "damping": (), "hand_pos": (3,), "q": (7,), "q_r": (7,),
             "joint_error": (), "F": (), "F_hat": (), "nodes": ()}  # fmt: skip
    out = {name: np.zeros((samples, *shape)) for name, shape in names.items()}
    chi_prev = f_prev = None
    spent_inner = 0.0
    for k in range(samples):
        reading = sim.contact()  # [f, delta, K, C, ddelta]
        f_norm = reading[0] / scale
        x = float(u @ (sim.hand_position() - p_s))
        chi = np.array([[x, x_d]])
        f_now = np.array([[f_norm]])
        if chi_prev is not None:
            outer.update(chi_prev, f_prev, chi, k - 1)
        iota = outer.admittance_gain(k)  # (1, 1, 2)
        f_star = float(outer.act(chi, k)[0, 0])
        if part.reference == "solve":
            i_x = float(iota[0, 0, 0])
            x_r = x + (f_norm - f_star) / i_x if abs(i_x) > part.iota_x_min else x_d
        else:
            x_r = x_r + part.integral_gain * (f_norm - f_star)
        x_r = float(np.clip(x_r, x0, part.max_depth_m))
        p_r = (p0 + (x_r - x0) * u)[None]
        rec = out
        rec["time"][k], rec["x"][k], rec["x_d"][k], rec["x_r"][k] = sim.time - t_start, x, x_d, x_r
        rec["force"][k], rec["force_N"][k], rec["gain"][k] = f_norm, reading[0], iota[0, 0]
        rec["stiffness"][k], rec["damping"][k] = reading[2], reading[3]
        q_r_now = q0.copy()
        q_r_now[cols] = clik.q_r[0]
        rec["hand_pos"][k], rec["q"][k], rec["q_r"][k] = sim.hand_position(), sim.q(), q_r_now
        spent_inner += physics_steps(p_r, k, rec)
        if abs(x) > 0.5:
            raise DivergenceError(f"hand left the workspace (x = {x:.3f} m) at t={sim.time:.3f} s")
        chi_prev, f_prev = chi, f_now
        x_d = float(part.depth_m) if restart and (k + 1) % restart == 0 else G * x_d
        if k and k % max(1, samples // 4) == 0:
            name = f"{cfg[outer_key].name}+{cfg[inner_key].name}"
            progress(f"full_stack: {name} {sim.time - t_start:.1f}/{part.duration_s:.1f} s")

    adm = admittance_block(
        out["time"], out["x"], out["x_d"], out["force"], out["gain"], S, R,
        gain_lqr=None if cfg[outer_key].name == "lqr" else gain_lqr,
        eval_start_s=float(part.eval_start_s),
    )  # fmt: skip
    adm["force_rms_N"] *= 1.0  # keys are in N in the scene: convert the normalized forces
    for key in ("force_rms_N", "force_peak_abs_N", "force_final_abs_N"):
        adm[key] = adm[key] * scale
    if hasattr(outer, "diagnostics"):
        adm["diagnostics"] = outer.diagnostics()
    diag = inner.diagnostics() if hasattr(inner, "diagnostics") else {}
    us = 1e6 * spent_inner / (samples * substeps) if cfg.experiment.record_timings else None
    trk = tracking_block(
        out["time"], out["q_r"][:, j], out["q"][:, j], out["F"], out["F_hat"], float(part.eval_start_s),
        nodes_initial=int(np.asarray(diag.get("nodes_initial", 0)).reshape(-1)[0]),
        nodes_added=int(np.asarray(diag.get("nodes_added", 0)).reshape(-1)[0]),
        nodes_pruned=int(np.asarray(diag.get("nodes_pruned", 0)).reshape(-1)[0]),
        controller_us_per_step=us if us is not None else float("nan"),
    )  # fmt: skip
    if us is None:
        trk["controller_us_per_step"] = None
    group = f"full_stack/{cfg[outer_key].name}+{cfg[inner_key].name}"
    series = {f"{group}/{name}": values for name, values in out.items()}
    series[f"{group}/gain_lqr"] = gain_lqr
    return adm, trk, series | poses.series()


def run_full_stack(cfg: DictConfig, progress: Callable[[str], None]) -> tuple[dict[str, Any], Episode]:
    """The proposed stack (outer + inner) and the baseline stack (baseline_outer + baseline_inner)."""
    adm: dict[str, Any] = {}
    trk: dict[str, Any] = {}
    episode: Episode = {}
    for outer_key, inner_key in (("baseline_outer", "baseline_inner"), ("outer", "inner")):
        a, t, series = run_stack(cfg, outer_key, inner_key, progress)
        adm[str(cfg[outer_key].name)] = a
        trk[str(cfg[inner_key].name)] = t
        episode.update(series)
    block: dict[str, Any] = {"full_stack": {"admittance": adm, "tracking": trk}}
    if cfg.experiment.name == "full_stack":
        block |= {"admittance": adm, "tracking": trk}
    return block, episode
