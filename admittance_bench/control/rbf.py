"""Gaussian RBF node sets and activations, paper eq. (8), batched over runs."""

# A node set is a fixed-capacity padded array so that runs whose node sets differ (PRBFNN) stay
# array-shaped:
#
# - ``centres``  θ_i  (B, N_max, L)
# - ``widths``   σ_i  (B, N_max)
# - ``active``        (B, N_max) bool: inactive slots have activation 0 and are ignored
#
# Activation (8), exactly as printed:  S_i(Z) = exp(−‖Z − θ_i‖² / σ_i²)   (no factor 2).
#
# The networks of this package evaluate (8) in normalized input coordinates
# u = (Z − z_low) / (z_high − z_low) ∈ [0, 1]^L (``normalize``), so that one isotropic width serves
# inputs of different units ([rad], [rad/s], [rad/s²]).

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from admittance_bench.errors import invalid

MAX_LATTICE_NODES = 200_000


def lattice(nodes_per_dim: int | Sequence[int], dim: int | None = None) -> np.ndarray:
    """Centres of a regular lattice on [0, 1]^L: ``nodes_per_dim`` points per axis (p = 1 gives
    the point 0.5). Returns (Π p_l, L), the last axis varying fastest."""
    per = np.atleast_1d(np.asarray(nodes_per_dim))
    if dim is not None:
        per = np.broadcast_to(per, (dim,))
    if per.ndim != 1 or per.size == 0 or not np.all(per >= 1) or not np.all(per == per.astype(int)):
        raise invalid("nodes_per_dim", nodes_per_dim, "integers >= 1")
    total = int(np.prod(per.astype(float)))
    if total > MAX_LATTICE_NODES:
        raise invalid(
            "nodes_per_dim",
            per.tolist(),
            f"at most {MAX_LATTICE_NODES} lattice nodes",
            f"{total} lattice nodes",
        )
    axes = [np.linspace(0.0, 1.0, int(p)) if p > 1 else np.array([0.5]) for p in per]
    grid = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.ravel() for g in grid], axis=-1)


def lattice_spacing(nodes_per_dim: int | Sequence[int], dim: int) -> float:
    """Smallest distance between neighbouring lattice points on [0, 1]^L (1 if every p = 1)."""
    per = np.broadcast_to(np.atleast_1d(np.asarray(nodes_per_dim)), (dim,))
    gaps = [1.0 / (p - 1) for p in per if p > 1]
    return min(gaps) if gaps else 1.0


def normalize(z: np.ndarray, z_low: np.ndarray, z_high: np.ndarray) -> np.ndarray:
    """u = (Z − z_low) / (z_high − z_low); Z (..., L), bounds (L,)."""
    return (z - z_low) / (z_high - z_low)


def squared_distances(u: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """‖u_b − θ_bi‖² for u (B, L) and centres (B, N, L) or (N, L). Returns (B, N)."""
    diff = u[:, None, :] - centres
    return np.einsum("bnl,bnl->bn", diff, diff)


def activations(
    u: np.ndarray, centres: np.ndarray, widths: np.ndarray, active: np.ndarray | None = None
) -> np.ndarray:
    """Regressor S(u) of eq. (8): exp(−‖u − θ_i‖² / σ_i²), zero in inactive slots.

    u (B, L); centres (B, N, L) or (N, L); widths broadcastable to (B, N); active (B, N) or None.
    Returns (B, N).
    """
    s = np.exp(-squared_distances(u, centres) / np.square(widths))
    if active is not None:
        s = np.where(active, s, 0.0)
    return s


def check_bounds(
    z_low: Sequence[float] | np.ndarray, z_high: Sequence[float] | np.ndarray, dim: int
) -> tuple[np.ndarray, np.ndarray]:
    """Validate the lattice box: (L,) arrays with z_low < z_high, finite."""
    low = np.asarray(z_low, dtype=float)
    high = np.asarray(z_high, dtype=float)
    if low.shape != (dim,) or high.shape != (dim,):
        raise invalid("z_low.shape", (low.shape, high.shape), f"({dim},) for z_low and z_high")
    if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high)) and np.all(low < high)):
        raise invalid(
            "z_low", (low.tolist(), high.tolist()), "finite z_low < z_high (z_low, z_high shown)"
        )
    return low, high
