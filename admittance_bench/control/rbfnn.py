"""Adaptive RBFNN torque control on a fixed lattice: paper eqs. (61)–(63), (7)–(8).

Law (61)–(62), with one network for the whole F (Sec. IV-A):

    e_p = q_r − q,   α = q̇_r + K_p e_p,   e_v = ė_p + K_p e_p = α − q̇,   α̇ = q̈_r + K_p ė_p
    τ = F̂ + K_v e_v − τ_e,   F̂ = Ŵᵀ S(Z),   Z = [q, q̇, α, α̇] of the network's joints

Weight law (63) with σ-modification, explicit Euler over the control step dt:

    Ŵ ← Ŵ + dt · rate · (S(Z) e_vᵀ − ϱ Ŵ),   rate = Γ  (or 1/Γ with ``gain_inverse=True``)

The paper prints Γ⁻¹ in (63) and calls Γ = 0.01 "the learning rate"; both readings are offered.
τ uses the weights before this step's update. Z has 4 k entries for the k network joints
(``nn_joints``), ordered [q_j…, q̇_j…, α_j…, α̇_j…]; the network outputs all n joints, so the held
joints' gravity is learned too. Gaussian nodes (8) live in normalized coordinates
u = (Z − z_low)/(z_high − z_low) on a lattice of p points per axis of [0, 1]^L with
p^L = ``nodes_initial`` (4 per axis for one joint: 4⁴ = 256 nodes, as in the paper); the width σ
defaults to the lattice spacing. State, batched over B runs: Ŵ (B, N, n).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from admittance_bench.control import rbf, rbf_kernels
from admittance_bench.control.interfaces import InnerTelemetry
from admittance_bench.errors import invalid

PAPER_KP = (40.0, 30.0, 25.0, 30.0, 20.0, 6.0, 7.0)  # diag K_p [1/s], Sec. IV-A
PAPER_KV = (2.0, 3.0, 2.0, 2.0, 1.8, 1.5, 0.8)  # diag K_v [N m s/rad], Sec. IV-A


@dataclass(frozen=True)
class PaperGains:
    """Sec. IV-A values (Baxter's 7 arm joints, s0 s1 e0 e1 w0 w1 w2)."""

    kp: np.ndarray = field(default_factory=lambda: np.array(PAPER_KP))
    kv: np.ndarray = field(default_factory=lambda: np.array(PAPER_KV))
    learning_rate: float = 0.01  # Γ
    sigma_modification: float = 0.015  # ϱ
    initial_weight: float = 0.0  # Ŵ_0
    nodes_initial: int = 256
    prune_threshold: float = 0.1  # π of (75)


# Lattice box for Sec. IV-A's one network joint (s1, q_d = sin(t/10)): [q, q̇, α, α̇] in
# [rad, rad/s, rad/s, rad/s²]. Measured on baxter_assets/baxter.xml from the "zero" pose with
# Ŵ_0 = 0: while the arm first sags under gravity, α reaches about −23 rad/s and α̇ ±60 rad/s². A
# box that misses this transient leaves S(Z) ≈ 0 there and the network never starts learning.
DEFAULT_Z_LOW = (-1.2, -2.0, -25.0, -60.0)
DEFAULT_Z_HIGH = (1.2, 2.0, 25.0, 60.0)


def _nodes_per_dim(nodes_initial: int, dim: int) -> int:
    """p with p^dim = nodes_initial, or ConfigError."""
    if isinstance(nodes_initial, bool) or int(nodes_initial) != nodes_initial or nodes_initial < 1:
        raise invalid("inner.nodes_initial", nodes_initial, "an integer >= 1")
    p = int(round(nodes_initial ** (1.0 / dim)))
    if p**dim != nodes_initial:
        near = sorted({max(p - 1, 1) ** dim, p**dim, (p + 1) ** dim})
        raise invalid(
            "inner.nodes_initial",
            nodes_initial,
            f"p^{dim} nodes for a lattice on {dim} inputs, e.g. {near}",
        )
    return p


def paper_gains() -> PaperGains:
    """The gains and NN settings of the paper's tracking experiment (Sec. IV-A)."""
    return PaperGains()


def positive_vector(
    name: str, value: Sequence[float] | np.ndarray, n: int | None = None
) -> np.ndarray:
    """A (n,) array of positive gains, or ConfigError naming ``name``."""
    arr = np.atleast_1d(np.asarray(value, dtype=float))
    if arr.ndim != 1 or (n is not None and arr.shape != (n,)) or not np.all(arr > 0):
        want = f"({n},)" if n is not None else "(n,)"
        raise invalid(name, np.asarray(value).tolist(), f"{want} values > 0")
    return arr


def tracking_errors(
    q: np.ndarray,
    dq: np.ndarray,
    q_r: np.ndarray,
    dq_r: np.ndarray,
    ddq_r: np.ndarray,
    kp: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Eq. (61): (e_p, ė_p, α, α̇, e_v), each (B, n); kp (n,) is diag K_p [1/s]."""
    e_p = q_r - q
    de_p = dq_r - dq
    alpha = dq_r + kp * e_p
    dalpha = ddq_r + kp * de_p
    e_v = de_p + kp * e_p
    return e_p, de_p, alpha, dalpha, e_v


def _check_shapes(arrays: dict[str, np.ndarray], shape: tuple[int, int]) -> None:
    """ConfigError naming the first array whose shape is not ``shape`` (no broadcasting: the
    compiled kernels index every row)."""
    for name, value in arrays.items():
        if np.shape(value) != shape:
            raise invalid(f"{name}.shape", np.shape(value), f"{shape}")


def _rows(x: np.ndarray) -> np.ndarray:
    """(B, n) float64, C-contiguous (what the compiled law takes)."""
    return np.ascontiguousarray(x, dtype=np.float64)


class RbfnnController:
    """Conventional adaptive RBFNN controller (fixed lattice); an ``InnerController``."""

    def __init__(
        self,
        kp: Sequence[float] = PAPER_KP,
        kv: Sequence[float] = PAPER_KV,
        z_low: Sequence[float] = DEFAULT_Z_LOW,
        z_high: Sequence[float] = DEFAULT_Z_HIGH,
        nodes_initial: int = 256,
        nn_joints: Sequence[int] | Sequence[str] | None = None,
        joints: Sequence[str] | None = None,
        width: float | None = None,
        learning_rate: float = 0.01,
        gain_inverse: bool = False,
        sigma_modification: float = 0.015,
        initial_weight: float = 0.0,
    ) -> None:
        """kp (n,) [1/s], kv (n,) [N m s/rad] (default: the paper's, n = 7).

        - ``nn_joints``: the k joints whose [q, q̇, α, α̇] feed the network, as indices into the
          n joints or as names of ``joints`` (the n joint names); all n by default.
        - ``z_low``, ``z_high``: the lattice box in Z units, (4,) per quantity
          [rad, rad/s, rad/s, rad/s²] for every network joint, or (4 k,).
        - ``nodes_initial`` = p^(4 k) lattice nodes, p per axis (256 = 4⁴).
        - ``width``: σ in normalized units (default: the lattice spacing 1/(p − 1)).
        - ``learning_rate`` Γ, ``gain_inverse``, ``sigma_modification`` ϱ: weight law (63).
        - ``initial_weight``: Ŵ_0.
        """
        self.kp = positive_vector("inner.kp", kp)
        self.n = self.kp.size
        self.kv = positive_vector("inner.kv", kv, self.n)
        self.joint_names = None if joints is None else tuple(joints)
        if self.joint_names is not None and len(self.joint_names) != self.n:
            raise invalid(
                "inner.joints", list(self.joint_names), f"{self.n} names, one per inner.kp"
            )
        self.nn_joints = self._joint_indices(nn_joints)
        self.input_dim = 4 * self.nn_joints.size
        low, high = np.asarray(z_low, dtype=float), np.asarray(z_high, dtype=float)
        if low.shape == (4,) and high.shape == (4,):  # per quantity -> per network input
            low, high = np.repeat(low, self.nn_joints.size), np.repeat(high, self.nn_joints.size)
        self.z_low, self.z_high = rbf.check_bounds(low, high, self.input_dim)
        per_dim = _nodes_per_dim(nodes_initial, self.input_dim)
        self.lattice = rbf.lattice(per_dim, self.input_dim)  # (N0, L)
        self.nodes_initial = self.lattice.shape[0]
        self.spacing = rbf.lattice_spacing(per_dim, self.input_dim)
        self.width = self.spacing if width is None else float(width)
        if not self.width > 0:
            raise invalid("inner.width", width, "a width > 0")
        if not learning_rate > 0:
            raise invalid("inner.learning_rate", learning_rate, "a rate > 0")
        if not sigma_modification >= 0:
            raise invalid("inner.sigma_modification", sigma_modification, "a number >= 0")
        self.learning_rate = float(learning_rate)
        self.gain_inverse = bool(gain_inverse)
        self.rate = 1.0 / self.learning_rate if self.gain_inverse else self.learning_rate
        self.sigma_modification = float(sigma_modification)
        self.initial_weight = float(initial_weight)
        self.reset(1, 0)

    def _joint_indices(self, nn_joints: Sequence[int] | Sequence[str] | None) -> np.ndarray:
        if nn_joints is None:
            return np.arange(self.n)
        items = list(nn_joints)
        if items and all(isinstance(j, str) for j in items):
            if self.joint_names is None or not set(items) <= set(self.joint_names):
                raise invalid(
                    "inner.nn_joints", items, f"names among inner.joints={self.joint_names}"
                )
            items = [self.joint_names.index(j) for j in items]
        idx = np.asarray(items, dtype=int)
        if idx.ndim != 1 or idx.size == 0 or np.any(idx < 0) or np.any(idx >= self.n):
            raise invalid("inner.nn_joints", items, f"indices in [0, {self.n})")
        if np.unique(idx).size != idx.size:
            raise invalid("inner.nn_joints", idx.tolist(), "unique indices")
        return idx

    # --- state -------------------------------------------------------------------------------
    def capacity(self) -> int:
        """Number of node slots N_max (the lattice size for the fixed network)."""
        return self.nodes_initial

    def reset(self, n_runs: int, seed: int | np.random.SeedSequence = 0) -> None:
        """Start B = n_runs runs from Ŵ = Ŵ_0 on the lattice (deterministic: ``seed`` unused)."""
        if int(n_runs) != n_runs or n_runs < 1:
            raise invalid("n_runs", n_runs, "an integer >= 1")
        b, cap = int(n_runs), self.capacity()
        self.centres = np.zeros((b, cap, self.input_dim))  # (B, N_max, L) normalized
        self.centres[:, : self.nodes_initial] = self.lattice
        self.widths = np.full((b, cap), self.width)  # (B, N_max)
        self.active = np.zeros((b, cap), dtype=bool)  # (B, N_max)
        self.active[:, : self.nodes_initial] = True
        self.weights = np.zeros((b, cap, self.n))  # (B, N_max, n)
        self.weights[self.active] = self.initial_weight
        # the compiled kernels' groups (rbf_kernels): the node slots, updated in place, and the
        # law's constants, packed by rows
        self._net = (self.centres, self.widths, self.active, self.weights)
        self._law = (
            np.stack([self.kp, self.kv]),
            self.nn_joints,
            np.stack([self.z_low, self.z_high]),
        )
        self.estimate = np.zeros((b, self.n))  # last F̂ (B, n)
        self.regressor = np.zeros((b, cap))  # last S(Z) (B, N_max)
        self.time = 0.0

    @property
    def n_runs(self) -> int:
        return self.weights.shape[0]

    def node_count(self) -> np.ndarray:
        """Active nodes per run (B,) int."""
        return self.active.sum(axis=1)

    def telemetry(self) -> InnerTelemetry:
        """K_p, the last F-hat, the weights and the active nodes (``InnerController``)."""
        return InnerTelemetry(self.kp, self.estimate, self.weights, self.node_count())

    # --- the law -----------------------------------------------------------------------------
    def network_step(self, z: np.ndarray, e_v: np.ndarray, dt: float) -> np.ndarray:
        """F̂ = Ŵᵀ S(Z) (B, n) with the current weights, then one Euler step of (63) over dt [s]:
        Ŵ ← (1 − dt rate ϱ) Ŵ + dt rate S(Z) e_vᵀ (compiled: ``rbf_kernels.network_step``)."""
        _check_shapes({"z": z}, (self.n_runs, self.input_dim))
        _check_shapes({"e_v": e_v}, (self.n_runs, self.n))
        u = rbf.normalize(z, self.z_low, self.z_high)
        b, cap = self.weights.shape[:2]
        f_hat, s, d2 = np.empty((b, self.n)), np.empty((b, cap)), np.empty((b, cap))
        step = dt * self.rate
        decay = 1.0 - step * self.sigma_modification if self.sigma_modification else 1.0
        rbf_kernels.network_step(
            np.ascontiguousarray(u, dtype=float), np.ascontiguousarray(e_v, dtype=float),
            self._net, step, decay, (f_hat, s, d2),
        )  # fmt: skip
        self.estimate, self.regressor = f_hat, s
        self.time += dt
        self._after_update(u, s, d2, dt)
        return f_hat

    def _after_update(self, u: np.ndarray, s: np.ndarray, d2: np.ndarray, dt: float) -> None:
        """Structure adaptation hook (PRBFNN), given this step's u (B, L), S (B, N_max) and
        squared distances (B, N_max) (inf in free slots); the fixed lattice does nothing."""

    def torque(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        q_r: np.ndarray,
        dq_r: np.ndarray,
        ddq_r: np.ndarray,
        tau_e: np.ndarray,
        dt: float,
    ) -> np.ndarray:
        """τ = F̂ + K_v e_v − τ_e (62) [N m] (B, n); then the weights learn over dt [s] (63).

        Compiled (``rbf_kernels.torque_step``): (61), Z, ``network_step`` and (62) in one pass;
        ``tracking_errors`` is (61) in numpy."""
        if not dt > 0:
            raise invalid("dt", dt, "a control period > 0 [s]")
        arrays = {"q": q, "dq": dq, "q_r": q_r, "dq_r": dq_r, "ddq_r": ddq_r, "tau_e": tau_e}
        _check_shapes(arrays, (self.n_runs, self.n))  # the compiled law reads them unchecked
        b, cap = self.weights.shape[:2]
        tau, f_hat, e_v = np.empty((b, self.n)), np.empty((b, self.n)), np.empty((b, self.n))
        s, d2, u = np.empty((b, cap)), np.empty((b, cap)), np.empty((b, self.input_dim))
        step = dt * self.rate
        decay = 1.0 - step * self.sigma_modification if self.sigma_modification else 1.0
        rbf_kernels.torque_step(
            (_rows(q), _rows(dq), _rows(q_r), _rows(dq_r), _rows(ddq_r), _rows(tau_e)),
            self._law, self._net, step, decay, (tau, e_v, u, f_hat, s, d2),
        )  # fmt: skip
        self.estimate, self.regressor = f_hat, s
        self.time += dt
        self._after_update(u, s, d2, dt)
        return tau

    def diagnostics(self) -> dict[str, Any]:
        """Per-run values are (B,) arrays."""
        count = self.node_count()
        return {
            "nodes_initial": self.nodes_initial,
            "nodes_final": count,
            "nodes_added": np.zeros(self.n_runs, dtype=int),
            "nodes_pruned": np.zeros(self.n_runs, dtype=int),
            "weight_norm": np.sqrt(np.einsum("bij,bij->b", self.weights, self.weights)),
        }
