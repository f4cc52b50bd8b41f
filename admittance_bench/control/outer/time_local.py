"""Time-local fit of the critic's Q-function: H_i ~ H_N + tau D (+ tau^2 E), tau = i - N."""

from __future__ import annotations

import numpy as np

from admittance_bench.control.outer.env_row import shift_matrix


class TimeLocalSums:
    """Shifted, exponentially weighted information sums of the time-local Bellman regression.

    The Bellman regression of ``critic`` (value-iteration target (31) re-fitted to the current
    target
    P_j) with every coefficient a polynomial of order q in the sample offset tau from the newest
    sample N, exponentially weighted (``env_row`` uses the same shifted information sums):

        min_W  sum_i beta^{N-i} (r_i + chi_{i+1}^T P_j chi_{i+1} - psi_i^T W)^2,
        psi_i = phi(z_i) (x) [1, tau_i, .., tau_i^q]

    kept as M = sum beta^{N-i} psi psi^T, b = sum beta^{N-i} psi r, C = sum beta^{N-i} psi
    phi_x(chi_{i+1})^T, re-centred on every new sample by the binomial shift of the monomials. The
    fit for the target u = phi_x-coefficients of P_j is W = M^+ (b + C u); its value at tau = 0 is
    the
    Q-function of the newest sample. The map u -> W(u) is affine with the linear part M^+ C, from
    which the critic's contraction safeguard forms the fitted closed-loop Bellman operator.

    Shapes: B runs, p Q-features, nx target features, P = p (q + 1) coefficients.
    """

    def __init__(self, n_runs: int, p: int, nx: int, order: int, beta: float, rcond: float = 1e-12):
        self.p, self.order, self.beta, self.rcond = p, order, beta, rcond
        self.size = p * (order + 1)
        self.T = np.kron(np.eye(p), shift_matrix(order))  # (P, P)
        self.M = np.zeros((n_runs, self.size, self.size))
        self.b = np.zeros((n_runs, self.size))
        self.C = np.zeros((n_runs, self.size, nx))

    def add(self, phi: np.ndarray, r: np.ndarray, phi_x: np.ndarray) -> None:
        """Absorb one transition: phi (B, p), stage cost r (B,), phi_x(chi_next) (B, nx)."""
        psi = np.zeros((phi.shape[0], self.size))
        psi[:, :: self.order + 1] = phi  # tau = 0: only the constant monomial
        TM = np.einsum("ij,bjk->bik", self.T, self.M)
        self.M = (
            self.beta * np.einsum("bik,lk->bil", TM, self.T) + psi[:, :, None] * psi[:, None, :]
        )
        self.b = self.beta * np.einsum("ij,bj->bi", self.T, self.b) + psi * r[:, None]
        self.C = (
            self.beta * np.einsum("ij,bjk->bik", self.T, self.C)
            + psi[:, :, None] * phi_x[:, None, :]
        )

    def solve(self) -> tuple[np.ndarray, np.ndarray]:
        """(w0 (B, p), L (B, p, nx)): the fit at tau = 0 is w0 + L u for the target u."""
        diag = np.sqrt(np.einsum("bii->bi", self.M))
        D = np.where(diag > 0.0, diag, 1.0)  # (B, P)
        Minv = np.linalg.pinv(self.M / (D[:, :, None] * D[:, None, :]), rcond=self.rcond)
        Minv = Minv / (D[:, :, None] * D[:, None, :])  # (B, P, P)
        w = np.einsum("bij,bj->bi", Minv, self.b)[:, :: self.order + 1]
        L = np.einsum("bij,bjk->bik", Minv, self.C)[:, :: self.order + 1, :]
        return w, L
