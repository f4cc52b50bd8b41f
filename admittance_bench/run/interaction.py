"""The seven-joint interaction tasks over B runs: ``press3d`` and ``wipe``.

``press3d(cfgs, progress, nthread)`` and ``wipe(...)`` run, for every run of ``cfgs`` (configs
that may share a model), the baseline stack (``baseline_outer`` + ``baseline_inner``) and then
the proposed one (``outer`` + ``inner``), each as one pass of the contact loop
(``run.contact_loop``) over the runs' rows (one row per run; B = 1 an MjData, B > 1 a
``mujoco.batch``), as ``run.full_stack`` does.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from omegaconf import DictConfig

from admittance_bench.config.build import instantiate
from admittance_bench.config.experiment import start_keyframe
from admittance_bench.metrics.admittance import admittance_block
from admittance_bench.metrics.layout import named, named_stack
from admittance_bench.robot import RIGHT_ARM
from admittance_bench.run.contact_loop import COMMON_SERIES, ContactLoop, ContactTask, both_stacks
from admittance_bench.run.interaction_metrics import seven_joint_tracking, task_block
from admittance_bench.run.outcome import Stopped
from admittance_bench.run.rows import diag_int, row_of, serving
from admittance_bench.run.surface_task import path_offset, surface_normal, tangents

__all__ = ["SERIES", "interaction", "press3d", "start_keyframe", "task_pass", "wipe"]

SERIES = {"time": (), "x": (), "x_d": (), "x_r": (), "x_f": (), "force": (), "force_N": (),
          "force_target_N": (), "gain": (2,), "stiffness": (), "damping": (), "hand_pos": (3,),
          "path_ref": (3,), "surface_pos": (3,), "surface_normal": (3,), "force_vec_N": (3,),
          "friction_vec_N": (3,), "force_measured_N": (), "force_measured_vec_N": (3,),
          "orientation_error_rad": (), "q": (7,), "q_r": (7,),
          "joint_error": (7,), "F": (7,), "F_hat": (7,), "nodes": ()}  # fmt: skip
assert set(COMMON_SERIES) <= set(SERIES)
StackResult = tuple[dict[str, Any], dict[str, Any], dict[str, Any], dict[str, Any]]
Outcome = Any
KINDS = ("admittance", "tracking", "task")


class SurfaceTask(ContactTask):
    """All seven joints press the configured surface, along the configured path.

    One pass, on ``experiment.<task>.scene`` from its keyframe (``auto``: ``table`` for the table,
    ``home`` for the wall): the inner loop holds the start pose for ``settle_s``; the surface is
    then placed ``gap_m`` ahead of the start pose (the pose CLIK holds, not the hand, which may have
    sagged into it) along u = −n, n the configured outward normal (``surface``, ``tilt_deg``:
    ``run.surface_task``). The outer loop is full_stack's (``run.admittance_step.AdmittanceStep``):
    at every sample the outer controller reads the force and the penetration x_k = u · (p_hand −
    p_s), learns from (chi_{k−1}, f_{k−1}) → chi_k in scaled units on the rows of its mask, gives f*
    = iota chi bounded to ``force_limit_N``, and x_r follows (``reference``), bounded and rate
    limited. Per physics step x_r is smoothed, and CLIK (all seven joints, position and orientation
    with ``clik.orientation``) tracks the pose p_r = p_home + (x_f − x_r(0)) u + path(t), the start
    orientation held, with the velocity feedforward of both for ``clik=dls``; the inner loop gives
    all seven torques with tau_e = Jᵀ f_e. f_e is the force on the hand (the normal force and the
    plugin's friction) as the ``sensor`` measures it, once per physics step; the series and metrics
    keep the true force (``force_N``, ``force_vec_N``, ``friction_vec_N``). The networks of
    ``inner=rbfnn`` and ``prbfnn`` are those of ``experiment.<task>.networks`` (it replaces
    ``inner.networks`` on the task: ``per_joint``, one network per joint of ``nn_joints``, by
    default). The path (``wipe``) is tangential: ``line`` or ``circle`` at ``path_speed_m_s``, from
    ``path_start_s`` after the contact phase starts.

    Rows are independent (one controller instance per group of equal configs), so each row computes
    what its run computes alone, to the bit. A row that diverges (``Physics``, or the hand beyond
    ``workspace_m`` from its start) is masked and reported with what it recorded until then.
    """

    series = SERIES
    tracked = slice(None)
    kinds = KINDS
    friction = True

    def __init__(self, task: str, cfg: DictConfig):
        self.name, self.part = task, cfg.experiment[task]
        self.oriented = bool(cfg.clik.orientation)
        self.normal = surface_normal(str(self.part.surface), float(self.part.tilt_deg))  # out
        self.t1, self.t2 = tangents(self.normal)
        self.path_t0 = np.inf  # the path's time origin [s from the contact phase's start]

    def scene(self, cfg: DictConfig) -> tuple[str, str, str]:
        return str(self.part.scene), start_keyframe(self.part), f"experiment.{self.name}.scene"

    def inner(self, node: DictConfig, key: str, model: Any) -> Any:
        nn_joints = [RIGHT_ARM.index(str(name)) for name in self.part.nn_joints]
        return instantiate(
            node, key, nn_joints=nn_joints, joints=list(RIGHT_ARM), model=model,
            networks=str(self.part.networks),
        )  # fmt: skip

    def begin(self, loop: ContactLoop) -> None:
        """The pose CLIK holds (not the hand, which may sag into the surface), u = −n."""
        clik, a = loop.clik, loop.a
        a.u[:] = -self.normal
        p_home, quat_home = clik.forward_kinematics(clik.q_r)  # (B, 3), (B, 4)
        a.p0[:], a.quat[:] = p_home, quat_home
        self.rot_home = clik.chain.solve(clik.hold, clik.q_r)[1].copy()  # (B, 3, 3)
        self.surface = loop.model.site("compliant_surface").id
        self.dt, self.substeps = loop.dt, loop.substeps

    def place(self, loop: ContactLoop) -> np.ndarray:
        """The surface ``gap_m`` ahead of the pose held along u."""
        sim, a = loop.sim, loop.a
        live = np.flatnonzero(sim.alive)
        points = a.p0 + float(self.part.gap_m) * a.u
        sim.place_surface(live, "compliant_surface", points[live], a.u[live])
        a.p_s[:] = sim.site_xpos[:, self.surface]
        self.path_t0 = float(self.part.path_start_s)
        return np.matmul((a.p0 - a.p_s)[:, None, :], a.u[:, :, None])[:, 0, 0]

    def path(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        part, n = self.part, self.substeps
        offset, rate = np.zeros((n, 3)), np.zeros((n, 3))
        for sub in range(n):
            offset[sub], rate[sub] = path_offset(
                str(part.path), (k * n + sub) * self.dt - self.path_t0,
                float(part.path_speed_m_s), float(part.path_size_m), float(part.path_ramp_s),
                self.t1, self.t2,
            )  # fmt: skip
        return offset, rate

    def sample(self, loop: ContactLoop, k: int, hand: np.ndarray) -> None:
        out, sim = loop.out, loop.sim
        out["force_target_N"][:, k] = loop.outer_step.f_clip * loop.scale
        out["surface_pos"][:, k] = sim.site_xpos[:, self.surface]
        out["surface_normal"][:, k] = -loop.a.u
        out["orientation_error_rad"][:, k] = _angle(sim.site_xmat[:, sim.site], self.rot_home)

    def first_step(self, loop: ContactLoop, k: int) -> None:
        out, a = loop.out, loop.a
        out["path_ref"][:, k] = a.p0 + a.offset[0] if a.offset is not None else a.p0
        out["force_vec_N"][:, k], out["friction_vec_N"][:, k] = a.F_n, a.F_t
        out["force_measured_vec_N"][:, k] = a.F_e

    def checked(self, loop: ContactLoop, hand: np.ndarray) -> None:
        """A hand farther than ``workspace_m`` from the pose held left the workspace."""
        sim = loop.sim
        far = sim.alive & (np.linalg.norm(hand - loop.a.p0, axis=1) > self.part.workspace_m)
        for b in np.flatnonzero(far).tolist():
            sim.kill(b, f"hand left the workspace at t={float(sim.time[b]):.3f} s")

    def result(self, loop: ContactLoop, b: int, rows: dict[str, np.ndarray]) -> StackResult:
        eval_start = float(self.part.eval_start_s)
        lqr = loop.cfgs[b][loop.outer_key].name == "lqr"
        adm = admittance_block(
            rows["time"], rows["x"], rows["x_d"], rows["force"], rows["gain"], loop.S, loop.R,
            gain_lqr=None if lqr else loop.gain_lqr, eval_start_s=eval_start,
        )  # fmt: skip
        for key in ("force_rms_N", "force_peak_abs_N", "force_final_abs_N"):
            adm[key] = adm[key] * loop.scale
        go, i = serving(loop.outers, b)
        adm["diagnostics"] = row_of(go.ctrl.diagnostics(), i, go.rows.size)
        gi, i = serving(loop.inners, b)
        diag = row_of(gi.ctrl.diagnostics(), i, gi.rows.size)
        trk = seven_joint_tracking(
            rows["time"], rows["q_r"], rows["q"], rows["F"], rows["F_hat"], eval_start,
            diag_int(diag, "nodes_initial"), diag_int(diag, "nodes_added"),
            diag_int(diag, "nodes_pruned"), loop.spent_us(b),
        )  # fmt: skip
        trk["physics_path"] = loop.physics_path()  # "compiled" or "python" (run.contact_step)
        job = task_block(rows, eval_start)
        return adm, trk, job, loop.series_of(b, rows) | loop.poses_of(b)


def _angle(xmat: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """The rotation angle [rad] (B,) between site orientations xmat (B, 9) and rot (B, 3, 3)."""
    rel = np.einsum("bij,bik->bjk", rot, xmat.reshape(-1, 3, 3))
    cos = (np.trace(rel, axis1=1, axis2=2) - 1.0) / 2.0
    return np.arccos(np.clip(cos, -1.0, 1.0))


def task_pass(
    task: str, cfgs: Sequence[DictConfig], outer_key: str, inner_key: str,
    progress: Callable[[str], None], nthread: int = 1,
) -> list[StackResult | Stopped]:  # fmt: skip
    """One stack of ``task`` for every run r, one row each: per run (admittance block, tracking
    block, task block, series), or how it stopped (``Stopped``)."""
    loop = ContactLoop(SurfaceTask(task, cfgs[0]), cfgs, outer_key, inner_key, progress, nthread)
    return loop.run()


def _named(kind: str, outer: str, inner: str, block: dict[str, Any]) -> dict[str, Any]:
    if kind == "task":
        return named_stack(outer, inner, block)
    return named(outer if kind == "admittance" else inner, block)


def interaction(
    task: str, cfgs: Sequence[DictConfig], progress: Callable[[str], None], nthread: int = 1
) -> list[Outcome]:
    """Both stacks of ``task`` for every run: per run ({task: ...} metrics block, episode), or
    how it stopped (``Stopped``), with the finished stack's blocks and series."""

    def one_pass(rows: Sequence[DictConfig], outer_key: str, inner_key: str) -> list[Any]:
        return task_pass(task, rows, outer_key, inner_key, progress, nthread)

    return both_stacks(task, cfgs, KINDS, one_pass, _named)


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
