"""Fig. 1 in MuJoCo over B runs: contact plugin, outer admittance loop, CLIK, inner torque loop.

``full_stack(cfgs, progress, nthread)`` runs, for every run of ``cfgs`` (configs that may share a
model, ``run.groups``), the baseline stack (``baseline_outer`` + ``baseline_inner``) and then the
proposed one (``outer`` + ``inner``), each as one pass of the contact loop (``run.contact_loop``)
over the runs' rows (one row per run; B = 1 is a single run on an MjData, B > 1 a
``mujoco.batch``). A run whose baseline diverged does not run the proposed stack.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from omegaconf import DictConfig

from admittance_bench.config.build import instantiate
from admittance_bench.control.admittance import greedy_rollout, modified_reference
from admittance_bench.metrics.admittance import admittance_block, quadratic_cost, safeguard_metrics
from admittance_bench.metrics.layout import named
from admittance_bench.metrics.tracking import tracking_block
from admittance_bench.robot import RIGHT_ARM
from admittance_bench.run.admittance import frozen_dare_gains
from admittance_bench.run.bounds import derive, replay_crosses
from admittance_bench.run.contact_loop import (
    COMMON_SERIES,
    STACKS,
    ContactLoop,
    ContactTask,
    both_stacks,
)
from admittance_bench.run.contact_step import Smoother
from admittance_bench.run.outcome import Stopped
from admittance_bench.run.rows import diag_int, row_of, serving

__all__ = ["SERIES", "STACKS", "Smoother", "full_stack", "stack_pass"]

SERIES = {"time": (), "x": (), "x_d": (), "x_r": (), "x_f": (), "force": (), "force_N": (),
          "gain": (2,), "stiffness": (), "damping": (), "hand_pos": (3,), "q": (7,), "q_r": (7,),
          "joint_error": (), "F": (), "F_hat": (), "nodes": (),
          "force_measured_N": ()}  # fmt: skip
assert set(COMMON_SERIES) <= set(SERIES)
StackResult = tuple[dict[str, Any], dict[str, Any], dict[str, Any]]
Outcome = Any  # a part's result for one run, or the Stopped of how it stopped

FORCE_KEYS = ("force_rms_N", "force_peak_abs_N", "force_final_abs_N")  # normalized -> N


class FullStackTask(ContactTask):
    """Fig. 1: joint ``tracking.joint`` tracked, the surface across the hand's motion.

    One pass (one outer period ``env.period_s`` per sample k, ``substeps`` physics steps per
    period): the inner loop first holds the start pose for ``settle_s`` (and learns gravity there);
    the surface is then placed ``surface_gap_m`` ahead of the hand along u (direction ``motion``:
    the hand's motion for the active joint). At every sample the outer loop
    (``run.admittance_step.AdmittanceStep``: learning on its mask, f* = iota chi + exploration, the
    modified reference x_r) reads the penetration x_k = u · (p_hand − p_s) and the measured force.
    Per physics step a critically damped filter (``smoothing_rad_s``) smooths x_r, CLIK turns p_r =
    p_home + (x_r − x_r(0)) u into q_r, the inner loop gives the torques with tau_e = Jᵀ f_e, and
    with ``hold_others`` the right arm's inactive joints are held by PD + true bias (``ArmHold``)
    instead.

    Rows are independent: every controller is vectorized over its rows (one instance per group of
    equal configs), so each row computes what its run computes alone, to the bit. A row that
    diverges (``Physics``, or the hand beyond 0.5 m) is masked and reported with what it recorded
    until then.
    """

    name = "full_stack"
    series = SERIES

    def __init__(self, cfg: DictConfig):
        self.part = cfg.experiment.full_stack
        self.tracked = RIGHT_ARM.index(cfg.experiment.tracking.joint)
        self.friction = bool(cfg.env.get("friction_viscous", 0.0) or
                             cfg.env.get("friction_coulomb", 0.0))  # fmt: skip
        self.active = [str(name) for name in self.part.active_joints]
        self._gain_dare: np.ndarray | None = None

    def scene(self, cfg: DictConfig) -> tuple[str, str, str]:
        return str(cfg.scene.file), str(cfg.scene.keyframe), "scene.file"

    def clik_joints(self) -> list[str]:
        return self.active

    def inner(self, node: DictConfig, key: str, model: Any) -> Any:
        return instantiate(node, key, nn_joints=[self.tracked], joints=list(RIGHT_ARM),
                           model=model)  # fmt: skip

    def place(self, loop: ContactLoop) -> np.ndarray:
        """The surface ``surface_gap_m`` ahead of the hand along its motion (``motion``) or the
        scene's; u into the environment."""
        sim, a, n = loop.sim, loop.a, loop.n
        p_home = a.p0  # the hand where the loop started
        surface = loop.model.site("compliant_surface").id
        if self.part.direction == "motion":
            motion = sim.hand_jacobian()[:, :, loop.cols[0]]  # (B, 3)
            norm = np.array([np.linalg.norm(m) for m in motion])
            points = sim.hand_position() + self.part.surface_gap_m * motion / norm[:, None]
            live = np.flatnonzero(sim.alive)
            sim.place_surface(live, "compliant_surface", points[live], motion[live])
        a.p_s[:] = sim.site_xpos[:, surface]
        a.u[:] = -sim.site_xmat[:, surface].reshape(n, 3, 3)[:, :, 2]  # into the environment
        return np.matmul((p_home - a.p_s)[:, None, :], a.u[:, :, None])[:, 0, 0]

    def restart_depths(self, loop: ContactLoop) -> np.ndarray:
        """depth_m, or depth_m |z| from each run's own stream (``xd_restart``)."""
        depth = float(self.part.depth_m)
        if self.part.xd_restart == "fixed":
            return np.full(loop.n, depth)
        return loop.restart_draws(depth)

    def _dare(self, loop: ContactLoop) -> np.ndarray:
        """The frozen-environment DARE gains along the sequence (once per pass)."""
        if self._gain_dare is None:
            self._gain_dare = frozen_dare_gains(loop.A_e, loop.B_e, loop.S, loop.R, loop.G)
        return self._gain_dare

    def result(self, loop: ContactLoop, b: int, rows: dict[str, np.ndarray]) -> StackResult:
        cfg = loop.cfgs[b]
        learner = cfg[loop.outer_key].name != "lqr"
        adm, replays = self._admittance(loop, b, rows, learner)
        gi, i = serving(loop.inners, b)
        diag = row_of(gi.ctrl.diagnostics(), i, gi.rows.size)
        us = loop.spent_us(b)
        j = self.tracked
        trk = tracking_block(
            rows["time"], rows["q_r"][:, j], rows["q"][:, j], rows["F"], rows["F_hat"],
            float(self.part.eval_start_s), nodes_initial=diag_int(diag, "nodes_initial"),
            nodes_added=diag_int(diag, "nodes_added"),
            nodes_pruned=diag_int(diag, "nodes_pruned"),
            controller_us_per_step=us if us is not None else float("nan"),
        )  # fmt: skip
        if us is None:
            trk["controller_us_per_step"] = None
        trk["physics_path"] = loop.physics_path()  # "compiled" or "python" (run.contact_step)
        series = loop.series_of(b, rows)
        label = loop.labels[b]
        if replays is not None:  # the replays the metrics score, in N, for the recording
            f_g, f_o = replays
            series[f"{label}/greedy_force_N"] = f_g * loop.scale
            series[f"{label}/oracle_force_N"] = f_o * loop.scale
            iota = rows["gain"][:, None, :]
            series[f"{label}/greedy_x_r"] = modified_reference(f_g, rows["x_d"], iota)[0]
        return adm, trk, series | loop.poses_of(b)

    def _admittance(
        self, loop: ContactLoop, b: int, rows: dict[str, np.ndarray], learner: bool
    ) -> tuple[dict[str, Any], tuple[np.ndarray, np.ndarray] | None]:
        """Run b's admittance block and (for a learner) the greedy and oracle replays' forces."""
        A_e, B_e, S, R, gain_lqr = loop.A_e, loop.B_e, loop.S, loop.R, loop.gain_lqr
        greedy, replays, stable = None, None, True
        if learner:  # the gains replayed on model (4) without exploration, and the oracle's
            x_g, f_g = greedy_rollout(A_e, B_e, rows["x_d"], rows["gain"], 0.0)
            x_o, f_o = greedy_rollout(A_e, B_e, rows["x_d"], gain_lqr, 0.0)
            greedy = (x_g, f_g, quadratic_cost(x_o, rows["x_d"], f_o, S, R))
            replays = (f_g, f_o)
            # unstable: the replay would itself have crossed the model's bounds
            model_bounds = derive(loop.cfg.bounds, A_e, B_e, gain_lqr, rows["x_d"], S, R, 0.0,
                                  loop.restart)  # fmt: skip
            stable = not replay_crosses(model_bounds, x_g, rows["x_d"], f_g, S, R)
        adm = admittance_block(
            rows["time"], rows["x"], rows["x_d"], rows["force"], rows["gain"], S, R,
            gain_lqr=gain_lqr if learner else None, eval_start_s=float(self.part.eval_start_s),
            gain_dare=self._dare(loop) if learner else None,
            greedy=greedy,
        )  # fmt: skip
        for key in FORCE_KEYS:
            for name in (key, f"greedy_{key}"):
                if adm.get(name) is not None:
                    adm[name] = adm[name] * loop.scale
        # the replay on model (4), not on the loop's environment: named apart from cost_ratio
        ratio = adm.pop("cost_ratio", None)
        adm["model_replay"] = None if not learner else "stable" if stable else "unstable"
        adm["model_replay_cost_ratio"] = ratio if stable else None
        go, i = serving(loop.outers, b)
        adm["diagnostics"] = row_of(go.ctrl.diagnostics(), i, go.rows.size)
        adm |= safeguard_metrics(adm["diagnostics"], loop.period)
        return adm, replays


def stack_pass(
    cfgs: Sequence[DictConfig], outer_key: str, inner_key: str, progress: Callable[[str], None],
    nthread: int = 1,
) -> list[StackResult | Stopped]:  # fmt: skip
    """One stack (``cfgs[r][outer_key]`` + ``cfgs[r][inner_key]``) for every run r, one row each.

    Returns per run (admittance block, tracking block, series), or how it stopped (``Stopped``:
    diverged, interrupted, or a bug, with its series until then). A config or model error is
    raised."""
    loop = ContactLoop(FullStackTask(cfgs[0]), cfgs, outer_key, inner_key, progress, nthread)
    return loop.run()


def _named(kind: str, outer: str, inner: str, block: dict[str, Any]) -> dict[str, Any]:
    return named(outer if kind == "admittance" else inner, block)


def full_stack(
    cfgs: Sequence[DictConfig], progress: Callable[[str], None], nthread: int = 1
) -> list[Outcome]:
    """Both stacks for every run: per run ({"full_stack": ...} metrics block, episode), or how it
    stopped (``Stopped``), with the finished stack's blocks and series."""

    def one_pass(rows: Sequence[DictConfig], outer_key: str, inner_key: str) -> list[Any]:
        return stack_pass(rows, outer_key, inner_key, progress, nthread)

    return both_stacks("full_stack", cfgs, ("admittance", "tracking"), one_pass, _named)
