"""Compiled pieces of the contact loop's physics-rate step over B rows (numba, pure functions).

Each function is one of the (B, ...) numpy expressions the contact loop evaluates at every
physics step, written as a loop over the rows in numpy's own operation order, so that a compiled
step gives the numpy step's bits (``tests/test_loop_kernels.py`` compares them on random inputs
and on a run's arrays). The outputs are written into arrays the caller allocates once:

- ``reference_point``: the smoothed reference point p_f = p0 + (x_f − x0) u (B, 3) and, for
  DLS CLIK, its velocity feedforward v_f u;
- ``along``, ``averaged_sums``: the components along u, np.sum(a * u, axis=1) (B,), and the
  period's sums of ``transitions=averaged`` (penetration and measured force along u, and
  whether the hand touched at every step);
- ``transpose_force``: τ_e = Jᵀ f_e (B, n), optionally minus the exploration push Jᵀ (push u);
- ``held_torque``: the held joints' torque, PD + bias (``env.arm``'s hold) minus τ_e, written
  into the torque rows.

numpy sums a row of three by a plain loop from 0.0 (its pairwise summation starts so below eight
elements); the kernels do the same, which also keeps the sign of a zero sum.
"""

from __future__ import annotations

import numba
import numpy as np

from admittance_bench.control.clik import dls_rate, integrate, orientation_error, transpose_rate
from admittance_bench.kinematics.chain import joint_jacobian, solve_chain


@numba.njit(cache=True)
def reference_point(
    p0: np.ndarray, x_f: np.ndarray, x0: np.ndarray, u: np.ndarray, v_f: np.ndarray,
    p_f: np.ndarray, dx: np.ndarray, velocity: bool,
) -> None:  # fmt: skip
    """p_f[b] = p0[b] + (x_f[b] − x0[b]) u[b] (B, 3); with ``velocity`` also dx[b] = v_f[b] u[b]
    (B, 3): numpy's ``p0 + (x_f - x0)[:, None] * u`` and ``v_f[:, None] * u``."""
    for b in range(p0.shape[0]):
        s = x_f[b] - x0[b]
        for i in range(p0.shape[1]):
            p_f[b, i] = p0[b, i] + s * u[b, i]
            if velocity:
                dx[b, i] = v_f[b] * u[b, i]


@numba.njit(cache=True)
def along(a: np.ndarray, u: np.ndarray, out: np.ndarray) -> None:
    """out[b] = Σ_i a[b, i] u[b, i] (B,): numpy's ``np.sum(a * u, axis=1)`` (a, u (B, 3))."""
    for b in range(a.shape[0]):
        total = 0.0
        for i in range(a.shape[1]):
            total += a[b, i] * u[b, i]
        out[b] = total


@numba.njit(cache=True)
def averaged_sums(
    hand: np.ndarray, p_s: np.ndarray, u: np.ndarray, f_e: np.ndarray, sums: np.ndarray,
    held: np.ndarray,
) -> None:  # fmt: skip
    """One physics step's share of ``transitions=averaged``, in place: f_u = Σ u f_e,
    sums[0] += Σ (hand − p_s) u, sums[1] += f_u, held &= f_u < 0 (all (B,), hand, p_s, u,
    f_e (B, 3))."""
    for b in range(hand.shape[0]):
        f_u = 0.0
        x = 0.0
        for i in range(hand.shape[1]):
            f_u += u[b, i] * f_e[b, i]
            x += (hand[b, i] - p_s[b, i]) * u[b, i]
        sums[0, b] += x
        sums[1, b] += f_u
        held[b] = held[b] and f_u < 0.0


@numba.njit(cache=True)
def transpose_force(
    jac: np.ndarray, f_e: np.ndarray, push: np.ndarray, u: np.ndarray, with_push: bool,
    out: np.ndarray,
) -> None:  # fmt: skip
    """out[b] = J[b]ᵀ f_e[b] (B, n) for J (B, 3, n), f_e (B, 3); with ``with_push`` minus
    J[b]ᵀ (push[b] u[b]) (the exploration push at the hand, τ_e's sign)."""
    n_rows, m, n = jac.shape
    for b in range(n_rows):
        for j in range(n):
            total = 0.0
            for k in range(m):
                total += jac[b, k, j] * f_e[b, k]
            if with_push:
                pushed = 0.0
                for k in range(m):
                    pushed += jac[b, k, j] * (push[b] * u[b, k])
                total = total - pushed
            out[b, j] = total


