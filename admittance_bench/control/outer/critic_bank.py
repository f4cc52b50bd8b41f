"""A bank of critics over the phase of a recurring environment: experience pooled across cycles."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from admittance_bench.control.admittance import stage_cost
from admittance_bench.control.ewrls import check_forgetting
from admittance_bench.control.outer.base import GainController, exploration, gain_bound
from admittance_bench.control.outer.common import (
    check_positive,
    gain_array,
    masked_call,
    weighted_parameters,
)
from admittance_bench.control.outer.quadratic import QuadraticBasis
from admittance_bench.control.outer.safeguard import psd_part
from admittance_bench.control.outer.seeding import Seed, run_seeds
from admittance_bench.control.ranges import FORGETTING, Range
from admittance_bench.errors import ConfigError, invalid

NOMINAL_RATE = 0.05  # [rad/sample] of eq. (76) at env.rate = 1
KERNELS = ("tent", "bin")
OFFSETS = (-1, 0, 1, 2)  # expert j - source expert, for bins at least one sample wide


class CriticBankController(GainController):
    """Critic learning with one Q-function per phase of a recurring environment.

    Args:
        S, R, state_weight: the cost, as ``CriticController``.
        experts: M >= 1, the number of phases; at most the cycle length (bins >= 1 sample).
        cycle: period of recurrence of the environment [samples]; None: that of eq. (76) at
            ``rate``, 2 pi / (0.05 rate).
        rate: eq. (76)'s rate of variation relative to the paper's (``env.rate``), for the
            default ``cycle``.
        kernel: "tent" (linear interpolation in phase) or "bin" (phase bins), see module doc.
        forgetting: beta, 0 < beta <= 1, per unit of weight an expert receives.
        noise_std, noise_halflife, noise_floor: exploration (42) [N] and its schedule, as
            ``CriticController``.
        initial_gain: iota_0 of every expert, (m, n) or (B, m, n) (default zero).
        gain_max: largest plausible |iota| entry (default 10 sqrt(lambda_max(Q) / lambda_min(R))).
        warmup: samples (sum of weights) an expert needs before its fit is used (default 2 p).
        rcond: relative cut-off of the singular values in the (Jacobi-scaled) fit.

    Model-free: it never reads A_e, B_e. It is told only the period of recurrence of the environment
    (``cycle`` [samples]; eq. (76) recurs every 2 pi / (0.05 rate) samples), i.e. which regime each
    sample belongs to, not what the regime is. The phase of sample k, phi_k = M (k mod cycle) /
    cycle,
    assigns it to the M experts (``kernel``):

    - ``"tent"`` (default): to experts floor(phi_k) and floor(phi_k) + 1 (mod M) with the linear
      interpolation weights 1 - a, a (a = phi_k - floor(phi_k)); expert j is the Q-function at
      phase j;
    - ``"bin"``: to expert floor(phi_k) alone (phase bins; a piecewise-constant environment whose
      pieces are the bins is then fitted exactly).

    Each expert j holds the weighted sums of the critic's Bellman regression (``critic`` with
    ``retarget``), with the target of the time-varying value iteration: a transition at k fits
    Q_k(chi, f) = r(chi, f) + chi_{k+1}^T P_k chi_{k+1}, P_k the value of the phase of k - 1, which
    is
    the same weighted interpolation of the experts' values V_i = [I iota_i^T] H_i [I iota_i^T]^T
    (44), PSD part. That is the forward recursion (27) (P_{k+1} = min_f Q_k) run over the phases, so
    on an exactly periodic environment the experts' fixed point is the periodic limit of (27), and
    with M = 1 (or a constant environment) it is the DARE. The sums are kept per source expert
    offset, so every re-fit is the exact weighted least squares for the current values:

        W_j = M_j^+ (b_j + sum_s C_{j,s} vec V_{j - s}),
        M_j = sum w_i phi_i phi_i^T, b_j = sum w_i phi_i r_i, C_{j,s} = sum w_i w'_i phi_i phi_x^T

    (w_i the weight of sample i on expert j, w'_i that of the phase of i - 1 on expert j - s). With
    a bin at least one sample wide, s takes the values -1, 0, 1, 2. ``forgetting`` beta discounts an
    expert's sums by beta^w whenever it receives a sample of weight w (1: a periodic environment,
    nothing forgotten: every cycle adds evidence about the same regimes).

    After each transition the touched experts are re-fitted; an expert's fit becomes its Q-function
    when it is valid (finite, H_ff > 0, at least ``warmup`` weighted samples), and its gain
    iota_j = -H_ff^{-1} H_f,chi (35) when moreover max |iota_j| <= ``gain_max`` (else the expert
    keeps
    its last good gain, counted in ``safeguard_rejections``). The gain applied at k is the same
    interpolation of the experts' gains at phi_k, learned from the transitions up to k - 1.

    Shapes: B runs, M experts, n states (chi), m inputs (f), d = n + m, p = d (d + 1) / 2 features,
    q = n (n + 1) / 2 value features, S slots of source offsets.
    """

    RANGES: ClassVar[dict[str, Range]] = {"forgetting": FORGETTING}
    # the settings ``check_parameters`` derives from the constructor's parameters
    Q: np.ndarray
    R: np.ndarray
    n: int
    m: int
    cycle: float
    experts: int
    kernel: str
    beta: float
    initial_gain: np.ndarray
    gain_max: float
    basis: QuadraticBasis
    basis_x: QuadraticBasis
    warmup: float
    rcond: float
    _residues: list[int]

    def __init__(
        self,
        S: float = 1.0,
        R: float | np.ndarray = 1.0,
        *,
        state_weight: np.ndarray | None = None,
        experts: int = 32,
        cycle: float | None = None,
        rate: float = 1.0,
        kernel: str = "tent",
        forgetting: float = 1.0,
        noise_std: float = 1.0,
        noise_halflife: int = 0,
        noise_floor: float = 0.0,
        initial_gain: np.ndarray | None = None,
        gain_max: float | None = None,
        warmup: float | None = None,
        rcond: float = 1e-12,
    ):
        self._configure(locals())

    @classmethod
    def check_parameters(cls, **params: Any) -> dict[str, Any]:
        """The constructor's settings from its parameters, or the ``ConfigError`` of the first bad
        one; the check before a run calls it without building the controller."""
        p, Q, R, n, m = weighted_parameters(cls, params)
        rate_ = check_positive("outer.rate", p["rate"])
        cycle = (
            2.0 * np.pi / (NOMINAL_RATE * rate_)
            if p["cycle"] is None
            else check_positive("outer.cycle", p["cycle"])
        )
        largest, experts = int(np.floor(cycle)), p["experts"]
        if not (isinstance(experts, int | np.integer) and 1 <= experts <= max(largest, 1)):
            raise ConfigError(
                f"outer.experts={experts!r} is invalid: allowed is an integer in 1 .. "
                f"{max(largest, 1)} (phase bins at least one sample of the cycle "
                f"{cycle:g} wide)"
            )
        if p["kernel"] not in KERNELS:
            raise invalid("outer.kernel", p["kernel"], " or ".join(KERNELS))
        beta = check_forgetting(p["forgetting"], "outer.forgetting")
        explore = exploration(p["noise_std"], p["noise_halflife"], p["noise_floor"])
        initial_gain = gain_array("outer.initial_gain", p["initial_gain"], m, n)
        gain_max = gain_bound(p["gain_max"], Q, R)
        basis, basis_x = QuadraticBasis(n + m), QuadraticBasis(n)
        warmup = (
            2.0 * basis.size
            if p["warmup"] is None
            else check_positive("outer.warmup", p["warmup"], allow_zero=True)
        )
        rcond = check_positive("outer.rcond", p["rcond"])
        return {
            "Q": Q, "R": R, "n": n, "m": m, "cycle": cycle, "experts": int(experts),
            "kernel": p["kernel"], "beta": beta, **explore, "initial_gain": initial_gain,
            "gain_max": gain_max, "basis": basis, "basis_x": basis_x, "warmup": warmup,
            "rcond": rcond,
            # source-offset slots: the distinct residues of OFFSETS modulo M
            "_residues": sorted({o % int(experts) for o in OFFSETS}),
        }  # fmt: skip

    # -- phases ------------------------------------------------------------------------------
    def phase_weights(self, k: int) -> list[tuple[int, float]]:
        """[(expert, weight)] of sample k (weights > 0, summing to 1)."""
        phi = self.experts * ((k % self.cycle) / self.cycle)
        j0 = min(int(np.floor(phi)), self.experts - 1)
        if self.kernel == "bin":
            return [(j0, 1.0)]
        a = phi - j0
        out = [(j0, 1.0 - a), ((j0 + 1) % self.experts, a)]
        merged: dict[int, float] = {}
        for j, w in out:
            merged[j] = merged.get(j, 0.0) + w
        return [(j, w) for j, w in merged.items() if w > 0.0]

    # -- OuterController -------------------------------------------------------------------
    def reset(self, n_runs: int, seed: Seed) -> None:
        seeds = run_seeds(seed, n_runs)
        Bn, M, p, q, d = n_runs, self.experts, self.basis.size, self.basis_x.size, self.n + self.m
        self.n_runs = Bn
        self.reset_noise(seeds, self.m)
        self.M = np.zeros((Bn, M, p, p))
        self.b = np.zeros((Bn, M, p))
        self.C = np.zeros((Bn, M, len(self._residues), p, q))
        self.weight = np.zeros((Bn, M))  # samples an expert received (sum of weights, not decayed)
        self.H = np.zeros((Bn, M, d, d))
        self.V = np.zeros((Bn, M, self.n, self.n))  # values; zero like P(0) = 0 of (27)
        self.iota = np.broadcast_to(self.initial_gain, (Bn, self.m, self.n)).copy()
        self.expert_gain = np.broadcast_to(self.iota[:, None], (Bn, M, self.m, self.n)).copy()
        self.safeguard_rejections = np.zeros(Bn, dtype=int)
        self.improvements = np.zeros(Bn, dtype=int)
        self.target_projections = np.zeros(Bn, dtype=int)

    def admittance_gain(self, k: int) -> np.ndarray:
        out = np.zeros((self.n_runs, self.m, self.n))
        for j, w in self.phase_weights(k):
            out += w * self.expert_gain[:, j]
        return out

    def _acting_gain(self, k: int) -> np.ndarray:
        self.iota = self.admittance_gain(k)
        return self.iota

    def _learn(
        self, chi: np.ndarray, f: np.ndarray, chi_next: np.ndarray, k: int,
        rows: np.ndarray | None,
    ) -> None:  # fmt: skip
        own = ["M", "b", "C", "weight", "H", "V", "expert_gain"]
        own += ["safeguard_rejections", "improvements", "target_projections"]
        state: list[tuple[object, str]] = [(self, a) for a in own]
        masked_call(state, rows, lambda: self._absorb(chi, f, chi_next, k))

    def diagnostics(self) -> dict[str, Any]:
        return {
            "safeguard_rejections": self.safeguard_rejections.tolist(),
            "gain_bound_rejections": self.safeguard_rejections.tolist(),
            "gain_max": self.gain_max,
            "policy_improvements": self.improvements.tolist(),
            "target_projections": self.target_projections.tolist(),
            "expert_samples_min": self.weight.min(axis=1).tolist(),
            "gain_final": self.iota.reshape(self.n_runs, -1).tolist(),
        }

    # -- internals -------------------------------------------------------------------------
    def _absorb(self, chi: np.ndarray, f: np.ndarray, chi_next: np.ndarray, k: int) -> None:
        z = np.ascontiguousarray(np.concatenate([chi, f], axis=1))  # (B, d)
        phi = self.basis.features(z)  # (B, p)
        phi_x = self.basis_x.features(chi_next)  # (B, q)
        r = stage_cost(chi, f, self.Q, self.R)  # (B,)
        outer = phi[:, :, None] * phi[:, None, :]  # (B, p, p)
        cross = phi[:, :, None] * phi_x[:, None, :]  # (B, p, q)
        sources = self.phase_weights(k - 1)
        touched = self.phase_weights(k)
        for j, w in touched:
            decay = self.beta**w
            self.M[:, j] = decay * self.M[:, j] + w * outer
            self.b[:, j] = decay * self.b[:, j] + w * phi * r[:, None]
            self.C[:, j] *= decay
            for i, w_src in sources:
                slot = self._residues.index((j - i) % self.experts)
                self.C[:, j, slot] += w * w_src * cross
            self.weight[:, j] += w
        for j, _ in touched:
            self._refit(j)

    def _refit(self, j: int) -> None:
        """Re-fit expert j to the current values of its sources; accept it where valid."""
        n, Mx = self.n, self.experts
        rhs = self.b[:, j].copy()  # (B, p)
        for slot, res in enumerate(self._residues):
            u = self.basis_x.from_matrix(self.V[:, (j - res) % Mx])  # (B, q)
            rhs += np.einsum("bpq,bq->bp", self.C[:, j, slot], u)
        M = self.M[:, j]
        diag = np.sqrt(np.einsum("bii->bi", M))
        D = np.where(diag > 0.0, diag, 1.0)  # (B, p)
        Minv = np.linalg.pinv(M / (D[:, :, None] * D[:, None, :]), rcond=self.rcond)
        W = np.einsum("bij,bj->bi", Minv / (D[:, :, None] * D[:, None, :]), rhs)
        H = self.basis.to_matrix(W)  # (B, d, d)
        H_ff, H_fx = np.ascontiguousarray(H[:, n:, n:]), np.ascontiguousarray(H[:, n:, :n])
        finite = np.all(np.isfinite(H), axis=(1, 2))
        H_ff_safe = np.where(finite[:, None, None], H_ff, np.eye(self.m))
        ff_pd = np.linalg.eigvalsh(H_ff_safe)[:, 0] > 0.0
        H_ff_safe = np.where(ff_pd[:, None, None], H_ff_safe, np.eye(self.m))
        iota = -np.linalg.solve(H_ff_safe, np.where(finite[:, None, None], H_fx, 0.0))
        E = np.concatenate([np.broadcast_to(np.eye(n), (H.shape[0], n, n)), iota], axis=1)
        P = (
            np.ascontiguousarray(np.swapaxes(E, 1, 2)) @ np.where(finite[:, None, None], H, 0.0) @ E
        )  # (B, n, n)
        valid = finite & ff_pd & (self.weight[:, j] >= self.warmup)
        P, clipped = psd_part(0.5 * (P + np.swapaxes(P, 1, 2)))
        self.target_projections += clipped & valid
        self.V[:, j] = np.where(valid[:, None, None], P, self.V[:, j])
        self.H[:, j] = np.where(valid[:, None, None], H, self.H[:, j])
        ok = valid & np.all(np.abs(iota) <= self.gain_max, axis=(1, 2))
        self.expert_gain[:, j] = np.where(ok[:, None, None], iota, self.expert_gain[:, j])
        self.improvements += ok
        self.safeguard_rejections += valid & ~ok
