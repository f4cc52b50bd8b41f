"""The position loop of the full stack (Fig. 1 below the outer loop): reference smoothing, CLIK,
inner NN torque loop and MuJoCo physics, advanced one outer period at a time.

The outer loop hands a new modified reference x_r [m] (along the interaction direction u) every
outer period T. A step of x_r held over the T / dt physics steps makes CLIK's q̇_r jump and its
backward-difference q̈_r spike (Δq̇_r / dt at dt = 1 ms): α̇ = q̈_r + K_p ė_p, an input of the
network and a term of F = D α̇ + C α + G, leaves the network's lattice box and the torque kicks
the arm. ``ReferenceSmoother`` therefore passes x_r through a critically damped second-order
filter at the physics rate (bandwidth ``omega`` [rad/s]; ``omega`` = 0: the raw, held x_r), so
that the Cartesian reference p_f(t) = p_0 + (x_f(t) − x_0) u has a continuous velocity and a
bounded acceleration; its velocity is CLIK's feedforward when CLIK is damped least squares.
"""

from __future__ import annotations

import time as wallclock
from typing import Any

import numpy as np

from admittance_bench.errors import ConfigError
from admittance_bench.run.arm import RIGHT_ARM, ArmHold, InverseDynamics, PoseLog


class ReferenceSmoother:
    """x_f'' = ω² (x_r − x_f) − 2 ω x_f' (critically damped), semi-implicit Euler over dt [s]."""

    def __init__(self, omega: float, x0: float):
        if not omega >= 0:
            raise ConfigError(
                f"experiment.full_stack.smoothing_rad_s={omega!r} is invalid: allowed is >= 0"
            )
        self.omega, self.x, self.v = float(omega), float(x0), 0.0

    def step(self, x_r: float, dt: float) -> tuple[float, float]:
        """Advance toward x_r [m] over dt [s]; returns (x_f [m], x_f' [m/s])."""
        if self.omega == 0.0:
            self.v = (x_r - self.x) / dt
            self.x = x_r
            return self.x, 0.0
        w = self.omega
        # exact-enough at w dt << 1 (w = 60 rad/s, dt = 1 ms: w dt = 0.06)
        self.v += dt * (w * w * (x_r - self.x) - 2.0 * w * self.v)
        self.x += dt * self.v
        return self.x, self.v


class PositionLoop:
    """Smoother + CLIK (active joints) + inner loop (all arm joints) + physics (+ left-arm hold).

    ``advance(x_r, rec, k)`` runs one outer period; x along u is measured by the caller.
    """

    def __init__(
        self, sim: Any, clik: Any, inner: Any, cols: np.ndarray, j: int, omega: float,
        hold_others: bool = False,
    ):  # fmt: skip
        self.sim, self.clik, self.inner = sim, clik, inner
        self.model = sim.model
        self.cols, self.j = cols, j
        self.hold = ArmHold(self.model, tuple(n.replace("right_", "left_") for n in RIGHT_ARM))
        self.hold.reset(sim.data)
        # hold_others: the right arm's inactive joints are fixed by ArmHold (PD + true bias, minus
        # their share of tau_e) instead of by the inner loop's output
        held = [i for i in range(len(RIGHT_ARM)) if i not in set(np.asarray(cols).tolist())]
        self.held = np.array(held, dtype=int) if hold_others else np.zeros(0, dtype=int)
        self.hold_right = ArmHold(self.model, tuple(RIGHT_ARM[i] for i in self.held))
        self.hold_right.reset(sim.data)
        self.oracle = InverseDynamics(self.model, sim.qpos_adr, sim.dof_adr)
        self.q0 = sim.q()
        self.kp = np.asarray(getattr(inner, "kp", np.zeros(7)))
        self.u = np.zeros(3)  # interaction direction, set by ``aim``
        self.p0 = sim.hand_position()
        self.x0 = 0.0
        self.smoother = ReferenceSmoother(omega, 0.0)
        self.spent = 0.0  # the inner loop's wall time [s]
        self.poses: PoseLog | None = None

    def aim(self, u: np.ndarray, p0: np.ndarray, x0: float) -> None:
        """Reference frame of x: p(x) = p0 + (x − x0) u; the smoother starts at rest at x0."""
        self.u, self.p0, self.x0 = np.asarray(u, float), np.asarray(p0, float), float(x0)
        self.smoother = ReferenceSmoother(self.smoother.omega, x0)

    def advance(self, x_r: float, rec: dict[str, np.ndarray] | None = None, k: int = 0) -> None:
        """One outer period toward x_r [m]; ``rec`` gets the inner loop's series at sample k."""
        sim, dt = self.sim, float(self.model.opt.timestep)
        substeps = self.substeps
        dls = getattr(self.clik, "method", "") == "dls"
        # the joint reference: q0 (dq, ddq 0) on the inactive joints, CLIK's on the active ones
        q_r, dq_r, ddq_r = self.q0[None].copy(), np.zeros((1, 7)), np.zeros((1, 7))
        ctrl = np.zeros(self.model.nu)  # the left arm's hold torques (the rest: sim.step's)
        for sub in range(substeps):
            x_f, v_f = self.smoother.step(x_r, dt)
            p_f = (self.p0 + (x_f - self.x0) * self.u)[None]
            dx = (v_f * self.u)[None] if dls else None
            qa, dqa, ddqa = self.clik.step(p_f, dt, dx_r=dx)
            q_r[:, self.cols], dq_r[:, self.cols], ddq_r[:, self.cols] = qa, dqa, ddqa
            q, dq = sim.q(), sim.dq()
            F_e = sim.contact()[0] * self.u  # measured force on the hand [N] (3,)
            tau_e = (sim.hand_jacobian().T @ F_e)[None]  # tau_e = J^T f_e (61)
            t0 = wallclock.perf_counter()
            tau = self.inner.torque(q[None], dq[None], q_r, dq_r, ddq_r, tau_e, dt)[0]
            self.spent += wallclock.perf_counter() - t0
            if self.held.size:  # a copy: a user's controller may return an array it keeps
                tau = tau.copy()
                tau[self.held] = self.hold_right.torque(sim.data) - tau_e[0, self.held]
            if rec is not None and sub == 0:
                j = self.j
                dalpha = ddq_r[0] + self.kp * (dq_r[0] - dq)
                rec["F"][k] = self.oracle(sim.data.qpos, sim.data.qvel, dalpha)[j]
                est = getattr(self.inner, "estimate", None)
                rec["F_hat"][k] = 0.0 if est is None else est[0, j]
                rec["joint_error"][k] = q_r[0, j] - q[j]
                rec["q_r"][k] = q_r[0]
                rec["x_f"][k] = x_f
                if hasattr(self.inner, "node_count"):
                    rec["nodes"][k] = self.inner.node_count()[0]
            if rec is not None and self.poses is not None:
                self.poses(k * substeps + sub, sim.data)
            ctrl[self.hold.actuator] = self.hold.torque(sim.data)
            sim.step(tau, ctrl)

    substeps: int = 10