@numba.njit(cache=True)
def held_torque(
    q_hold: np.ndarray, kp: np.ndarray, kd: np.ndarray, qpos_adr: np.ndarray,
    dof_adr: np.ndarray, qpos: np.ndarray, qvel: np.ndarray, qfrc_bias: np.ndarray,
    tau_e: np.ndarray, held: np.ndarray, tau: np.ndarray,
) -> None:  # fmt: skip
    """tau[b, held[i]] = kp (q_hold − q) − kd q̇ + bias − τ_e[b, held[i]] for the held joints
    (``env.arm.ArmHold.torque_of`` minus τ_e; qpos (B, nq), qvel, qfrc_bias (B, nv))."""
    for b in range(qpos.shape[0]):
        for i in range(q_hold.size):
            e = q_hold[i] - qpos[b, qpos_adr[i]]
            hold = kp[i] * e - kd[i] * qvel[b, dof_adr[i]] + qfrc_bias[b, dof_adr[i]]
            tau[b, held[i]] = hold - tau_e[b, held[i]]


@numba.njit(cache=True)
def smoother_step(
    x: np.ndarray, v: np.ndarray, x_r: np.ndarray, omega: float, dt: float,
    x_f: np.ndarray, v_f: np.ndarray,
) -> None:  # fmt: skip
    """x_f'' = ω² (x_r − x_f) − 2 ω x_f' (critically damped), semi-implicit Euler over dt [s],
    in place on x, v (B,); x_f, v_f (B,) get the filter's output; ω = 0 passes x_r through."""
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


# ------------------------------------------------------------- the whole physics-rate pass
#
# ``loop_table.shared_table_pass`` and ``joint_table_pass`` are one physics step of the contact loop
# over B rows for the built-in inner controllers (RBFNN and PRBFNN, the shared network or one per
# joint), from the pieces below (``_reference``, the law of ``rbf_kernels``, ``_holds``): everything
# ``run.contact_step.physics_step`` does between two ``mj_step`` calls, in its order and with its
# expressions (the kernels it calls, called here from one compiled function). Its arguments, in
# groups (plain tuples, prepared once per outer period by ``run.contact_step.CompiledStep``):
#
# - ``flags`` (bools, the entries named below);
# - ``step`` = (dt [s], ω [rad/s], the path's row ``sub``, CLIK's λ², the law's step and decay);
# - ``ref`` = (x_r, smooth_x, smooth_v, x_f, v_f, p0, x0, u, offset, v_path, p_r, dx, quat);
# - ``clik`` = (hold qpos (B, nq), CLIK's q_r, q̇_r, q̈_r (B, n_c), the chain's arrays and
#   outputs, gain (m,), row weights (m,), lower, upper (n_c,), scratch err (B, m), weighted
#   Jacobian (B, m, n_c), v (B, m), cols (n_c,));
# - ``sim`` = (qpos, qvel, qfrc_bias, sensordata, site_xpos, xaxis, xanchor, jnt_ids, slide,
#   qpos_adr, dof_adr) of the physics, ``where`` = (the contact sensor's address, the hand site);
# - ``arm`` = (q, q̇, q_r, q̇_r, q̈_r, τ_e) (B, 7), the step's arrays, as the law reads them;
# - ``force`` = (F_n, F_t, F_e, measured, p_s, sums, held_contact, push_N);
# - ``law``, ``net``, ``out`` (8 entries: ``joint_torque_step``'s), ``adapt`` = (window,
#   counters, rule): as ``rbf_kernels`` takes them;
# - ``holds`` = (the left arm's q_hold, kp, kd, qpos_adr, dof_adr, actuator; the right arm's
#   q_hold, kp, kd, qpos_adr, dof_adr, held; ctrl (B, nu), τ (B, 7)).
#
# They return -1, or the first row whose DLS matrix is singular (then nothing after CLIK's rate
# ran: the caller raises CLIK's error).

HAS_PATH, VELOCITY, DLS, ORIENTED, FRICTION, MEASURED, SUMS, PUSH, CLIP, FIRST = range(10)
HELD, ADAPT, PER_JOINT = 10, 11, 12
N_FLAGS = 13
DT, OMEGA, SUB, DAMPING2, LAW_STEP, LAW_DECAY = range(6)


