"""One physics step of the contact loops: from the held reference x_r to the torques of B rows."""

from __future__ import annotations

import time as wallclock
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from admittance_bench.control import loop_kernels as lk
from admittance_bench.control import loop_table as lt
from admittance_bench.control.clik import Clik
from admittance_bench.control.prbfnn import PrbfnnController
from admittance_bench.control.rbfnn import RbfnnController
from admittance_bench.run.timing import COMPILING

COMPILED = True  # False: every run takes the Python path (for comparing the two)


@dataclass
class StepArrays:
    """The physics step's inputs and outputs over B rows (n_arm = 7 joints)."""

    dt: float  # physics step [s]
    omega: float  # the smoothing filter's ω [rad/s] (0: none)
    u: np.ndarray  # interaction direction (B, 3)
    p0: np.ndarray  # the Cartesian reference at x_f = x0 (B, 3) [m]
    x0: np.ndarray  # (B,) [m]
    cols: np.ndarray  # the joints CLIK moves, among the arm's (n_c,) int
    held: np.ndarray  # the right arm's joints held by PD + true bias (n_h,) int
    dls: bool  # CLIK takes the velocity feedforward
    oriented: bool  # CLIK also tracks quat (B, 4)
    friction: bool  # the force on the hand includes the plugin's friction
    push: bool  # the exploration push enters the torques
    averaged: bool  # the period's means are summed (``sums``, ``held_contact``)
    quat: np.ndarray  # the orientation CLIK holds (B, 4) (``oriented``)
    smooth_x: np.ndarray  # the filter's state x_f, x_f' (B,) each
    smooth_v: np.ndarray
    # per outer period
    x_r: np.ndarray  # the held reference (B,) [m]
    push_N: np.ndarray  # the push along u (B,) [N]
    offset: np.ndarray | None  # the path's offset (substeps, 3) [m] (None: no path)
    v_path: np.ndarray | None  # its rate (substeps, 3) [m/s]
    record: bool  # the period is one of the episode's samples
    p_s: np.ndarray  # the surface's point (B, 3) [m]
    sums: np.ndarray  # over the period: penetration [m], measured force along u [N] (2, B)
    held_contact: np.ndarray  # the hand touched at every step of the period (B,) bool
    # outputs (of the last step)
    x_f: np.ndarray  # (B,)
    v_f: np.ndarray  # (B,)
    dx: np.ndarray  # the feedforward (B, 3 or 6)
    q_r: np.ndarray  # joint reference (B, 7), q̇_r, q̈_r
    dq_r: np.ndarray
    ddq_r: np.ndarray
    q: np.ndarray  # the arm's state (B, 7) before the step
    dq: np.ndarray
    F_n: np.ndarray  # the true normal force (B, 3) [N] and friction (B, 3) (zeros: none)
    F_t: np.ndarray
    F_e: np.ndarray  # the force the controllers read (B, 3) [N]
    tau: np.ndarray  # the arm's torques (B, 7) [N m]
    ctrl: np.ndarray  # the other actuators (B, nu)
    spent: np.ndarray  # inner-loop wall time per row [s], accumulated


@dataclass
class Stages:
    """What one physics step calls: the physics' fields, CLIK, the sensor, the inner loop's
    controllers over their rows (``run.rows.Rows``) and the holds (right: None if none)."""

    sim: Any
    clik: Any
    sensor: Any
    inners: Sequence[Any]
    hold: Any
    hold_right: Any

    def __post_init__(self) -> None:
        # CLIK's step without the copies of its outputs (copied into the step's arrays at once);
        # a CLIK without ``advance`` is called through ``step``
        self.clik_step = getattr(self.clik, "advance", None) or self.clik.step
        self.compiled: CompiledStep | None = None
        self.path = "python"  # which path ``physics_step`` takes (``prepare``)

    def prepare(self, a: StepArrays) -> None:
        """Pick the path of ``physics_step`` for the arrays ``a``: "compiled" (one compiled call,
        ``CompiledStep``) when every stage is a built-in one it covers, else "python"."""
        self.compiled = CompiledStep(a, self) if COMPILED and CompiledStep.covers(a, self) else None
        self.path = "python" if self.compiled is None else "compiled"


