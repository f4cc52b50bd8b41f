"""Time-local exponentially weighted least squares of the environment row x' = a x + b f."""

from __future__ import annotations

from math import comb

import numpy as np


def shift_matrix(order: int) -> np.ndarray:
    """L (q+1, q+1) with [1, t-1, .., (t-1)^q] = L [1, t, .., t^q] (binomial expansion)."""
    L = np.zeros((order + 1, order + 1))
    for j in range(order + 1):
        for i in range(j + 1):
            L[j, i] = comb(j, i) * (-1.0) ** (j - i)
    return L


class EnvRowFit:
    """Batched time-local EW least squares of x' = a(i) x + b(i) f (see module doc).

    Args:
        n_runs: B.
        order: q >= 0, the polynomial order in time.
        beta: forgetting factor 0 < beta <= 1.
        rcond: relative cut-off of the singular values of the Jacobi-scaled M (an early fit with
            too few samples is the minimum-norm one, finite).

    For the transitions (x_i, f_i) -> x_{i+1}, i <= N, fit a(i), b(i) as polynomials of order q in
    the
    sample offset tau = i - N (a local polynomial in time, centred on the newest sample N):

        min_theta  sum_i beta^{N-i} (x_{i+1} - phi_i^T theta)^2,   phi_i = [x_i, f_i] (x) [1, tau,
        ..]

    kept as the information sums M = sum beta^{N-i} phi_i phi_i^T (B, d, d) and
    c = sum beta^{N-i} phi_i x_{i+1} (B, d), d = 2 (q + 1). Advancing N by one shifts every tau by
    -1:
    a fixed linear map L of the monomials, M <- beta L M L^T, c <- beta L c, so each step costs
    O(d^3)
    whatever the history. The estimate at offset tau (0: the newest sample, 1: the next one) is
    a(tau) = sum_j theta_a,j tau^j. Order 0 is the plain exponentially weighted fit.

    Shapes: B runs; every array carries the batch axis.
    """

    def __init__(self, n_runs: int, order: int, beta: float, rcond: float = 1e-13):
        self.order, self.beta, self.rcond = order, beta, rcond
        q1 = order + 1
        self.d = 2 * q1
        self.T = np.kron(np.eye(2), shift_matrix(order))  # (d, d)
        self.M = np.zeros((n_runs, self.d, self.d))
        self.c = np.zeros((n_runs, self.d))
        self.samples = np.zeros(n_runs, dtype=int)

    def add(self, x: np.ndarray, f: np.ndarray, x_next: np.ndarray) -> None:
        """Absorb (x, f) -> x_next, each (B,), as the new newest sample."""
        phi = np.zeros((x.shape[0], self.d))  # tau = 0: only the constant monomials
        phi[:, 0], phi[:, self.order + 1] = x, f
        TM = np.einsum("ij,bjk->bik", self.T, self.M)
        self.M = (
            self.beta * np.einsum("bik,lk->bil", TM, self.T) + phi[:, :, None] * phi[:, None, :]
        )
        self.c = self.beta * np.einsum("ij,bj->bi", self.T, self.c) + phi * x_next[:, None]
        self.samples += 1

    def theta(self) -> np.ndarray:
        """Coefficients (B, d) = [a_0 .. a_q, b_0 .. b_q]."""
        diag = np.sqrt(np.einsum("bii->bi", self.M))  # (B, d)
        D = np.where(diag > 0.0, diag, 1.0)
        M = self.M / (D[:, :, None] * D[:, None, :])  # unit diagonal where there is data
        y = np.einsum("bij,bj->bi", np.linalg.pinv(M, rcond=self.rcond), self.c / D)
        return y / D

    def at(self, theta: np.ndarray, tau: float) -> tuple[np.ndarray, np.ndarray]:
        """(a, b), each (B,), at offset tau from the newest sample."""
        powers = float(tau) ** np.arange(self.order + 1)  # (q+1,)
        q1 = self.order + 1
        return theta[:, :q1] @ powers, theta[:, q1:] @ powers
