"""Critic learning of the optimal admittance gain, paper Sec. III-B, Algorithm 1, eqs. (29)-(42)."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from admittance_bench.control.admittance import stage_cost
from admittance_bench.control.ewrls import check_forgetting, covariance_reset, ewrls_update
from admittance_bench.control.outer.base import GainController, exploration, gain_bound
from admittance_bench.control.outer.common import (
    check_positive,
    gain_array,
    masked_call,
    rls_settings,
    weighted_parameters,
)
from admittance_bench.control.outer.quadratic import QuadraticBasis
from admittance_bench.control.outer.safeguard import TransitionStats, psd_part
from admittance_bench.control.outer.seeding import Seed, run_seeds
from admittance_bench.control.outer.time_local import TimeLocalSums
from admittance_bench.control.ranges import FORGETTING, Range
from admittance_bench.errors import ConfigError, invalid


class CriticController(GainController):
    """Q-learning value iteration with EWRLS; implements ``OuterController``.

    Args:
        S, R: weights of the admittance cost (53) (S >= 0, R > 0); chi = [x; x_d], f scalar.
        state_weight: optional (n, n) weight on chi used instead of S_bar(S) (a generic LQR
            problem, e.g. a 2-state plant); R is then (m, m) or a scalar.
        forgetting: beta of (38)-(40), 0 < beta <= 1.
        target_window: samples per value iteration (target held, then policy improvement).
        retarget: re-fit all weighted data to the current target (see module doc).
        noise_std: std of the exploration noise e_k of (42) [N].
        noise_halflife, noise_floor: exploration schedule: the std at sample k is noise_std
            max(noise_floor, 2^(-k / noise_halflife)) (noise_halflife 0: constant, the paper's),
            so that the force settles (Fig. 15).
        K_beta, K_beta_min: reset (41): omega <- K_beta I when lambda_min(omega) <= K_beta_min.
        max_covariance: optional reset when lambda_max(omega) exceeds it (wind-up guard).
        initial_covariance: omega_0 = initial_covariance I (default K_beta).
        initial_gain: iota_0 (m, n) or (B, m, n) broadcastable (default zero).
        gain_max: largest plausible |iota| entry, for the safeguard (default
            10 sqrt(lambda_max(Q) / lambda_min(R)), from the cost weights alone).
        warmup: samples before the first policy improvement (default 2 p, p regressors): the
            first fits are rank-deficient and give arbitrary gains.
        rho_max: veto gains whose data-estimated closed loop has spectral radius >= rho_max
            (None: no such check).
        backups: value-iteration backups per target advance (re-fits to the new target; > 1
            needs ``retarget``). More than one did not track a varying environment better.
        safeguard_forgetting: forgetting factor of the data behind the rho_max check (default
            ``forgetting``).
        time_order: 0 (the paper's: one Q-function for all weighted data) or 1, 2: the
            time-local fit of ``time_local`` (H a polynomial of that order in time, valued at the
            newest sample; needs ``retarget``, no covariance reset). Its contraction safeguard:
            a target advance whose fitted closed-loop Bellman operator has spectral radius >= 1
            is refused (``contraction_rejections``).

    Model-free: it never reads A_e, B_e. Q-function Q(chi, u) = z^T H z, z = [chi; u] (33), on the
    unique quadratic terms of z (``QuadraticBasis``). Per transition (chi_k, f_k) -> chi_{k+1}:

    - value-iteration target (31): g_k = r(chi_k, f_k) + Q_j(chi_{k+1}, iota_j chi_{k+1})
      = r + chi_{k+1}^T P_j chi_{k+1}, with P_j = [I iota_j^T] H_j [I iota_j^T]^T (44), held fixed;
    - EWRLS (38)-(40) with forgetting factor beta fits W ~ vec H_{j+1}; covariance reset (41);
    - every ``target_window`` samples (after ``warmup``): policy improvement (35)
      iota = -H_uu^{-1} H_u,chi, and the target advances to j + 1 (with
      ``retarget``, advancing every sample is exact value iteration on the weighted data);
    - exploration (42): f_k = iota chi_k + e_k, e_k white Gaussian with std ``noise_std`` [N].

    ``retarget=True`` (default) keeps, beside the RLS covariance
    omega = (sum beta^{N-i} phi phi^T)^{-1}, the weighted sums b = sum beta^{N-i} phi_i r_i and
    C = sum beta^{N-i} phi_i phi_chi(chi_{i+1})^T, so that every advance of the target re-fits *all*
    weighted data to the *current* target,
    W_{j+1} = omega (b + C vec P_j): the exact EW least-squares fit of (38) with g(i) evaluated with
    Q_j, as (38) is written. With ``retarget=False`` the targets g(i) are computed once with the Q_j
    of
    their time and fed to the RLS recursion (39)-(40) as they come.

    Safeguard (the critic cannot check the true closed loop). The target advances only when the fit
    is a valid Q-function (finite, H_uu > 0); it is the PSD part of P = [I iota^T] H [I iota^T]^T
    (``target_projections`` counts clipped eigenvalues). The gain applied to the environment is the
    greedy one only if moreover max |iota| <= ``gain_max`` and, with ``rho_max`` set, the closed
    loop
    estimated from the observed transitions (``safeguard.TransitionStats``, a veto only) has
    spectral
    radius < rho_max; otherwise the last good gain is kept and ``safeguard_rejections`` counts it
    (``gain_bound_rejections`` those with an entry beyond ``gain_max``; ``samples_held_at_bound``
    the learning samples at which the applied gain is one held since such a rejection).

    Shapes: B runs, n states (chi), m inputs (f), d = n + m, p = d (d + 1) / 2 regressors.
    """

    RANGES: ClassVar[dict[str, Range]] = {"forgetting": FORGETTING}
    # the settings ``check_parameters`` derives from the constructor's parameters
    Q: np.ndarray
    R: np.ndarray
    n: int
    m: int
    beta: float
    window: int
    retarget: bool
    K_beta: float
    K_beta_min: float
    max_cov: float | None
    omega0: float
    initial_gain: np.ndarray
    gain_max: float
    basis: QuadraticBasis
    basis_x: QuadraticBasis
    warmup: int
    rho_max: float | None
    backups: int
    beta_safeguard: float
    time_order: int

    def __init__(
        self,
        S: float = 1.0,
        R: float | np.ndarray = 1.0,
        *,
        state_weight: np.ndarray | None = None,
        forgetting: float = 0.85,
        target_window: int = 1,
        retarget: bool = True,
        noise_std: float = 1.0,
        K_beta: float = 100.0,
        K_beta_min: float = 1e-8,
        max_covariance: float | None = 1e8,
        initial_covariance: float | None = None,
        initial_gain: np.ndarray | None = None,
        gain_max: float | None = None,
        warmup: int | None = None,
        rho_max: float | None = 1.0,
        backups: int = 1,
        safeguard_forgetting: float | None = None,
        time_order: int = 0,
        noise_halflife: int = 0,
        noise_floor: float = 0.0,
    ):
        self._configure(locals())

    @classmethod
    def check_parameters(cls, **params: Any) -> dict[str, Any]:
        """The constructor's settings from its parameters, or the ``ConfigError`` of the first bad
        one; the check before a run calls it without building the controller."""
        p, Q, R, n, m = weighted_parameters(cls, params)
        beta = check_forgetting(p["forgetting"], "outer.forgetting")
        target_window, retarget = p["target_window"], bool(p["retarget"])
        if not (isinstance(target_window, int | np.integer) and target_window >= 1):
            raise invalid("outer.target_window", target_window, "an integer >= 1")
        K_beta, K_beta_min, max_cov, omega0 = rls_settings(
            p["K_beta"], p["K_beta_min"], p["max_covariance"], p["initial_covariance"]
        )
        explore = exploration(p["noise_std"], p["noise_halflife"], p["noise_floor"])
        initial_gain = gain_array("outer.initial_gain", p["initial_gain"], m, n)
        gain_max = gain_bound(p["gain_max"], Q, R)
        basis, basis_x = QuadraticBasis(n + m), QuadraticBasis(n)
        warmup = 2 * basis.size if p["warmup"] is None else int(p["warmup"])
        if warmup < 0:
            raise invalid("outer.warmup", p["warmup"], "an integer >= 0")
        rho_max = p["rho_max"]
        rho_max = None if rho_max is None else check_positive("outer.rho_max", rho_max)
        backups = p["backups"]
        if not (isinstance(backups, int | np.integer) and backups >= 1):
            raise invalid("outer.backups", backups, "an integer >= 1")
        if backups > 1 and not retarget:
            raise invalid(
                "outer.backups", backups, "1 unless outer.retarget=true (re-fit to a target)"
            )
        safeguard = p["safeguard_forgetting"]
        beta_safeguard = (
            beta if safeguard is None else check_forgetting(safeguard, "outer.safeguard_forgetting")
        )
        time_order = p["time_order"]
        if not (isinstance(time_order, int | np.integer) and 0 <= time_order <= 2):
            raise ConfigError(f"outer.time_order={time_order!r} is invalid: allowed is 0, 1 or 2")
        if time_order > 0 and not retarget:
            raise ConfigError(
                f"outer.time_order={time_order!r} is invalid with outer.retarget=false: "
                "allowed is 0"
            )
        return {
            "Q": Q, "R": R, "n": n, "m": m, "beta": beta, "window": int(target_window),
            "retarget": retarget, "K_beta": K_beta, "K_beta_min": K_beta_min,
            "max_cov": max_cov, "omega0": omega0, **explore,
            "initial_gain": initial_gain, "gain_max": gain_max, "basis": basis,
            "basis_x": basis_x, "warmup": warmup, "rho_max": rho_max, "backups": int(backups),
            "beta_safeguard": beta_safeguard, "time_order": int(time_order),
        }  # fmt: skip

    # -- OuterController -------------------------------------------------------------------
    def reset(self, n_runs: int, seed: Seed) -> None:
        seeds = run_seeds(seed, n_runs)
        Bn, p, q, d = n_runs, self.basis.size, self.basis_x.size, self.n + self.m
        self.n_runs = Bn
        self.reset_noise(seeds, self.m)
        self.W = np.zeros((Bn, p, 1))
        self.omega = np.broadcast_to(self.omega0 * np.eye(p), (Bn, p, p)).copy()
        self._b = np.zeros((Bn, p))  # omega_0^{-1} W_0 + sum beta^{N-i} phi_i r_i
        self._C = np.zeros((Bn, p, q))  # sum beta^{N-i} phi_i phi_chi(chi_{i+1})^T
        self.H = np.zeros((Bn, d, d))  # H_j of the held target
        self.P = np.zeros((Bn, self.n, self.n))  # P_j (44); zero like P(0) = 0 of (27)
        self.iota = np.broadcast_to(self.initial_gain, (Bn, self.m, self.n)).copy()
        self._since = np.zeros(Bn, dtype=int)  # samples since the last improvement, per run
        self._samples = np.zeros(Bn, dtype=int)  # samples learned from, per run
        self.safeguard_rejections = np.zeros(Bn, dtype=int)
        self.covariance_resets = np.zeros(Bn, dtype=int)
        self.improvements = np.zeros(Bn, dtype=int)
        self.target_projections = np.zeros(Bn, dtype=int)
        self._transitions = TransitionStats(Bn, self.n, self.m, self.beta_safeguard)
        self.contraction_rejections = np.zeros(Bn, dtype=int)
        self.gain_bound_rejections = np.zeros(Bn, dtype=int)
        self.samples_held_at_bound = np.zeros(Bn, dtype=int)
        self._held_at_bound = np.zeros(Bn, dtype=bool)  # gain held since a bound rejection
        self._local = TimeLocalSums(Bn, p, q, self.time_order, self.beta)

    def _learn(
        self, chi: np.ndarray, f: np.ndarray, chi_next: np.ndarray, k: int,
        rows: np.ndarray | None,
    ) -> None:  # fmt: skip
        masked_call(self._fit_state(), rows, lambda: self._absorb(chi, f, chi_next))
        counted = np.ones(self.n_runs, dtype=bool) if rows is None else rows
        self._samples += counted
        self._since += counted
        due = counted & (self._since >= self.window) & (self._samples >= self.warmup)
        if due.any():
            self._since[due] = 0
            masked_call(self._policy_state(), None if due.all() else due, self._improve_all)
        self.samples_held_at_bound += counted & self._held_at_bound

    def _absorb(self, chi: np.ndarray, f: np.ndarray, chi_next: np.ndarray) -> None:
        """One transition into the fit of every row (EWRLS, weighted sums, reset (41))."""
        z = np.ascontiguousarray(np.concatenate([chi, f], axis=1))  # (B, d)
        phi = self.basis.features(z)  # (B, p)
        if self.rho_max is not None:
            self._transitions.add(z, chi_next)
        r = stage_cost(chi, f, self.Q, self.R)  # (B,)
        if self.time_order:
            self._local.add(phi, r, self.basis_x.features(chi_next))
            return
        if self.retarget:
            phi_x = self.basis_x.features(chi_next)  # (B, q)
            w_phi = np.einsum("bij,bj->bi", self.omega, phi)
            F = w_phi / (self.beta + np.einsum("bi,bi->b", phi, w_phi))[:, None]
            omega = (self.omega - F[:, :, None] * w_phi[:, None, :]) / self.beta
            self.omega = 0.5 * (omega + np.swapaxes(omega, 1, 2))
            self._b = self.beta * self._b + phi * r[:, None]
            self._C = self.beta * self._C + phi[:, :, None] * phi_x[:, None, :]
        else:
            p_next = np.einsum("bij,bj->bi", self.P, chi_next)
            g = r + np.einsum("bi,bi->b", chi_next, p_next)  # target (31)
            self.W, self.omega = ewrls_update(self.W, self.omega, phi, g[:, None], self.beta)
        self.omega, was_reset = covariance_reset(
            self.omega, self.K_beta, self.K_beta_min, self.max_cov
        )
        if np.any(was_reset):
            self.covariance_resets += was_reset
            if self.retarget:  # prior at the current fit, old data forgotten
                W_now = self._fit()
                self._b[was_reset] = W_now[was_reset] / self.K_beta
                self._C[was_reset] = 0.0

    def diagnostics(self) -> dict[str, Any]:
        out = {
            "safeguard_rejections": self.safeguard_rejections.tolist(),
            "gain_bound_rejections": self.gain_bound_rejections.tolist(),
            "samples_held_at_bound": self.samples_held_at_bound.tolist(),
            "gain_max": self.gain_max,
            "covariance_resets": self.covariance_resets.tolist(),
            "policy_improvements": self.improvements.tolist(),
            "target_projections": self.target_projections.tolist(),
            "gain_final": self.iota.reshape(self.n_runs, -1).tolist(),
        }
        if self.time_order:
            out["contraction_rejections"] = self.contraction_rejections.tolist()
        return out

    # -- internals -------------------------------------------------------------------------
    def _fit(self) -> np.ndarray:
        """Current EW least-squares estimate W (B, p) for the held target."""
        if self.time_order:
            w0, L = self._local.solve()
            return w0 + np.einsum("bpq,bq->bp", L, self.basis_x.from_matrix(self.P))
        if not self.retarget:
            return self.W[:, :, 0]
        rhs = self._b + np.einsum("bpq,bq->bp", self._C, self.basis_x.from_matrix(self.P))
        return np.einsum("bij,bj->bi", self.omega, rhs)

    def _fit_state(self) -> list[tuple[object, str]]:
        """The (B, ...) arrays a transition changes."""
        state: list[tuple[object, str]] = [(self, a) for a in ("W", "omega", "_b", "_C")]
        state += [(self, "covariance_resets"), (self._transitions, "M"), (self._transitions, "C")]
        state += [(self._local, a) for a in ("M", "b", "C")]
        return state

    def _policy_state(self) -> list[tuple[object, str]]:
        """The (B, ...) arrays a policy improvement changes."""
        own = ["P", "H", "iota", "improvements", "safeguard_rejections", "target_projections"]
        own += ["contraction_rejections", "gain_bound_rejections", "_held_at_bound"]
        return [(self, a) for a in own]

    def _improve_all(self) -> None:
        for _ in range(self.backups):
            self._improve()

    def _contracts(self, iota: np.ndarray) -> np.ndarray:
        """(B,) bool: the fitted closed-loop Bellman operator u -> phi_x of [I iota^T] H(u)
        [I iota^T]^T, linear part of the time-local fit, has spectral radius < 1."""
        _, L = self._local.solve()  # (B, p, nx)
        nx = L.shape[2]
        E = np.concatenate([np.eye(self.n)[None].repeat(self.n_runs, 0), iota], axis=1)  # (B, d, n)
        E_t = np.ascontiguousarray(np.swapaxes(E, 1, 2))
        cols = [
            self.basis_x.from_matrix(E_t @ self.basis.to_matrix(L[:, :, j]) @ E) for j in range(nx)
        ]
        op = np.stack(cols, axis=2)  # (B, nx, nx)
        ok = np.all(np.isfinite(op), axis=(1, 2))
        radius = np.abs(np.linalg.eigvals(np.where(ok[:, None, None], op, 0.0))).max(axis=1)
        return ok & (radius < 1.0)

    def _improve(self) -> None:
        """Policy improvement (35) and target advance, with the safeguard."""
        n = self.n
        H = self.basis.to_matrix(self._fit())  # (B, d, d)
        # Contiguous blocks: strided views take other summation paths for B > 1 than for B = 1.
        H_uu, H_ux = np.ascontiguousarray(H[:, n:, n:]), np.ascontiguousarray(H[:, n:, :n])
        H_xx, H_xu = np.ascontiguousarray(H[:, :n, :n]), np.ascontiguousarray(H[:, :n, n:])
        finite = np.all(np.isfinite(H), axis=(1, 2))
        H_uu_safe = np.where(finite[:, None, None], H_uu, np.eye(self.m))
        uu_pd = np.linalg.eigvalsh(H_uu_safe)[:, 0] > 0.0
        H_uu_safe = np.where(uu_pd[:, None, None], H_uu_safe, np.eye(self.m))
        iota = -np.linalg.solve(H_uu_safe, np.where(finite[:, None, None], H_ux, 0.0))
        cross = H_xu @ iota  # (B, n, n)
        iota_t = np.ascontiguousarray(np.swapaxes(iota, 1, 2))
        P = H_xx + cross + np.swapaxes(cross, 1, 2) + iota_t @ (H_uu @ iota)
        P = 0.5 * (P + np.swapaxes(P, 1, 2))
        # The value-iteration target advances whenever the fit is a valid Q-function (finite,
        # convex in u); the gain applied to the environment must also pass the plausibility
        # checks, else the last good one is kept.
        valid = finite & uu_pd
        if self.time_order:
            contracts = self._contracts(iota) | ~valid
            self.contraction_rejections += ~contracts
            valid &= contracts
        P, clipped = psd_part(np.where(valid[:, None, None], P, 0.0))
        self.target_projections += clipped & valid
        self.P = np.where(valid[:, None, None], P, self.P)
        self.H = np.where(valid[:, None, None], H, self.H)
        within = np.all(np.abs(iota) <= self.gain_max, axis=(1, 2))
        ok = valid & within
        self.gain_bound_rejections += valid & ~within
        self._held_at_bound = (self._held_at_bound | (valid & ~within)) & ~ok
        if self.rho_max is not None:
            radius = self._transitions.closed_loop_radius(np.where(ok[:, None, None], iota, 0.0))
            ok &= radius < self.rho_max
        self.iota = np.where(ok[:, None, None], iota, self.iota)
        self._held_at_bound &= ~ok
        self.improvements += ok
        self.safeguard_rejections += ~ok
