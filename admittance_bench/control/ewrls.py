"""Exponentially weighted recursive least squares, eqs. (38)-(41), batched over runs."""

# Fits W (p, o) in g ~ W^T phi, minimising the exponentially weighted squared error (38)
#
#     E_N(W) = sum_{i=1..N} beta^{N-i} |g_i - W^T phi_i|^2
#
# with the recursion (39)-(40), for B independent runs at once:
#
#     F_{k+1}     = omega_k phi_{k+1} / (beta + phi_{k+1}^T omega_k phi_{k+1})       (40)
#     W_{k+1}     = W_k + F_{k+1} (g_{k+1} - W_k^T phi_{k+1})^T                     (39)
#     omega_{k+1} = (omega_k - F_{k+1} phi_{k+1}^T omega_k) / beta                  (40)
#
# Starting from (W_0, omega_0), W_N is exactly the minimiser of
# beta^N (W - W_0)^T omega_0^{-1} (W - W_0) + E_N(W), and omega_N^{-1} = beta^N omega_0^{-1} +
# sum beta^{N-i} phi_i phi_i^T (the information form; the tests check both).
#
# Covariance reset (41): omega <- K_beta I when its smallest eigenvalue is <= K'_beta. W is kept, so
# after a reset at step r the estimate is the regularised fit of the later data with prior W_r and
# prior precision I / K_beta. An optional upper bound resets omega as well when its largest
# eigenvalue exceeds ``max_eig`` (covariance wind-up when excitation is poor, cf. Remark 1).
#
# Shapes: B runs, p regressors, o outputs: W (B, p, o), omega (B, p, p), phi (B, p), g (B, o).

from __future__ import annotations

import numpy as np

from admittance_bench.control.ranges import FORGETTING


def check_forgetting(beta: float, key: str = "forgetting") -> float:
    """Validate the forgetting factor 0 < beta <= 1."""
    return float(FORGETTING.check(key, beta))


def ewrls_update(
    W: np.ndarray, omega: np.ndarray, phi: np.ndarray, g: np.ndarray, beta: float
) -> tuple[np.ndarray, np.ndarray]:
    """One step of (39)-(40): returns (W_{k+1}, omega_{k+1}); omega is kept symmetric."""
    w_phi = np.einsum("bij,bj->bi", omega, phi)  # omega_k phi  (B, p)
    denom = beta + np.einsum("bi,bi->b", phi, w_phi)  # (B,)
    F = w_phi / denom[:, None]  # (B, p)
    err = g - np.einsum("bpo,bp->bo", W, phi)  # (B, o)
    W_next = W + F[:, :, None] * err[:, None, :]
    omega_next = (omega - F[:, :, None] * w_phi[:, None, :]) / beta
    omega_next = 0.5 * (omega_next + np.swapaxes(omega_next, 1, 2))
    return W_next, omega_next


def covariance_reset(
    omega: np.ndarray, K_beta: float, K_beta_min: float, max_eig: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Reset (41): omega <- K_beta I where lambda_min(omega) <= K'_beta (or lambda_max > max_eig).

    Returns (omega, reset) with reset (B,) boolean: which runs were reset.
    """
    bad = ~np.all(np.isfinite(omega), axis=(1, 2))  # (B,)
    eig = np.linalg.eigvalsh(np.where(bad[:, None, None], 0.0, omega))  # (B, p), ascending
    reset = bad | (eig[:, 0] <= K_beta_min)
    if max_eig is not None:
        reset |= eig[:, -1] > max_eig
    if np.any(reset):
        omega = omega.copy()
        omega[reset] = K_beta * np.eye(omega.shape[1])
    return omega, reset
