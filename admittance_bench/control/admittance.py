"""The optimal-admittance problem of the outer loop, paper Sec. III-C, eqs. (53)-(58)."""

# Environment (4): x_{k+1} = A_e(k) x_k + B_e(k) f_k, x the hand position [m] along the interaction
# direction, f the interaction force [N]. Desired trajectory (54): x_d(k+1) = G x_d(k).
# Augmented state chi = [x; x_d] (55)-(56):
#
#     A_bar = [[A_e, 0], [0, G]],  B_bar = [[B_e], [0]],  S_bar = [[S, -S], [-S, S]],  R_bar = R
#
# and the cost (57) sum_k chi_k^T S_bar chi_k + f_k^T R_bar f_k, i.e. (53) (x - x_d)^2 S + f^2 R.
# The LQR "control input" is the force; the optimal gain iota = [iota_x, iota_d] gives the
# admittance model f = iota chi (58).
#
# Modified reference x_r (our reading of "from which x_r will be generated", documented in
# experiments/paper/README.md): the admittance model (58) is imposed on the *reference*,
# f_e(k) = iota_x x_r(k) + iota_d x_d(k), and solved for x_r with the measured force f_e:
#
#     x_r(k) = (f_e(k) - iota_d x_d(k)) / iota_x
#
# When the inner loop tracks perfectly (x = x_r), the measured force then satisfies f_e = iota chi,
# the LQR closed loop. Guard: where |iota_x| < ``iota_x_min`` the model fixes no position for the
# force, and x_r = x_d (no modification) is returned, flagged in the ``guarded`` mask.

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from admittance_bench.errors import invalid

EnvModel = Callable[[int], tuple[np.ndarray, np.ndarray]]
"""k -> (A_e(k), B_e(k)), arrays broadcastable to the batch (B,) (scalars for one environment)."""


def check_admittance_weights(S: float, R: float) -> tuple[float, float]:
    """Validate the weights of (53): S >= 0, R > 0."""
    S_, R_ = float(S), float(R)
    if not (np.isfinite(S_) and S_ >= 0.0):
        raise invalid("admittance.S", S, "a number S >= 0")
    if not (np.isfinite(R_) and R_ > 0.0):
        raise invalid("admittance.R", R, "a number R > 0")
    return S_, R_


def check_desired_gain(G: float) -> float:
    """Validate the desired-trajectory gain G of (54): a finite number."""
    G_ = float(G)
    if not np.isfinite(G_):
        raise invalid("admittance.G", G, "a finite number")
    return G_


def augmented_weights(S: float, R: float) -> tuple[np.ndarray, np.ndarray]:
    """Weights of (57): S_bar (2, 2) = [[S, -S], [-S, S]], R_bar (1, 1) = R."""
    S_, R_ = check_admittance_weights(S, R)
    return np.array([[S_, -S_], [-S_, S_]]), np.array([[R_]])


def augmented_system(A_e: object, B_e: object, G: float) -> tuple[np.ndarray, np.ndarray]:
    """A_bar (B, 2, 2), B_bar (B, 2, 1) of (55)-(56); A_e, B_e scalars or (B,) arrays."""
    a, b = np.broadcast_arrays(
        np.atleast_1d(np.asarray(A_e, float)), np.atleast_1d(np.asarray(B_e, float))
    )
    if a.ndim != 1:
        raise invalid("A_e.shape", a.shape, "(B,): one (A_e, B_e) per run")
    A_bar = np.zeros((a.shape[0], 2, 2))
    A_bar[:, 0, 0] = a
    A_bar[:, 1, 1] = check_desired_gain(G)
    B_bar = np.zeros((a.shape[0], 2, 1))
    B_bar[:, 0, 0] = b
    return A_bar, B_bar


def augmented_model(
    env_model: EnvModel, G: float
) -> Callable[[int], tuple[np.ndarray, np.ndarray]]:
    """k -> (A_bar(k), B_bar(k)) of (55) from an environment model k -> (A_e(k), B_e(k))."""
    G_ = check_desired_gain(G)

    def model(k: int) -> tuple[np.ndarray, np.ndarray]:
        A_e, B_e = env_model(k)
        return augmented_system(A_e, B_e, G_)

    return model


def stage_cost(chi: np.ndarray, f: np.ndarray, Q: np.ndarray, R: np.ndarray) -> np.ndarray:
    """r = chi^T Q chi + f^T R f, the summand of (57) (or (19)); chi (B, n), f (B, m) -> (B,)."""
    # Two-operand einsums only: the three-operand form sums in an order that depends on the
    # memory alignment of the run, which would break "batched == single runs" bit for bit.
    q_chi = np.einsum("bi,bi->b", chi, np.einsum("ij,bj->bi", Q, chi))
    return q_chi + np.einsum("bi,bi->b", f, np.einsum("ij,bj->bi", R, f))


def modified_reference(
    f_e: np.ndarray, x_d: np.ndarray, iota: np.ndarray, iota_x_min: float = 1e-9
) -> tuple[np.ndarray, np.ndarray]:
    """x_r [m] from the admittance model (58) and the measured force f_e [N] (see module doc).

    f_e (B,) or (B, 1), x_d (B,), iota (B, 1, 2) -> (x_r (B,), guarded (B,) bool).
    """
    iota = np.asarray(iota, dtype=float)
    if iota.ndim != 3 or iota.shape[1:] != (1, 2):
        raise invalid("iota.shape", iota.shape, "(B, 1, 2)")
    f = np.asarray(f_e, dtype=float).reshape(iota.shape[0])
    xd = np.asarray(x_d, dtype=float).reshape(iota.shape[0])
    i_x, i_d = iota[:, 0, 0], iota[:, 0, 1]
    guarded = ~(np.abs(i_x) >= iota_x_min)  # also catches NaN
    safe = np.where(guarded, 1.0, i_x)
    x_r = np.where(guarded, xd, (f - i_d * xd) / safe)
    return x_r, guarded


def greedy_rollout(
    A_e: np.ndarray, B_e: np.ndarray, x_d: np.ndarray, gain: np.ndarray, x0: float
) -> tuple[np.ndarray, np.ndarray]:
    """Replay a gain sequence without exploration: f_k = iota_k [x_k, x_d,k], x_{k+1} = a x + b f.

    A_e, B_e (K,) or (K, B); x_d (K,) or (K, B), the realized desired trajectory (restarts
    included); gain iota (K, 2) or (K, B, 2); x0 [m]. Returns (x (K, ...) [m], f (K, ...) [N]).
    """
    iota = np.asarray(gain, dtype=float)
    xd = np.asarray(x_d, dtype=float)
    extra = (1,) * (xd.ndim - 1)  # a (K,) environment for every run
    a_e, b_e = np.asarray(A_e, float), np.asarray(B_e, float)
    a_e = a_e.reshape(a_e.shape + extra) if a_e.ndim == 1 else a_e
    b_e = b_e.reshape(b_e.shape + extra) if b_e.ndim == 1 else b_e
    a, b = np.broadcast_arrays(a_e, b_e, xd)[:2]
    x = np.zeros(xd.shape)
    f = np.zeros(xd.shape)
    x_k = np.full(xd.shape[1:], float(x0))
    for k in range(xd.shape[0]):
        f[k] = iota[k, ..., 0] * x_k + iota[k, ..., 1] * xd[k]
        x[k] = x_k
        x_k = a[k] * x_k + b[k] * f[k]
    return x, f
