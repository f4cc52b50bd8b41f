"""Fig. 1 in MuJoCo: contact plugin, outer admittance loop, CLIK, inner NN torque loop.

The contact plugin is the environment (``env`` config, forces in N). After ``settle_s`` in which
the inner loop holds the start pose (and learns gravity there), the surface is placed
``surface_gap_m`` ahead of the hand along u (the hand's motion direction for the active joint;
gap 0: x(0) = 0 as in the paper). At every outer sample k (period ``env.period_s``) the outer
controller reads the measured force and the penetration x_k = u · (p_hand − p_s) and forms
chi_k = [x_k; x_d,k]. It works in scaled units, chi / ell and f / (force_scale ell) with
ell = ``length_scale_m`` (x_d(0) = depth_m = ell is 1, as in the model-level experiment; the LQR
gain is invariant to the scaling); only the LQR baseline reads the environment's true (A_e, B_e).
It learns from (chi_{k−1}, f_{k−1}) → chi_k only while the hand pushes at both samples (f < 0,
``learn_in_contact_only``): the linear model (4) does not hold out of contact or clamped; nor
across a restart of x_d, where x_d(k) = G x_d(k−1) (54) does not hold.

The admittance model (58), f* = iota chi (+ the controller's exploration), bounded to
abs(f*) <= ``force_limit_N`` (a learned gain far off the LQR's must not demand a large force; the
critic learns from the measured force, so the bound does not bias its data), gives the modified
reference x_r (``reference``):

- ``integral`` (default): x_r(k+1) = x_r(k) + k_f (f_e(k) − f*(k)), f* = act(chi_k), k_f =
  ``integral_gain`` [m per normalized force unit and sample], i.e. a damper admittance
  D_a ẋ_r = f_e − f* with D_a = force_scale T / k_f (k_f = 0.01: 1000 N s/m). Its fixed point is
  f_e = iota chi, (58) with x = x (eq. (6)). With perfect tracking the loop gain is
  (K + iota_x + C s) / (D_a s): stable for any D_a > 0, and through a lagging position loop
  as long as D_a is well above the environment damping C (15–315 N s/m) times the position
  loop's resonance peak. The paper's gains leave s1 lightly damped (ζ ≈ 0.15 at 7 rad/s with the
  true gravity, ``inner=pd``; the NN loops ring likewise), which caps k_f near 0.01–0.02.
- ``solve``: f_e = iota_x x_r + iota_d x_d solved for x_r with the measured f_e (the reading of
  the reproduction notes), x_r = x + (f_e − f*)/iota_x, optionally through a first-order filter
  (``reference_lowpass_s``). Unfiltered it is an algebraic loop x_r = −((K + C s)/iota_x) x + …
  whose gain is ≥ K/iota_x ≈ 2.6–8 at every frequency: exact with zero lag, unstable through any
  real position loop (measured: the hand bangs between the clip limits). Filtered it is an
  integral reading with k_f = α/iota_x plus a pull of x_r toward x.

x_r is kept within [min(x_r(0), min_depth_m), max_depth_m] (safety; retracting behind the surface
lets the integral undo the inner loop's steady offset, which otherwise presses the hand in by a
few N; out of contact f* = iota chi brings it back to the surface) and optionally rate limited
(``rate_limit_m_s``). ``PositionLoop`` smooths it at the physics rate (``smoothing_rad_s``), CLIK
turns p_r = p_home + (x_r − x_r(0)) u into q_r, and the inner loop produces the torques with
tau_e = Jᵀ F_e from the measured contact force. With ``hold_others`` (default) the right arm's
inactive joints are fixed by PD + true bias (the paper: "joint s1 tested, others fixed"): held by
the inner loop instead, whose adaptive term sees only s1's Z, s0 and e0 ring and diverge at the
home pose once the adaptation gain grows (PRBFNN's added nodes, or RBFNN with Γ = 2; measured).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from omegaconf import DictConfig

from admittance_bench.assets import scene_path
from admittance_bench.config.build import instantiate
from admittance_bench.env.presets import discrete_sequence, plugin_config
from admittance_bench.env.sim import Simulation, load_model
from admittance_bench.episode import Episode
from admittance_bench.errors import ConfigError, DivergenceError
from admittance_bench.metrics.admittance import admittance_block
from admittance_bench.metrics.tracking import tracking_block
from admittance_bench.run import status
from admittance_bench.run.admittance import lqr_reference_gains
from admittance_bench.run.arm import RIGHT_ARM, PoseLog
from admittance_bench.run.stack_plant import PositionLoop

REFERENCES = ("solve", "integral")


def run_stack(
    cfg: DictConfig, outer_key: str, inner_key: str, progress: Callable[[str], None],
    stop: status.Stop | None = None,
) -> tuple[dict[str, Any], dict[str, Any], Episode]:  # fmt: skip
    """One full-stack episode; returns (admittance block, tracking block, series).

    ``stop.partial`` is set to what the episode has recorded, for a run that stops inside it.
    """
    part = cfg.experiment.full_stack
    if part.reference not in REFERENCES:
        raise ConfigError(
            f"experiment.full_stack.reference={part.reference!r} is invalid: "
            f"allowed is one of {list(REFERENCES)}"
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
    env = cfg.env
    model = load_model(
        scene_path(cfg.scene.file), plugin_config=plugin_config(env), timestep=cfg.scene.timestep_s
    )
    sim = Simulation(model, RIGHT_ARM)
    sim.qvel_limit = float(cfg.scene.max_joint_speed_rad_s)  # divergence beyond it
    if not sim.has_contact:
        raise ConfigError(
            f"scene.file={cfg.scene.file!r} is invalid for full_stack: "
            "allowed is a scene with the contact plugin"
        )
    sim.reset(cfg.scene.keyframe)

    dt = float(model.opt.timestep)
    period = float(env.period_s)
    substeps = int(round(period / dt))
    samples = int(round(part.duration_s / period))
    settle = int(round(part.settle_s / period))  # samples before the outer loop starts
    restart = int(round(part.xd_restart_s / period))
    scale = float(env.force_scale)
    ell = float(part.length_scale_m)  # the outer loop sees x / ell and f / (force_scale ell)
    S, R, G = float(cfg.admittance.S), float(cfg.admittance.R), float(cfg.admittance.G)
    A_all, B_all = discrete_sequence(env, settle + samples)
    A_e, B_e = A_all[settle:], B_all[settle:]  # what the outer loop sees from its first sample
    gain_lqr = lqr_reference_gains(A_e, B_e, S, R, G)

    def env_model(k: int) -> tuple[np.ndarray, np.ndarray]:
        return np.asarray(A_e[k]), np.asarray(B_e[k])

    outer = instantiate(
        cfg[outer_key], outer_key, env_model=env_model, S=S, R=R, G=G, period=period
    )
    outer.reset(1, int(cfg.seed))
    active = [str(name) for name in part.active_joints]
    unknown = [name for name in active if name not in RIGHT_ARM]
    if unknown or not active:
        raise ConfigError(
            f"experiment.full_stack.active_joints={active!r} is invalid: "
            f"allowed is a non-empty subset of {list(RIGHT_ARM)}"
        )
    cols = np.array([RIGHT_ARM.index(name) for name in active])  # active joints among the arm's
    clik = instantiate(cfg.clik, "clik", model=model, joints=active, site="right_hand")
    clik.reset(sim.q()[cols][None], hold=sim.data.qpos.copy())
    j = RIGHT_ARM.index(cfg.experiment.tracking.joint)
    inner = instantiate(
        cfg[inner_key], inner_key, nn_joints=[j], joints=list(RIGHT_ARM), model=model
    )
    inner.reset(1, int(cfg.seed))
    loop = PositionLoop(
        sim, clik, inner, cols, j, float(part.smoothing_rad_s), bool(part.hold_others)
    )
    loop.substeps = substeps
    poses = PoseLog(
        model, part.duration_s, cfg.recorder.robot_rate_hz if cfg.recorder.enabled else 0
    )

    # the inner loop learns to hold the arm at its start before the interaction begins; the
    # surface is then placed surface_gap_m ahead of where the hand has settled
    p_home = sim.hand_position()
    group = f"full_stack/{cfg[outer_key].name}+{cfg[inner_key].name}"
    if stop is not None:  # stopped while settling: nothing of the interaction recorded yet
        stop.partial = lambda: ({}, None, None, f"{group} (settling)")
    for _ in range(settle):
        loop.advance(0.0)
    t_start = sim.time
    p0 = sim.hand_position()
    if part.direction == "motion":
        if len(active) != 1:
            raise ConfigError(
                f"experiment.full_stack.direction='motion' is invalid with {len(active)} "
                "active joints: allowed is one active joint, or direction=scene"
            )
        motion = sim.hand_jacobian()[:, cols[0]]
        sim.place_surface(
            "compliant_surface", p0 + part.surface_gap_m * motion / np.linalg.norm(motion), motion
        )
    elif part.direction != "scene":
        raise ConfigError(
            f"experiment.full_stack.direction={part.direction!r} is invalid: "
            "allowed is 'motion' or 'scene'"
        )
    surface = model.site("compliant_surface").id
    p_s = sim.data.site_xpos[surface].copy()
    u = -sim.data.site_xmat[surface].reshape(3, 3)[:, 2]  # into the environment
    x_home = float(u @ (p_home - p_s))  # the reference CLIK holds: x_r starts there, no jump
    loop.aim(u, p_home, x_home)
    loop.poses = poses
    loop.spent = 0.0  # time the inner loop takes during the episode only
    x_r = x_home
    x_lo = min(x_home, float(part.min_depth_m))  # x_r may retract behind the surface
    x_d = float(part.depth_m)
    step_max = float(part.rate_limit_m_s) * period if part.rate_limit_m_s > 0 else np.inf
    lowpass = period / (period + float(part.reference_lowpass_s))  # first-order filter of x_r

    names = {"time": (), "x": (), "x_d": (), "x_r": (), "x_f": (), "force": (), "force_N": (),
             "gain": (2,), "stiffness": (), "damping": (), "hand_pos": (3,), "q": (7,), "q_r": (7,),
             "joint_error": (), "F": (), "F_hat": (), "nodes": ()}  # fmt: skip
    out = {name: np.zeros((samples, *shape)) for name, shape in names.items()}
    chi_prev: np.ndarray | None = None
    f_prev = np.zeros((1, 1))
    touched = False
    k = 0
    if stop is not None:  # a stop in sample k keeps rows 0 .. k-1 (k is the loop's, read live)
        stop.partial = lambda: (
            status.rows(out, k, group) | poses.series(), k, (k + 1) * period, group,
        )  # fmt: skip
    for k in range(samples):
        reading = sim.contact()  # [f, delta, K, C, ddelta]
        f_norm = reading[0] / scale
        x = float(u @ (sim.hand_position() - p_s))
        chi = np.array([[x, x_d]])
        f_now = np.array([[f_norm]])
        touching = reading[0] < 0.0  # pushing, unclamped: (4) holds
        restarted = bool(restart) and k % restart == 0  # x_d jumped: not x_d(k) = G x_d(k-1)
        in_model = touching and touched or not part.learn_in_contact_only
        if chi_prev is not None and in_model and not restarted:
            outer.update(chi_prev / ell, f_prev / ell, chi / ell, k - 1)
        iota = outer.admittance_gain(k)  # (1, 1, 2)
        f_star = ell * float(outer.act(chi / ell, k)[0, 0])  # the admittance model (58) + e
        f_star = float(np.clip(f_star, -part.force_limit_N / scale, part.force_limit_N / scale))
        if part.reference == "solve":
            i_x = float(iota[0, 0, 0])
            target = x + (f_norm - f_star) / i_x if abs(i_x) > part.iota_x_min else x_d
            target = x_r + lowpass * (target - x_r)
        else:
            target = x_r + part.integral_gain * (f_norm - f_star)
        x_r = float(
            np.clip(x_r + np.clip(target - x_r, -step_max, step_max), x_lo, part.max_depth_m)
        )
        rec = out
        rec["time"][k], rec["x"][k], rec["x_d"][k], rec["x_r"][k] = sim.time - t_start, x, x_d, x_r
        rec["force"][k], rec["force_N"][k], rec["gain"][k] = f_norm, reading[0], iota[0, 0]
        rec["stiffness"][k], rec["damping"][k] = reading[2], reading[3]
        rec["hand_pos"][k], rec["q"][k] = sim.hand_position(), sim.q()
        loop.advance(x_r, rec, k)
        if abs(x) > 0.5:
            raise DivergenceError(f"hand left the workspace (x = {x:.3f} m) at t={sim.time:.3f} s")
        chi_prev, f_prev, touched = chi, f_now, touching
        x_d = float(part.depth_m) if restart and (k + 1) % restart == 0 else G * x_d
        if k and k % max(1, samples // 4) == 0:
            name = f"{cfg[outer_key].name}+{cfg[inner_key].name}"
            progress(f"full_stack: {name} {sim.time - t_start:.1f}/{part.duration_s:.1f} s")
    spent_inner = loop.spent

    adm = admittance_block(
        out["time"], out["x"], out["x_d"], out["force"], out["gain"], S, R,
        gain_lqr=None if cfg[outer_key].name == "lqr" else gain_lqr,
        eval_start_s=float(part.eval_start_s),
    )  # fmt: skip
    for key in ("force_rms_N", "force_peak_abs_N", "force_final_abs_N"):
        adm[key] = adm[key] * scale
    if hasattr(outer, "diagnostics"):
        adm["diagnostics"] = outer.diagnostics()
    diag = inner.diagnostics() if hasattr(inner, "diagnostics") else {}
    us = 1e6 * spent_inner / (samples * substeps) if cfg.experiment.record_timings else None
    trk = tracking_block(
        out["time"], out["q_r"][:, j], out["q"][:, j], out["F"], out["F_hat"],
        float(part.eval_start_s),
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


def run_full_stack(
    cfg: DictConfig, progress: Callable[[str], None]
) -> tuple[dict[str, Any], Episode]:
    """The proposed stack (outer + inner) and the baseline (baseline_outer + baseline_inner)."""
    adm: dict[str, Any] = {}
    trk: dict[str, Any] = {}
    episode: Episode = {}
    for outer_key, inner_key in (("baseline_outer", "baseline_inner"), ("outer", "inner")):
        stop = status.Stop()
        try:
            a, t, series = run_stack(cfg, outer_key, inner_key, progress, stop)
        except BaseException as err:  # diverged, interrupted, a bug: keep what was recorded
            done = {"full_stack": {"admittance": adm, "tracking": trk}}
            if cfg.experiment.name == "full_stack":
                done |= {"admittance": adm, "tracking": trk}
            stop.attach(err, episode, done)
            raise
        adm[str(cfg[outer_key].name)] = a
        trk[str(cfg[inner_key].name)] = t
        episode.update(series)
    block: dict[str, Any] = {"full_stack": {"admittance": adm, "tracking": trk}}
    if cfg.experiment.name == "full_stack":
        block |= {"admittance": adm, "tracking": trk}
    return block, episode
