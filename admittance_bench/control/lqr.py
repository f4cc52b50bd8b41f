"""Discrete-time LQR: the model-based baseline of the outer loop (paper Sec. III-A)."""

# Sign convention of the paper: the control is u = K x with
#
#     K = -(R + B^T P B)^{-1} B^T P A                                        eq. (25)
#
# ``solve_dare`` gives the frozen-time gain from the algebraic Riccati equation (26);
# ``riccati_recursion`` runs the time-varying recursion (27) forward from P_0 (zero by default):
#
#     K_k     = -(R + B_k^T P_k B_k)^{-1} B_k^T P_k A_k
#     P_{k+1} = A_k^T P_k A_k + Q - A_k^T P_k B_k (R + B_k^T P_k B_k)^{-1} B_k^T P_k A_k
#
# ``riccati_step`` is one step of it, batched over any leading axes; the time-varying LQR controller
# of the outer loop uses it, so the controller and ``riccati_recursion`` give identical numbers.
# Shapes: n states, m inputs; A (n, n), B (n, m), Q (n, n), R (m, m), K (m, n), P (n, n).

from __future__ import annotations

import numpy as np
import scipy.linalg

from admittance_bench.errors import invalid


def _as_matrix(name: str, value: object, where: str) -> np.ndarray:
    """A finite float matrix; scalars become (1, 1)."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = arr.reshape(1, 1)
    if arr.ndim != 2:
        raise invalid(f"{where}.{name}.shape", arr.shape, "a 2-D matrix")
    if not np.all(np.isfinite(arr)):
        raise invalid(f"{where}.{name}", arr.tolist(), "finite numbers")
    return arr


def _check_weights(Q: np.ndarray, R: np.ndarray, n: int, m: int, where: str) -> None:
    if Q.shape != (n, n):
        raise invalid(f"{where}.Q.shape", Q.shape, f"({n}, {n})")
    if R.shape != (m, m):
        raise invalid(f"{where}.R.shape", R.shape, f"({m}, {m})")
    if not np.allclose(Q, Q.T) or np.linalg.eigvalsh(Q).min() < -1e-12 * max(1.0, np.abs(Q).max()):
        raise invalid(f"{where}.Q", Q.tolist(), "a symmetric positive semi-definite matrix")
    if not np.allclose(R, R.T) or np.linalg.eigvalsh(R).min() <= 0.0:
        raise invalid(f"{where}.R", R.tolist(), "a symmetric positive definite matrix")


def lqr_gain(A: np.ndarray, B: np.ndarray, R: np.ndarray, P: np.ndarray) -> np.ndarray:
    """Gain (25) K = -(R + B^T P B)^{-1} B^T P A, batched over leading axes. (..., m, n)"""
    Bt = np.swapaxes(B, -1, -2)  # (..., m, n)
    M = R + Bt @ P @ B  # (..., m, m)
    return -np.linalg.solve(M, Bt @ P @ A)


def riccati_step(
    A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, P: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """One step of (25), (27): returns (K_k, P_{k+1}) from P_k; batched over leading axes.

    A (..., n, n), B (..., n, m), Q (n, n), R (m, m), P (..., n, n) -> K (..., m, n), P (..., n, n).
    No validation (the hot path of the controllers); ``riccati_recursion`` validates.
    """
    At = np.swapaxes(A, -1, -2)
    PA = P @ A  # (..., n, n)
    PB = P @ B  # (..., n, m)
    M = R + np.swapaxes(B, -1, -2) @ PB  # (..., m, m)
    K = -np.linalg.solve(M, np.swapaxes(PB, -1, -2) @ A)  # (..., m, n)
    P_next = At @ PA + Q + (At @ PB) @ K
    P_next = 0.5 * (P_next + np.swapaxes(P_next, -1, -2))
    return K, P_next


def solve_dare(A: object, B: object, Q: object, R: object) -> tuple[np.ndarray, np.ndarray]:
    """Frozen-time LQR: stabilizing solution P of the DARE (26) and the gain K of (25).

    A (n, n), B (n, m), Q (n, n) >= 0, R (m, m) > 0 -> K (m, n), P (n, n).
    Raises ConfigError on bad shapes or when no stabilizing solution exists.
    """
    where = "solve_dare"
    A_, B_ = _as_matrix("A", A, where), _as_matrix("B", B, where)
    Q_, R_ = _as_matrix("Q", Q, where), _as_matrix("R", R, where)
    n = A_.shape[0]
    if A_.shape != (n, n):
        raise invalid(f"{where}.A.shape", A_.shape, "a square (n, n) matrix")
    if B_.shape[0] != n:
        raise invalid(f"{where}.B.shape", B_.shape, f"({n}, m)")
    m = B_.shape[1]
    _check_weights(Q_, R_, n, m, where)
    try:
        P = scipy.linalg.solve_discrete_are(A_, B_, Q_, R_)
    except (np.linalg.LinAlgError, ValueError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise invalid(
            f"{where}.A", A_.tolist(), "(A, B, Q, R) with a stabilizing solution", msg
        ) from exc
    P = 0.5 * (P + P.T)
    return lqr_gain(A_, B_, R_, P), P


def solve_dare_batched(
    A: np.ndarray, B: np.ndarray, Q: object, R: object
) -> tuple[np.ndarray, np.ndarray]:
    """``solve_dare`` over a leading run axis: A (Nb, n, n), B (Nb, n, m) -> K (Nb, m, n), P."""
    A_, B_ = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    if A_.ndim != 3 or B_.ndim != 3 or A_.shape[0] != B_.shape[0]:
        raise invalid(
            "solve_dare_batched.A.shape", (A_.shape, B_.shape), "A (Nb, n, n) and B (Nb, n, m)"
        )
    out = [solve_dare(a, b, Q, R) for a, b in zip(A_, B_, strict=True)]
    return np.stack([k for k, _ in out]), np.stack([p for _, p in out])


def riccati_recursion(
    A_seq: object, B_seq: object, Q: object, R: object, P0: object | None = None
) -> np.ndarray:
    """Time-varying LQR gains (25) along the recursion (27).

    A_seq (T, n, n), B_seq (T, n, m), Q (n, n), R (m, m), P0 (n, n) (zero by default)
    -> K_seq (T, m, n) with K_seq[k] = -(R + B_k^T P_k B_k)^{-1} B_k^T P_k A_k and P_0 = P0.
    """
    where = "riccati_recursion"
    A_s, B_s = np.asarray(A_seq, dtype=float), np.asarray(B_seq, dtype=float)
    if A_s.ndim != 3 or A_s.shape[1] != A_s.shape[2]:
        raise invalid(f"{where}.A_seq.shape", A_s.shape, "(T, n, n)")
    T, n = A_s.shape[0], A_s.shape[1]
    if B_s.ndim != 3 or B_s.shape[:2] != (T, n):
        raise invalid(f"{where}.B_seq.shape", B_s.shape, f"({T}, {n}, m)")
    if not (np.all(np.isfinite(A_s)) and np.all(np.isfinite(B_s))):
        raise invalid(f"{where}.A_seq", "non-finite", "finite A_seq and B_seq")
    m = B_s.shape[2]
    Q_, R_ = _as_matrix("Q", Q, where), _as_matrix("R", R, where)
    _check_weights(Q_, R_, n, m, where)
    P = np.zeros((n, n)) if P0 is None else _as_matrix("P0", P0, where)
    if P.shape != (n, n):
        raise invalid(f"{where}.P0.shape", P.shape, f"({n}, {n})")
    K_seq = np.empty((T, m, n))
    for k in range(T):
        K_seq[k], P = riccati_step(A_s[k], B_s[k], Q_, R_, P)
    return K_seq


def dare_doubling(
    A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, tol: float = 1e-13, iters: int = 60
) -> tuple[np.ndarray, np.ndarray]:
    """Stabilizing DARE (26) solution by the structure-preserving doubling algorithm, batched.

    A (..., n, n), B (..., n, m), Q (n, n), R (m, m) -> (K (..., m, n), P (..., n, n)); the same
    P as ``solve_dare`` for stabilizable (A, B) and detectable (A, Q), in a few array operations
    over all leading axes (quadratic convergence). Iterates, with G = B R^-1 B^T:

        A' = A (I + G H)^-1 A,  G' = G + A (I + G H)^-1 G A^T,  H' = H + A^T H (I + G H)^-1 A

    from H = Q; H converges to P. Rows that have not met ``tol`` (relative change of H) after
    ``iters`` doublings, or are not finite, give NaN.
    """
    A_k = np.array(A, dtype=float)
    B_ = np.asarray(B, dtype=float)
    n = A_k.shape[-1]
    G = B_ @ np.linalg.solve(R, np.swapaxes(B_, -1, -2))  # (..., n, n)
    H = np.broadcast_to(np.asarray(Q, dtype=float), A_k.shape).copy()
    eye = np.eye(n)
    done = np.zeros(A_k.shape[:-2], dtype=bool)
    with np.errstate(over="ignore", invalid="ignore"):  # a diverging row ends as NaN
        H, done = _doubling(A_k, G, H, eye, tol, iters)
    P = np.where((done & np.all(np.isfinite(H), axis=(-1, -2)))[..., None, None], H, np.nan)
    return lqr_gain(np.asarray(A, dtype=float), B_, np.asarray(R, dtype=float), P), P


def _doubling(
    A_k: np.ndarray, G: np.ndarray, H: np.ndarray, eye: np.ndarray, tol: float, iters: int
) -> tuple[np.ndarray, np.ndarray]:
    """The doubling iterations of ``dare_doubling``: (H, converged (...,) bool)."""
    done = np.zeros(A_k.shape[:-2], dtype=bool)
    for _ in range(iters):
        W = eye + G @ H
        WA = np.linalg.solve(W, A_k)  # (I + G H)^-1 A
        WG = np.linalg.solve(W, G)
        H_next = H + np.swapaxes(A_k, -1, -2) @ H @ WA
        G = G + A_k @ WG @ np.swapaxes(A_k, -1, -2)
        A_k = A_k @ WA
        change = np.abs(H_next - H).max(axis=(-1, -2)) / (
            np.abs(H_next).max(axis=(-1, -2)) + 1e-300
        )
        H = 0.5 * (H_next + np.swapaxes(H_next, -1, -2))
        done = change <= tol
        if np.all(done):
            break
    return H, done
