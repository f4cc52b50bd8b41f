"""Sec. IV-A: PRBFNN vs conventional RBFNN torque control of the Baxter right arm in MuJoCo.

Joint ``experiment.tracking.joint`` (right_s1) tracks q_d = A sin(t / T_s) from the ``zero`` pose
(the paper's x(0) = 0) while the other right-arm joints are held at their start by the same
controller (q_r constant); the left arm is held by ``ArmHold``. Control at every physics step.
Each inner controller (``baseline_inner``, then ``inner``) gets an episode of its own.
"""

from __future__ import annotations

import time as wallclock
from collections.abc import Callable
from typing import Any

import numpy as np
from omegaconf import DictConfig

from admittance_bench.assets import scene_path
from admittance_bench.config.build import instantiate
from admittance_bench.env.sim import Simulation, load_model
from admittance_bench.episode import Episode
from admittance_bench.errors import ConfigError
from admittance_bench.metrics.tracking import tracking_block
from admittance_bench.run import status
from admittance_bench.run.arm import LEFT_ARM, RIGHT_ARM, ArmHold, InverseDynamics, PoseLog


def desired(t: float, amplitude: float, time_scale: float) -> tuple[float, float, float]:
    """q_d, q̇_d, q̈_d of q_d = A sin(t / T_s) [rad, rad/s, rad/s²]."""
    w = 1.0 / time_scale
    return (
        amplitude * np.sin(w * t),
        amplitude * w * np.cos(w * t),
        -amplitude * w * w * np.sin(w * t),
    )


def _diag_int(diag: dict[str, Any], key: str) -> int:
    return int(np.asarray(diag.get(key, 0)).reshape(-1)[0])


def run_episode(
    cfg: DictConfig, key: str, progress: Callable[[str], None]
) -> tuple[dict[str, Any], Episode]:
    part = cfg.experiment.tracking
    if part.joint not in RIGHT_ARM:
        raise ConfigError(
            f"experiment.tracking.joint={part.joint!r} is invalid: "
            f"allowed is one of {list(RIGHT_ARM)}"
        )
    model = load_model(scene_path(part.scene), timestep=cfg.scene.timestep_s)
    sim = Simulation(model, RIGHT_ARM)
    sim.qvel_limit = float(cfg.scene.max_joint_speed_rad_s)  # divergence beyond it
    sim.reset(part.keyframe)
    hold = ArmHold(model, LEFT_ARM)
    hold.reset(sim.data)
    oracle = InverseDynamics(model, sim.qpos_adr, sim.dof_adr)
    j = RIGHT_ARM.index(part.joint)
    node = cfg[key]
    ctrl = instantiate(node, key, nn_joints=[j], joints=list(RIGHT_ARM), model=model)
    ctrl.reset(1, int(cfg.seed))

    dt = float(model.opt.timestep)
    steps = int(round(part.duration_s / dt))
    q_hold = sim.q()
    n_w = int(part.weights_logged)
    out = {
        name: np.zeros(shape)
        for name, shape in {
            "time": (steps,), "q": (steps, 7), "q_d": (steps, 7), "joint_error": (steps,),
            "F": (steps,), "F_hat": (steps,), "nodes": (steps,), "weights": (steps, n_w),
        }.items()
    }  # fmt: skip
    kp = np.asarray(getattr(ctrl, "kp", np.zeros(7)))
    tau_e = np.zeros((1, 7))
    poses = PoseLog(
        model, part.duration_s, cfg.recorder.robot_rate_hz if cfg.recorder.enabled else 0
    )
    spent = 0.0
    report_every = max(1, min(steps // 4, int(round(5.0 / dt))))  # a line per 5 s at least
    group = f"tracking/{node.name}"
    i = 0
    try:
        for i in range(steps):
            t = sim.time
            q, dq = sim.q(), sim.dq()
            q_r, dq_r, ddq_r = q_hold.copy(), np.zeros(7), np.zeros(7)
            q_r[j], dq_r[j], ddq_r[j] = desired(t, part.amplitude_rad, part.time_scale_s)
            t0 = wallclock.perf_counter()
            tau = ctrl.torque(q[None], dq[None], q_r[None], dq_r[None], ddq_r[None], tau_e, dt)[0]
            spent += wallclock.perf_counter() - t0
            dalpha = ddq_r + kp * (dq_r - dq)
            F = oracle(sim.data.qpos, sim.data.qvel, dalpha)
            out["time"][i], out["q"][i], out["q_d"][i] = t, q, q_r
            out["joint_error"][i] = q_r[j] - q[j]
            out["F"][i] = F[j]
            estimate = getattr(ctrl, "estimate", None)
            out["F_hat"][i] = np.nan if estimate is None else estimate[0, j]
            if hasattr(ctrl, "node_count"):
                out["nodes"][i] = ctrl.node_count()[0]
            weights = getattr(ctrl, "weights", None)
            if weights is not None:
                w = weights[0, :, j]
                out["weights"][i, : min(n_w, w.size)] = w[:n_w]
            poses(i, sim.data)
            ctrl_full = np.zeros(model.nu)
            ctrl_full[hold.actuator] = hold.torque(sim.data)
            sim.step(tau, ctrl_full)
            if (i + 1) % report_every == 0:
                progress(f"tracking: {node.name} {sim.time:.1f}/{part.duration_s:.1f} s")
    except BaseException as err:  # diverged or interrupted at step i: keep rows 0 .. i-1
        t_stop = (i + 1) * dt  # the step's end (MuJoCo resets data.time on a bad QACC)
        status.attach(err, status.rows(out, i, group) | poses.series(), i, t_stop, group)
        raise
    diag = ctrl.diagnostics() if hasattr(ctrl, "diagnostics") else {}
    us = 1e6 * spent / steps if cfg.experiment.record_timings else float("nan")
    F_hat = out["F_hat"] if np.isfinite(out["F_hat"]).all() else np.zeros(steps)
    block = tracking_block(
        out["time"], out["q_d"][:, j], out["q"][:, j], out["F"], F_hat, float(part.eval_start_s),
        nodes_initial=_diag_int(diag, "nodes_initial"), nodes_added=_diag_int(diag, "nodes_added"),
        nodes_pruned=_diag_int(diag, "nodes_pruned"), controller_us_per_step=us,
    )  # fmt: skip
    if not cfg.experiment.record_timings:
        block["controller_us_per_step"] = None
    return block, {f"{group}/{name}": values for name, values in out.items()} | poses.series()


def run_tracking(
    cfg: DictConfig, progress: Callable[[str], None]
) -> tuple[dict[str, Any], Episode]:
    block: dict[str, Any] = {}
    episode: Episode = {}
    for key in ("baseline_inner", "inner"):
        try:
            metrics, series = run_episode(cfg, key, progress)
        except BaseException as err:  # keep the episodes that finished
            status.attach(err, episode, None, None, metrics={"tracking": block} if block else None)
            raise
        block[str(cfg[key].name)] = metrics
        episode.update(series)
    return {"tracking": block}, episode