def physics_step(a: StepArrays, sub: int, measured: np.ndarray | None, s: Stages) -> None:
    """Step ``sub`` of the period: a's outputs for it (``measured``: the sensor's reading the
    outer sample took at step 0, (B, 3) [N], or None).

    ``physics_step(a, sub, measured, stages)`` runs, over the arrays ``a`` (``StepArrays``: set once
    per pass, x_r, the push and the path once per outer period): the critically damped smoothing of
    x_r, the Cartesian reference p_r = p0 + path + (x_f − x0) u, CLIK, the sensor's reading of the
    force on the hand, tau_e = Jᵀ f_e (61) (minus the exploration push Jᵀ (push_N u)), the inner
    loop's torques, and the holds (the left arm; the right arm's held joints by PD + true bias). It
    reads no config and checks no shapes; the loop steps the physics after it. The reference point
    and its feedforward, the averaged transition's sums, tau_e and the held joints' torques are
    compiled (``control.loop_kernels``, bit for bit numpy's expressions); CLIK, the sensor and the
    inner controllers are called in Python (a custom inner controller works unchanged).
    """
    if s.compiled is not None and s.compiled(a, sub, measured):
        return
    sim = s.sim
    _smoother_step(a.smooth_x, a.smooth_v, a.x_r, a.omega, a.dt, a.x_f, a.v_f)
    if a.offset is None:  # p_r (and the feedforward v_f u) in one compiled call
        p_r = np.empty_like(a.p0)
        velocity = a.dls and a.v_path is None and a.dx.shape[1] == 3
        lk.reference_point(a.p0, a.x_f, a.x0, a.u, a.v_f, p_r, a.dx, velocity)
    else:
        p_r = a.p0 + a.offset[sub] + (a.x_f - a.x0)[:, None] * a.u
        velocity = False
    if a.dls and not velocity:
        if a.v_path is None:
            a.dx[:] = a.v_f[:, None] * a.u
        else:
            a.dx[:, :3] = a.v_f[:, None] * a.u + a.v_path[sub]
    qa, dqa, ddqa = s.clik_step(
        p_r, a.dt, dx_r=a.dx if a.dls else None, quat_r=a.quat if a.oriented else None
    )
    a.q_r[:, a.cols], a.dq_r[:, a.cols], a.ddq_r[:, a.cols] = qa, dqa, ddqa
    a.q, a.dq = sim.q(), sim.dq()
    a.F_n = sim.contact()[:, 0:1] * a.u
    if a.friction:
        a.F_t = sim.friction()
    if sub == 0 and measured is not None:
        a.F_e = measured
    else:
        a.F_e = s.sensor.read(a.F_n + a.F_t if a.friction else a.F_n)
    if a.averaged and a.record and sub > 0:  # steps 1 .. substeps - 1; the next sample adds
        # its own reading: step i's state with the force its step applies
        lk.averaged_sums(sim.hand_position(), a.p_s, a.u, a.F_e, a.sums, a.held_contact)
    jac = sim.hand_jacobian()  # (B, 3, 7)
    tau_e = np.empty((jac.shape[0], jac.shape[2]))  # a new array: the controllers may keep it
    # J^T f_e (61), minus the exploration push at the hand J^T (push_N u) (tau_e's sign)
    lk.transpose_force(jac, a.F_e, a.push_N, a.u, a.push, tau_e)
    for g in s.inners:
        c0, t0 = COMPILING.seconds, wallclock.perf_counter()
        if g.whole:  # one controller for all rows: its arrays as they are
            a.tau[:] = g.ctrl.torque(a.q, a.dq, a.q_r, a.dq_r, a.ddq_r, tau_e, a.dt)
        else:
            t = g.take
            a.tau[g.sel] = g.ctrl.torque(
                t(a.q), t(a.dq), t(a.q_r), t(a.dq_r), t(a.ddq_r), t(tau_e), a.dt
            )
        took = wallclock.perf_counter() - t0 - (COMPILING.seconds - c0)  # no compiling
        a.spent[g.sel] += took / g.rows.size
    if a.held.size:  # PD + true bias minus tau_e on the held joints, into the torque rows
        h = s.hold_right
        lk.held_torque(h.q_hold, h.kp, h.kd, h.qpos_adr, h.dof_adr, sim.qpos, sim.qvel,
                       sim.qfrc_bias, tau_e, a.held, a.tau)  # fmt: skip
    a.ctrl[:, s.hold.actuator] = s.hold.torque_of(sim.qpos, sim.qvel, sim.qfrc_bias)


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


_smoother_step = lk.smoother_step  # the kernel's former home


