"""Plausibility checks for a learned admittance gain, without knowing the environment.

- ``psd_part``: the positive semi-definite part of a symmetric P (eigenvalues clipped at 0): the
  value of any policy under a cost with S_bar >= 0, R > 0 is PSD, so an indefinite fitted P is a
  fitting error, not information; the critic's value-iteration target uses the PSD part.
- ``TransitionStats``: exponentially weighted sums of the observed transitions, from which a
  least-squares estimate of the closed loop chi' = (A + B iota) chi is formed *only to veto* a gain
  (spectral radius >= ``rho_max``); the gain itself still comes from the Q-function alone.

Shapes: B runs, n states, m inputs, d = n + m.
"""

from __future__ import annotations

import numpy as np


def psd_part(P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(P_+ (B, n, n), clipped (B,) bool): P with its negative eigenvalues set to zero."""
    lam, V = np.linalg.eigh(P)  # (B, n), (B, n, n)
    clipped = lam[:, 0] < 0.0
    lam = np.maximum(lam, 0.0)
    P_plus = (V * lam[:, None, :]) @ np.ascontiguousarray(np.swapaxes(V, 1, 2))
    return 0.5 * (P_plus + np.swapaxes(P_plus, 1, 2)), clipped


class TransitionStats:
    """M = sum beta^{N-i} z_i z_i^T (B, d, d) and C = sum beta^{N-i} z_i chi_{i+1}^T (B, d, n)."""

    def __init__(self, n_runs: int, n: int, m: int, beta: float, ridge: float = 1e-9):
        d = n + m
        self.n, self.beta, self.ridge = n, beta, ridge
        self.M = np.zeros((n_runs, d, d))
        self.C = np.zeros((n_runs, d, n))

    def add(self, z: np.ndarray, chi_next: np.ndarray) -> None:
        self.M = self.beta * self.M + z[:, :, None] * z[:, None, :]
        self.C = self.beta * self.C + z[:, :, None] * chi_next[:, None, :]

    def closed_loop_radius(self, iota: np.ndarray) -> np.ndarray:
        """Spectral radius (B,) of A_hat + B_hat iota; [A_hat B_hat] = ridge LS fit of the data."""
        d = self.M.shape[1]
        scale = np.trace(self.M, axis1=1, axis2=2) / d + 1.0  # (B,)
        M = self.M + (self.ridge * scale)[:, None, None] * np.eye(d)
        theta = np.linalg.solve(M, self.C)  # (B, d, n) = [A B]^T
        A_hat = np.ascontiguousarray(np.swapaxes(theta[:, : self.n, :], 1, 2))
        B_hat = np.ascontiguousarray(np.swapaxes(theta[:, self.n :, :], 1, 2))
        A_cl = A_hat + B_hat @ iota
        ok = np.all(np.isfinite(A_cl), axis=(1, 2))
        radius = np.abs(np.linalg.eigvals(np.where(ok[:, None, None], A_cl, 0.0))).max(axis=1)
        return np.where(ok, radius, np.inf)