@numba.njit(cache=True)
def _reference(flags, step, ref, clik, sim, where, arm, force):
    """The pass up to the inner law: x_f, p_r, CLIK, q and q̇, the forces, the sums, τ_e."""
    x_r, smooth_x, smooth_v, x_f, v_f, p0, x0, u, offset, v_path, p_r, dx, quat = ref
    hold, cq_r, cdq_r, cddq_r, arrays, chain_out, gain, weight, lower, upper = clik[:10]
    err, jw, v, cols = clik[10:]
    qpos, qvel, qfrc_bias, sensordata, site_xpos, xaxis, xanchor = sim[:7]
    jnt_ids, slide, qpos_adr, dof_adr = sim[7:]
    adr, site = where
    q, dq, q_r, dq_r, ddq_r, tau_e = arm
    F_n, F_t, F_e, measured, p_s, sums, held_contact, push_N = force
    dt, sub = step[DT], int(step[SUB])
    n_rows = x_r.shape[0]
    smoother_step(smooth_x, smooth_v, x_r, step[OMEGA], dt, x_f, v_f)
    # p_r and the feedforward (``physics_step``'s expressions)
    if not flags[HAS_PATH]:
        reference_point(p0, x_f, x0, u, v_f, p_r, dx, flags[VELOCITY])
    else:
        for b in range(n_rows):
            s = x_f[b] - x0[b]
            for i in range(3):
                p_r[b, i] = p0[b, i] + offset[sub, i] + s * u[b, i]
    if flags[DLS] and not flags[VELOCITY]:
        for b in range(n_rows):
            for i in range(3):
                if flags[HAS_PATH]:
                    dx[b, i] = v_f[b] * u[b, i] + v_path[sub, i]
                else:
                    dx[b, i] = v_f[b] * u[b, i]
    # CLIK (``Clik.advance``): the task error and Jacobian at q_r, the rate, the integration
    solve_chain(hold, cq_r, arrays, chain_out)
    pos, xmat, cquat, jac = chain_out
    m, n_c = err.shape[1], jac.shape[2]
    for b in range(n_rows):
        for r in range(m):
            err[b, r] = p_r[b, r] - pos[b, r] if r < 3 else 0.0
    if flags[ORIENTED]:
        orientation_error(cquat, quat, xmat, err)
        for b in range(n_rows):
            for r in range(m):
                err[b, r] = err[b, r] * weight[r]
                for i in range(n_c):
                    jw[b, r, i] = jac[b, r, i] * weight[r]
    else:
        for b in range(n_rows):
            for r in range(3):
                for i in range(n_c):
                    jw[b, r, i] = jac[b, r, i]
    if flags[DLS]:
        for b in range(n_rows):
            for r in range(m):
                v[b, r] = dx[b, r] * weight[r] + gain[r] * err[b, r]
        rate, singular = dls_rate(jw, v, step[DAMPING2])
        if singular >= 0:
            return singular
    else:
        rate = transpose_rate(jw, gain, err)
    integrate(cq_r, rate, dt, lower, upper, flags[CLIP], cdq_r, cddq_r, flags[FIRST])
    for b in range(n_rows):
        for c in range(cols.size):
            q_r[b, cols[c]] = cq_r[b, c]
            dq_r[b, cols[c]] = cdq_r[b, c]
            ddq_r[b, cols[c]] = cddq_r[b, c]
        for i in range(qpos_adr.size):
            q[b, i] = qpos[b, qpos_adr[i]]
            dq[b, i] = qvel[b, dof_adr[i]]
        # the force on the hand, and what the controllers read of it (the ideal sensor)
        f = sensordata[b, adr]
        for i in range(3):
            F_n[b, i] = f * u[b, i]
            if flags[FRICTION]:
                F_t[b, i] = sensordata[b, adr + 5 + i]
            if flags[MEASURED]:
                F_e[b, i] = measured[b, i]
            elif flags[FRICTION]:
                F_e[b, i] = F_n[b, i] + F_t[b, i]
            else:
                F_e[b, i] = F_n[b, i]
    if flags[SUMS]:
        averaged_sums(site_xpos[:, site], p_s, u, F_e, sums, held_contact)
    jac_e = joint_jacobian(xaxis, xanchor, site_xpos, site, jnt_ids, slide)
    transpose_force(jac_e, F_e, push_N, u, flags[PUSH], tau_e)
    return -1


@numba.njit(cache=True)
def _holds(flags, sim, arm, holds):
    """The holds after the law: the right arm's held joints into τ, the left arm's into ctrl."""
    qpos, qvel, qfrc_bias = sim[0], sim[1], sim[2]
    tau_e, tau = arm[5], holds[13]
    if flags[HELD]:
        held_torque(holds[6], holds[7], holds[8], holds[9], holds[10], qpos, qvel, qfrc_bias,
                    tau_e, holds[11], tau)  # fmt: skip
    lq, lkp, lkd, lqpos_adr, ldof_adr, actuator = holds[:6]
    ctrl = holds[12]
    for b in range(qpos.shape[0]):
        for i in range(lq.size):
            e = lq[i] - qpos[b, lqpos_adr[i]]
            ctrl[b, actuator[i]] = (
                lkp[i] * e - lkd[i] * qvel[b, ldof_adr[i]] + qfrc_bias[b, ldof_adr[i]]
            )


__all__ = [
    "along", "averaged_sums", "held_torque", "reference_point", "smoother_step", "transpose_force",
]  # fmt: skip