class CompiledStep:
    """``physics_step`` as one compiled call (``control.loop_table.shared_table_pass`` or
    ``joint_table_pass``) per physics step, over arrays gathered once per outer period; Python's
    share per step is the call, the timing of the inner loop and the inner controller's last
    outputs.

    It covers (``covers``): the ideal sensor, CLIK (``control.clik.Clik``, either method; DLS with
    the orientation only along a path), one inner controller for all rows that is exactly
    ``RbfnnController`` or ``PrbfnnController`` (shared or per-joint networks). Anything else (a
    sensor with noise, bias, low-pass or delay; a custom inner controller; several groups of
    rows) takes the Python path."""

    @staticmethod
    def covers(a: StepArrays, s: Stages) -> bool:
        """Whether the compiled pass computes this step (the class doc)."""
        if not (getattr(s.sensor, "ideal", False) and type(s.clik) is Clik):
            return False
        if s.clik.orientation != a.oriented:
            return False
        if s.clik.method != ("dls" if a.dls else "transpose"):
            return False
        if len(s.inners) != 1 or not s.inners[0].whole:
            return False
        ctrl = s.inners[0].ctrl
        return type(ctrl) in (RbfnnController, PrbfnnController) and ctrl.n == a.tau.shape[1]

    def __init__(self, a: StepArrays, s: Stages):
        self.s, n = s, a.tau.shape[0]
        clik, ctrl = s.clik, s.inners[0].ctrl
        self.ctrl, self.clik = ctrl, clik
        if clik.chain.pos.shape[0] != n:
            clik.chain._alloc(n)
        m, n_c = clik.task_dim, clik.joints.n
        self.scratch = (np.zeros((n, m)), np.zeros((n, m, n_c)), np.zeros((n, m)))
        # the step's own arrays, written in place (the Python path makes new ones)
        a.q, a.dq, a.F_e = np.zeros((n, 7)), np.zeros((n, 7)), np.zeros((n, 3))
        a.F_n, a.F_t = np.zeros((n, 3)), np.zeros((n, 3))
        self.tau_e = np.zeros((n, 7))
        r, cap = ctrl.widths.shape
        self.f_hat = np.zeros((n, ctrl.n))
        self.out = (
            a.tau, np.empty((n, ctrl.n)), np.empty((r, ctrl.input_dim)), self.f_hat,
            np.empty((r, cap)), np.empty((r, cap)), np.empty((r, 1)), np.empty((r, 1)),
        )  # fmt: skip
        self.adaptive = isinstance(ctrl, PrbfnnController)
        self.table_kernel = lt.joint_table_pass if ctrl.per_joint else lt.shared_table_pass
        self.table = lt.Table(ctrl.per_joint)
        self.tabled = False
        self.adapt = (ctrl._window, ctrl._counters, ctrl._rule) if self.adaptive else (
            np.zeros((2, 1, 1)), np.zeros((4, 1), dtype=np.int64), np.zeros(7))  # fmt: skip
        self.no_path, self.p_r = np.zeros((1, 3)), np.zeros((n, 3))
        self.qpos_adr = np.asarray(s.sim.qpos_adr, dtype=np.int64)  # the table's int64
        self.dof_adr = np.asarray(s.sim.dof_adr, dtype=np.int64)
        self.dt, self.single = a.dt, n == 1
        self.flags: tuple = ()
        self.steps: list[tuple] = []
        self.fallback = False
        self.static: tuple | None = None
        self.static_flat: tuple = ()

    def _period(self, a: StepArrays, measured: np.ndarray | None) -> None:
        """The arguments of the period's steps (arrays a task may replace between periods)."""
        s, clik, ctrl, sim = self.s, self.clik, self.ctrl, self.s.sim
        has_path = a.offset is not None
        self.fallback = a.dls and a.oriented and not has_path
        velocity = a.dls and not has_path and a.dx.shape[1] == 3
        flags = [False] * lk.N_FLAGS
        flags[lk.HAS_PATH], flags[lk.VELOCITY], flags[lk.DLS] = has_path, velocity, a.dls
        flags[lk.ORIENTED], flags[lk.FRICTION], flags[lk.PUSH] = a.oriented, a.friction, a.push
        flags[lk.CLIP], flags[lk.HELD] = clik.clip_to_limits, bool(a.held.size)
        flags[lk.ADAPT], flags[lk.PER_JOINT] = self.adaptive, ctrl.per_joint
        flags[lk.SUMS] = a.averaged and a.record
        later = tuple(flags)
        flags[lk.SUMS], flags[lk.MEASURED] = False, measured is not None
        self.flags = (tuple(flags), later)
        rate_step = self.dt * ctrl.rate
        decay = 1.0 - rate_step * ctrl.sigma_modification if ctrl.sigma_modification else 1.0
        offset = a.offset if a.offset is not None else self.no_path
        self.steps = [(self.dt, a.omega, float(sub), clik.damping**2, rate_step, decay)
                      for sub in range(len(offset))]  # fmt: skip
        v_path = a.v_path if a.v_path is not None else self.no_path
        if self.static is None:  # the arrays that stay the same objects over the pass
            chain, one, h, hr = clik.chain, sim.one, s.hold, s.hold_right
            err, jw, v = self.scratch
            right = (h.q_hold, h.kp, h.kd, h.qpos_adr, h.dof_adr, a.held) if hr is None else (
                hr.q_hold, hr.kp, hr.kd, hr.qpos_adr, hr.dof_adr, a.held)  # fmt: skip
            self.static = (
                (clik.hold, clik.q_r, clik.dq_r, clik._ddq_r, chain.arrays, chain.out, clik.gain,
                 clik._weight, clik.joints.lower, clik.joints.upper, err, jw, v, a.cols),
                (sim.qpos, sim.qvel, sim.qfrc_bias, sim.sensordata, sim.site_xpos, sim.xaxis,
                 sim.xanchor, one.jnt_ids, one.slide, self.qpos_adr, self.dof_adr),
                (sim._contact_adr, sim.site),
                ctrl._law, ctrl._net, self.out, self.adapt,
                (h.q_hold, h.kp, h.kd, h.qpos_adr, h.dof_adr, h.actuator, *right, a.ctrl, a.tau),
            )  # fmt: skip
            c = self.static[0]
            self.static_flat = (
                [*c[:4], *c[4], *c[5], *c[6:]], [*self.static[1]],
                [x for g in self.static[3:] for x in g],
            )  # fmt: skip
        # the arrays a task may replace between periods (x_r, the path, the surface, ...)
        ref = (a.x_r, a.smooth_x, a.smooth_v, a.x_f, a.v_f, a.p0, a.x0, a.u, offset, v_path,
               self.p_r, a.dx, a.quat)  # fmt: skip
        arm = (a.q, a.dq, a.q_r, a.dq_r, a.ddq_r, self.tau_e)
        force = (a.F_n, a.F_t, a.F_e, a.F_e if measured is None else measured, a.p_s, a.sums,
                 a.held_contact, a.push_N)  # fmt: skip
        c_flat, sim_flat, rest_flat = self.static_flat
        # the arrays by address (one table, rewritten where an array was replaced), or, if
        # one does not fit its slot, as they are (numba converts each at every call)
        self.tabled = self.table.set(
            [*ref, *c_flat, *sim_flat, *arm, *force, *rest_flat], sim._contact_adr, sim.site
        )
        if not self.tabled:  # an array the table cannot take (e.g. a strided one from a task)
            self.fallback, s.path = True, "python"

    def __call__(self, a: StepArrays, sub: int, measured: np.ndarray | None) -> bool:
        """Step ``sub`` of the period (``physics_step``'s arguments); False: not covered (DLS
        with the orientation but no path: the Python path raises what it raises)."""
        if sub == 0:
            self._period(a, measured)
        if self.fallback:
            return False
        flags = self.flags[0 if sub == 0 else 1]
        clik, ctrl = self.clik, self.ctrl
        if clik._first:
            flags = (*flags[: lk.FIRST], True, *flags[lk.FIRST + 1 :])
        step = self.steps[sub if a.offset is not None else 0]
        c0, t0 = COMPILING.seconds, wallclock.perf_counter()
        singular = self.table_kernel(self.table.table, flags, step)
        took = wallclock.perf_counter() - t0 - (COMPILING.seconds - c0)  # no compiling
        clik._first = False
        if singular >= 0:
            raise np.linalg.LinAlgError(
                f"clik: J Jᵀ + λ² I is singular in run {singular} (clik.damping={clik.damping:g}: "
                "a damping > 0 keeps it invertible)"
            )
        if self.single:  # one row: a scalar add (an array's += costs a µs)
            a.spent[0] += took
        else:
            a.spent += took / a.spent.size
        ctrl.estimate, ctrl.regressor = self.f_hat, self.out[4]
        ctrl.time += self.dt
        return True
