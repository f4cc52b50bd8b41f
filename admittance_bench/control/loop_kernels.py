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


__all__ = ["along", "averaged_sums", "held_torque", "reference_point", "transpose_force"]
