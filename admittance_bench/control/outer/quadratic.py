"""Quadratic basis of the Q-function: z^T H z = W^T phi(z) on the unique terms z_i z_j, i <= j.

The paper writes the basis as z (x) z (eq. (37)); the Kronecker product repeats every cross term,
which makes the least-squares problem singular, so we keep the d (d + 1) / 2 unique terms:
phi_ij = z_i z_j and W_ii = H_ii, W_ij = 2 H_ij (i < j).
"""

from __future__ import annotations

import numpy as np


class QuadraticBasis:
    """The unique quadratic monomials of a d-vector; everything batched over a leading axis."""

    def __init__(self, dim: int):
        self.dim = dim
        self.rows, self.cols = np.triu_indices(dim)
        self.size = self.rows.size
        self._scale = np.where(self.rows == self.cols, 1.0, 2.0)  # (p,)

    def features(self, z: np.ndarray) -> np.ndarray:
        """phi(z) (B, p) from z (B, d), C-contiguous (fancy indexing gives Fortran order, and
        reductions over strided rows round differently for a batch than for one run)."""
        return np.ascontiguousarray(z[:, self.rows] * z[:, self.cols])

    def to_matrix(self, W: np.ndarray) -> np.ndarray:
        """Symmetric H (B, d, d) with z^T H z = W^T phi(z), from W (B, p)."""
        half = W / self._scale
        H = np.zeros((W.shape[0], self.dim, self.dim))
        H[:, self.rows, self.cols] = half
        H[:, self.cols, self.rows] = half
        return H

    def from_matrix(self, H: np.ndarray) -> np.ndarray:
        """W (B, p) of a symmetric H (B, d, d)."""
        return np.ascontiguousarray(H[:, self.rows, self.cols] * self._scale)
