"""Adaptive RBFNN torque control on a fixed lattice: paper eqs. (61)–(63), (7)–(8)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from admittance_bench.control import rbf, rbf_kernels
from admittance_bench.control.interfaces import InnerTelemetry
from admittance_bench.control.ranges import Range, arguments, whole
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
NODES = Range(lambda v: whole(v) and v >= 1, "an integer >= 1")
NETWORKS = ("shared", "per_joint")  # one network on all nn_joints, or one per joint


def _nodes_per_dim(nodes_initial: int, dim: int, key: str = "inner.nodes_initial") -> int:
    """p with p^dim = nodes_initial, or ConfigError naming ``key``."""
    NODES.check(key, nodes_initial)
    p = int(round(nodes_initial ** (1.0 / dim)))
    if p**dim != nodes_initial:
        near = sorted({max(p - 1, 1) ** dim, p**dim, (p + 1) ** dim})
        raise invalid(
            key,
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


def _boxes(
    z_low: Any, z_high: Any, n: int, nn_joints: np.ndarray, per_joint: bool, input_dim: int
) -> tuple[np.ndarray, np.ndarray]:
    """The lattice boxes: (L,) each (``shared``), or (k, 4), a row per network joint."""
    try:
        low, high = np.asarray(z_low, dtype=float), np.asarray(z_high, dtype=float)
    except (TypeError, ValueError):
        raise invalid(
            "inner.z_low", (z_low, z_high), "numbers, (4,) or (n, 4) (z_low, z_high shown)"
        ) from None
    k = nn_joints.size
    if low.shape == (n, 4) and high.shape == (n, 4):  # a row per joint
        low, high = low[nn_joints], high[nn_joints]  # (k, 4)
    elif low.shape == (4,) and high.shape == (4,):  # per quantity, for every joint
        low, high = np.tile(low, (k, 1)), np.tile(high, (k, 1))
    elif per_joint:
        raise invalid("z_low.shape", (low.shape, high.shape), f"(4,) or ({n}, 4) for each")
    if per_joint:
        flat = rbf.check_bounds(low.ravel(), high.ravel(), 4 * k)
        return flat[0].reshape(k, 4), flat[1].reshape(k, 4)
    if low.ndim == 2:  # (k, 4) -> [q_j..., q̇_j..., α_j..., α̇_j...]
        low, high = low.T.ravel(), high.T.ravel()
    return rbf.check_bounds(low, high, input_dim)


def _joint_indices(
    nn_joints: Sequence[int] | Sequence[str] | None, n: int, joint_names: tuple[str, ...] | None
) -> np.ndarray:
    """The network joints as indices into the n joints (names looked up in ``joint_names``)."""
    if nn_joints is None:
        return np.arange(n)
    items = list(nn_joints)
    if items and all(isinstance(j, str) for j in items):
        if joint_names is None or not set(items) <= set(joint_names):
            raise invalid("inner.nn_joints", items, f"names among inner.joints={joint_names}")
        items = [joint_names.index(j) for j in items]
    idx = np.asarray(items, dtype=int)
    if idx.ndim != 1 or idx.size == 0 or np.any(idx < 0) or np.any(idx >= n):
        raise invalid("inner.nn_joints", items, f"indices in [0, {n})")
    if np.unique(idx).size != idx.size:
        raise invalid("inner.nn_joints", idx.tolist(), "unique indices")
    return idx


class RbfnnController:
    """Conventional adaptive RBFNN controller (fixed lattice); an ``InnerController``.

    Law (61)–(62), with one network for the whole F (Sec. IV-A):

        e_p = q_r − q,   α = q̇_r + K_p e_p,   e_v = ė_p + K_p e_p = α − q̇,   α̇ = q̈_r + K_p ė_p
        τ = F̂ + K_v e_v − τ_e,   F̂ = Ŵᵀ S(Z),   Z = [q, q̇, α, α̇] of the network's joints

    Weight law (63) with σ-modification, explicit Euler over the control step dt:

        Ŵ ← Ŵ + dt · rate · (S(Z) e_vᵀ − ϱ Ŵ),   rate = Γ  (or 1/Γ with ``gain_inverse=True``)

    The paper prints Γ⁻¹ in (63) and calls Γ = 0.01 "the learning rate"; both readings are offered.
    τ uses the weights before this step's update. Z has 4 k entries for the k network joints
    (``nn_joints``), ordered [q_j…, q̇_j…, α_j…, α̇_j…]; the network outputs all n joints, so the
    held
    joints' gravity is learned too. Gaussian nodes (8) live in normalized coordinates
    u = (Z − z_low)/(z_high − z_low) on a lattice of p points per axis of [0, 1]^L with
    p^L = ``nodes_initial`` (4 per axis for one joint: 4⁴ = 256 nodes, as in the paper); the width σ
    defaults to the lattice spacing. State, batched over B runs: Ŵ (B, N, n).

    ``networks="per_joint"`` instead gives each of the k network joints a network of its own:
    network i reads Z_i = [q_i, q̇_i, α_i, α̇_i] (L = 4, in its own lattice box), learns from e_v,i
    alone and outputs F̂_i only; the joints without a network get F̂ = 0 (PD on e_v). Each network
    has
    ``nodes_per_joint`` = p⁴ nodes (81 by default: 3 per axis); the k networks of a run are
    independent, so they compute what k one-joint networks compute, joint by joint, and with one
    joint (and as many nodes) F̂_i is the shared network's F̂_i to the bit. State: the R = B k
    networks in rows r = b k + c (``centres`` (R, N, 4), Ŵ (R, N, 1)).
    """

    RANGES: ClassVar[dict[str, Range]] = {"nodes_initial": NODES}
    # the settings ``check_parameters`` derives from the constructor's parameters
    kp: np.ndarray
    n: int
    kv: np.ndarray
    joint_names: tuple[str, ...] | None
    nn_joints: np.ndarray
    networks: str
    per_joint: bool
    n_networks: int
    input_dim: int
    z_low: np.ndarray
    z_high: np.ndarray
    lattice: np.ndarray
    nodes_initial: int
    spacing: float
    width: float
    learning_rate: float
    gain_inverse: bool
    rate: float
    sigma_modification: float
    initial_weight: float

    def __init__(
        self,
        kp: Sequence[float] = PAPER_KP,
        kv: Sequence[float] = PAPER_KV,
        z_low: Sequence[float] | Sequence[Sequence[float]] = DEFAULT_Z_LOW,
        z_high: Sequence[float] | Sequence[Sequence[float]] = DEFAULT_Z_HIGH,
        nodes_initial: int = 256,
        nn_joints: Sequence[int] | Sequence[str] | None = None,
        joints: Sequence[str] | None = None,
        width: float | None = None,
        learning_rate: float = 0.01,
        gain_inverse: bool = False,
        sigma_modification: float = 0.015,
        initial_weight: float = 0.0,
        networks: str = "shared",
        nodes_per_joint: int = 81,
    ) -> None:
        """kp (n,) [1/s], kv (n,) [N m s/rad] (default: the paper's, n = 7).

        - ``nn_joints``: the k joints whose [q, q̇, α, α̇] feed the network, as indices into the
          n joints or as names of ``joints`` (the n joint names); all n by default.
        - ``z_low``, ``z_high``: the lattice box in Z units, (4,) per quantity
          [rad, rad/s, rad/s, rad/s²] for every network joint, (n, 4) one row per joint (the
          rows of ``nn_joints`` are used), or (4 k,) (``shared`` only).
        - ``networks``: ``shared`` (one network on the 4 k inputs of all ``nn_joints``, output
          all n joints) or ``per_joint`` (one network per network joint on its own 4 inputs).
        - ``nodes_initial`` = p^(4 k) lattice nodes of the ``shared`` network, p per axis
          (256 = 4⁴ for one joint); ``nodes_per_joint`` = p⁴ nodes of each ``per_joint``
          network (81 = 3⁴).
        - ``width``: σ in normalized units (default: the lattice spacing 1/(p − 1)).
        - ``learning_rate`` Γ, ``gain_inverse``, ``sigma_modification`` ϱ: weight law (63).
        - ``initial_weight``: Ŵ_0.
        """
        params = {k: v for k, v in locals().items() if k != "self"}
        vars(self).update(self.check_parameters(**params))
        self.reset(1, 0)

    @classmethod
    def check_parameters(cls, **params: Any) -> dict[str, Any]:
        """The constructor's settings from its parameters, or the ``ConfigError`` of the first bad
        one; the check before a run calls it without building the controller (it derives the
        lattice, at most ``rbf.MAX_LATTICE_NODES`` nodes, but allocates no network)."""
        return cls._settings(arguments(cls, params))

    @classmethod
    def _settings(cls, p: dict[str, Any]) -> dict[str, Any]:
        """The settings of the law and the lattice from the arguments ``p`` (all of them)."""
        kp = positive_vector("inner.kp", p["kp"])
        n = kp.size
        kv = positive_vector("inner.kv", p["kv"], n)
        joint_names = None if p["joints"] is None else tuple(p["joints"])
        if joint_names is not None and len(joint_names) != n:
            raise invalid("inner.joints", list(joint_names), f"{n} names, one per inner.kp")
        nn_joints = _joint_indices(p["nn_joints"], n, joint_names)
        networks = p["networks"]
        if networks not in NETWORKS:
            raise invalid("inner.networks", networks, " or ".join(NETWORKS))
        per_joint = networks == "per_joint"
        k = nn_joints.size
        input_dim = 4 if per_joint else 4 * k
        z_low, z_high = _boxes(p["z_low"], p["z_high"], n, nn_joints, per_joint, input_dim)
        if per_joint:
            per_dim = _nodes_per_dim(p["nodes_per_joint"], 4, "inner.nodes_per_joint")
        else:
            per_dim = _nodes_per_dim(p["nodes_initial"], input_dim)
        lattice = rbf.lattice(per_dim, input_dim)  # (N0, L)
        spacing = rbf.lattice_spacing(per_dim, input_dim)
        width = spacing if p["width"] is None else float(p["width"])
        if not width > 0:
            raise invalid("inner.width", p["width"], "a width > 0")
        learning_rate, sigma_modification = p["learning_rate"], p["sigma_modification"]
        if not learning_rate > 0:
            raise invalid("inner.learning_rate", learning_rate, "a rate > 0")
        if not sigma_modification >= 0:
            raise invalid("inner.sigma_modification", sigma_modification, "a number >= 0")
        gain_inverse = bool(p["gain_inverse"])
        return {
            "kp": kp, "n": n, "kv": kv, "joint_names": joint_names, "nn_joints": nn_joints,
            "networks": str(networks), "per_joint": per_joint,
            "n_networks": k if per_joint else 1,  # networks per run
            "input_dim": input_dim, "z_low": z_low, "z_high": z_high, "lattice": lattice,
            "nodes_initial": lattice.shape[0], "spacing": spacing, "width": width,
            "learning_rate": float(learning_rate), "gain_inverse": gain_inverse,
            "rate": 1.0 / float(learning_rate) if gain_inverse else float(learning_rate),
            "sigma_modification": float(sigma_modification),
            "initial_weight": float(p["initial_weight"]),
        }  # fmt: skip

    # --- state -------------------------------------------------------------------------------
    def capacity(self) -> int:
        """Number of node slots N_max per network (the lattice size for the fixed network)."""
        return self.nodes_initial

    def reset(self, n_runs: int, seed: int | np.random.SeedSequence = 0) -> None:
        """Start B = n_runs runs from Ŵ = Ŵ_0 on the lattice (deterministic: ``seed`` unused)."""
        if int(n_runs) != n_runs or n_runs < 1:
            raise invalid("n_runs", n_runs, "an integer >= 1")
        self._n_runs, cap = int(n_runs), self.capacity()
        r = self._n_runs * self.n_networks  # network rows R: B (shared) or B k (per joint)
        self.centres = np.zeros((r, cap, self.input_dim))  # (R, N_max, L) normalized
        self.centres[:, : self.nodes_initial] = self.lattice
        self.widths = np.full((r, cap), self.width)  # (R, N_max)
        self.active = np.zeros((r, cap), dtype=bool)  # (R, N_max)
        self.active[:, : self.nodes_initial] = True
        self.weights = np.zeros((r, cap, 1 if self.per_joint else self.n))  # (R, N_max, n or 1)
        self.weights[self.active] = self.initial_weight
        # the compiled kernels' groups (rbf_kernels): the node slots, updated in place, and the
        # law's constants, packed by rows
        self._net = (self.centres, self.widths, self.active, self.weights)
        self._law = (
            np.stack([self.kp, self.kv]),
            self.nn_joints,
            np.stack([self.z_low, self.z_high]),
        )
        self.estimate = np.zeros((self._n_runs, self.n))  # last F̂ (B, n)
        self.regressor = np.zeros((r, cap))  # last S(Z) (R, N_max)
        self.time = 0.0

    @property
    def n_runs(self) -> int:
        return self._n_runs

    def per_network(self, a: np.ndarray) -> np.ndarray:
        """A per-row array (R, ...) as (B, networks per run, ...) (a view)."""
        return a.reshape(self._n_runs, self.n_networks, *a.shape[1:])

    def node_count(self) -> np.ndarray:
        """Active nodes per run, all its networks together (B,) int."""
        if not self.per_joint:
            return self.active.sum(axis=1)
        return self.per_network(self.active).sum(axis=(1, 2))

    def joint_weights(self) -> np.ndarray:
        """Ŵ as (B, N_max, n): column i holds the weights of joint i's output (the shared
        network's, or joint i's own network's; zeros for a joint without one)."""
        if not self.per_joint:
            return self.weights
        out = np.zeros((self._n_runs, self.weights.shape[1], self.n))
        out[:, :, self.nn_joints] = self.per_network(self.weights[:, :, 0]).transpose(0, 2, 1)
        return out

    def telemetry(self) -> InnerTelemetry:
        """K_p, the last F-hat, the weights (B, N_max, n) and the active nodes (B,)
        (``InnerController``)."""
        return InnerTelemetry(self.kp, self.estimate, self.joint_weights(), self.node_count())

    # --- the law -----------------------------------------------------------------------------
    def network_step(self, z: np.ndarray, e_v: np.ndarray, dt: float) -> np.ndarray:
        """F̂ = Ŵᵀ S(Z) (B, n) with the current weights, then one Euler step of (63) over dt [s]:
        Ŵ ← (1 − dt rate ϱ) Ŵ + dt rate S(Z) e_vᵀ (compiled: ``rbf_kernels.network_step``).

        z (B, L) (``shared``) or (B, k, 4) (``per_joint``: row c is Z of ``nn_joints[c]``)."""
        k = self.nn_joints.size
        want = (self.n_runs, k, 4) if self.per_joint else (self.n_runs, self.input_dim)
        if np.shape(z) != want:
            raise invalid("z.shape", np.shape(z), f"{want}")
        _check_shapes({"e_v": e_v}, (self.n_runs, self.n))
        u = rbf.normalize(z, self.z_low, self.z_high).reshape(-1, self.input_dim)  # (R, L)
        e_net = e_v[:, self.nn_joints].reshape(-1, 1) if self.per_joint else e_v  # (R, outputs)
        r, cap, outputs = self.weights.shape
        f_net, s, d2 = np.empty((r, outputs)), np.empty((r, cap)), np.empty((r, cap))
        step = dt * self.rate
        decay = 1.0 - step * self.sigma_modification if self.sigma_modification else 1.0
        rbf_kernels.network_step(
            np.ascontiguousarray(u, dtype=float), np.ascontiguousarray(e_net, dtype=float),
            self._net, step, decay, (f_net, s, d2),
        )  # fmt: skip
        f_hat = f_net
        if self.per_joint:
            f_hat = np.zeros((self.n_runs, self.n))
            f_hat[:, self.nn_joints] = f_net.reshape(self.n_runs, k)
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
        shape = (self.n_runs, self.n)
        c, f = np.ascontiguousarray, np.float64  # (B, n) float64 rows, as the compiled law reads
        arm = (c(q, f), c(dq, f), c(q_r, f), c(dq_r, f), c(ddq_r, f), c(tau_e, f))
        for row in arm:  # the compiled law reads them unchecked; a wrong shape is named
            if row.shape != shape:
                arrays = dict(q=q, dq=dq, q_r=q_r, dq_r=dq_r, ddq_r=ddq_r, tau_e=tau_e)
                _check_shapes(arrays, shape)
        b, (r, cap) = self.n_runs, self.widths.shape
        tau, f_hat, e_v = np.empty((b, self.n)), np.empty((b, self.n)), np.empty((b, self.n))
        s, d2, u = np.empty((r, cap)), np.empty((r, cap)), np.empty((r, self.input_dim))
        step = dt * self.rate
        decay = 1.0 - step * self.sigma_modification if self.sigma_modification else 1.0
        if self.per_joint:
            out = (tau, e_v, u, f_hat, s, d2, np.empty((r, 1)), np.empty((r, 1)))
            self._joint_step(arm, step, decay, out, dt)
            self.estimate, self.regressor = f_hat, s
            self.time += dt
            return tau
        rbf_kernels.torque_step(arm, self._law, self._net, step, decay, (tau, e_v, u, f_hat, s, d2))
        self.estimate, self.regressor = f_hat, s
        self.time += dt
        self._after_update(u, s, d2, dt)
        return tau

    def _joint_step(self, arm: tuple, step: float, decay: float, out: tuple, dt: float) -> None:
        """The per-joint law over all rows (compiled), then the structure step; ``out`` =
        (τ, e_v, u, f_hat, s, d2, e_net, f_net) of ``rbf_kernels.joint_torque_step``."""
        rbf_kernels.joint_torque_step(arm, self._law, self._net, step, decay, out)
        self._after_update(out[2], out[4], out[5], dt)

    def diagnostics(self) -> dict[str, Any]:
        """Per-run values are (B,) arrays, over all the run's networks (``nodes_initial``: the
        lattice nodes of all of them)."""
        count = self.node_count()
        w = self.weights
        if self.per_joint:
            w = self.per_network(w[:, :, 0])  # (B, k, N_max)
        return {
            "nodes_initial": self.nodes_initial * self.n_networks,
            "nodes_final": count,
            "nodes_added": np.zeros(self.n_runs, dtype=int),
            "nodes_pruned": np.zeros(self.n_runs, dtype=int),
            "weight_norm": np.sqrt(np.einsum("bij,bij->b", w, w)),
        }
