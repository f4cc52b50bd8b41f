"""Indirect adaptive baseline: identify the environment by least squares, then LQR on it."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from admittance_bench.control.ewrls import check_forgetting, covariance_reset, ewrls_update
from admittance_bench.control.lqr import riccati_step, solve_dare
from admittance_bench.control.outer.base import GainController, exploration
from admittance_bench.control.outer.common import (
    check_positive,
    gain_array,
    masked_call,
    rls_settings,
    weighted_parameters,
)
from admittance_bench.control.outer.env_row import EnvRowFit
from admittance_bench.control.outer.seeding import Seed, run_seeds
from admittance_bench.control.ranges import FORGETTING, Range
from admittance_bench.errors import ConfigError, invalid


class IdentifiedController(GainController):
    """Args: as ``CriticController`` (S, R, state_weight, forgetting, noise_std, K_beta,
    K_beta_min, max_covariance, initial_covariance, initial_gain, gain_max), plus
    noise_halflife, noise_floor (the exploration schedule of ``CriticController``),
    mode: "recursion" or "dare"; p_max: largest plausible |P| entry;
    regressors: "env_force", "env_row" or "full" (see module doc); time_order: polynomial
    order in time of the row's fit (0 = constant over the forgetting window; ``"full"`` needs 0).
    ``regressors="full", time_order=0, forgetting=0.75`` is the EWRLS of the whole augmented model.

    Model-free in the sense of no prior knowledge of the environment; exploration (42) keeps the
    regressors exciting. Three regressions (``regressors``):

    - ``"env_row"`` (the admittance problem chi = [x; x_d], f scalar): only the environment
      row x_{k+1} = a_k x_k + b_k f_k (4) is identified, with x_d not a regressor, by the time-local
      exponentially weighted least squares of ``env_row.EnvRowFit`` (a(i), b(i) polynomials of order
      ``time_order`` in time, forgetting ``forgetting``); G of (54) by its own scalar least squares
      x_d' = G x_d over all samples. The augmented estimate (55) is A_hat = [[a, 0], [0, G]],
      B_hat = [[b], [0]].
    - ``"env_force"`` (default): the same row solved for the force,
      f_k = alpha_k x_k + gamma_k (x_{k+1} − x_k), fitted by the same time-local least squares with
      f as the output (alpha, gamma polynomials in time); then b = 1 / gamma and
      a = 1 − alpha / gamma. For the damper-spring (4) alpha = −K and gamma = −C / T: the fit
      follows
      the stiffness and the damping themselves, which vary smoothly where B_e = −T / C does not (it
      peaks where C is smallest), and its regressors, the position and its change, stay apart where
      a stiff contact makes f nearly −K x. A fit with gamma >= 0 (no damping) gives no gain: the
      last one is kept (``safeguard_rejections``).
    - ``"full"``: chi_{k+1} = [A B] [chi_k; f_k] with the EWRLS (38)-(41) of the critic, one output
      per state (W = [A B]^T, shape (B, n + m, n)), order 0 in time; works for any (n, m) system.

    After every transition (chi_k, f_k) -> chi_{k+1} the gain applied at k + 1 comes from the
    estimate:

    - ``mode="recursion"`` (default): the forward Riccati recursion (25), (27) from P(0) = 0 on the
      estimates: P_{k+1} from (A_hat_k, B_hat_k, P_k) and the gain K_{k+1} from
      (A_hat_{k+1}, B_hat_{k+1}, P_{k+1}), where A_hat_k is the fit at the newest sample and
      A_hat_{k+1} its extrapolation one sample ahead (equal to A_hat_k for ``"full"`` and order 0);
    - ``mode="dare"``: the DARE (26) of the estimate at k + 1 (kept from the last success when it
    has
      none).

    The recursion starts once the fit has as many samples as coefficients. Safeguard: a gain that is
    not finite, has an entry beyond ``gain_max``, or whose P exceeds ``p_max`` is rejected (the
    recursion restarts from P = 0); ``safeguard_rejections`` counts it.
    """

    RANGES: ClassVar[dict[str, Range]] = {"forgetting": FORGETTING}
    # the settings ``check_parameters`` derives from the constructor's parameters
    Q: np.ndarray
    R: np.ndarray
    n: int
    m: int
    mode: str
    regressors: str
    time_order: int
    beta: float
    K_beta: float
    K_beta_min: float
    max_cov: float | None
    omega0: float
    initial_gain: np.ndarray
    gain_max: float
    p_max: float

    def __init__(
        self,
        S: float = 1.0,
        R: float | np.ndarray = 1.0,
        *,
        state_weight: np.ndarray | None = None,
        forgetting: float = 0.2,
        noise_std: float = 0.5,
        mode: str = "recursion",
        regressors: str = "env_force",
        time_order: int = 2,
        K_beta: float = 100.0,
        K_beta_min: float = 1e-8,
        max_covariance: float | None = 1e8,
        initial_covariance: float | None = None,
        initial_gain: np.ndarray | None = None,
        gain_max: float = 1e3,
        p_max: float = 1e8,
        noise_halflife: int = 0,
        noise_floor: float = 0.0,
    ):
        self._configure(locals())

    @classmethod
    def check_parameters(cls, **params: Any) -> dict[str, Any]:
        """The constructor's settings from its parameters, or the ``ConfigError`` of the first bad
        one; the check before a run calls it without building the controller."""
        p, Q, R, n, m = weighted_parameters(cls, params)
        mode, regressors, time_order = p["mode"], p["regressors"], p["time_order"]
        if mode not in ("recursion", "dare"):
            raise invalid("outer.mode", mode, "recursion or dare")
        if regressors not in ("env_row", "env_force", "full"):
            raise ConfigError(
                f"outer.regressors={regressors!r} is invalid: allowed is env_row, env_force or full"
            )
        if regressors != "full" and (n, m) != (2, 1):
            raise ConfigError(
                f"outer.regressors={regressors!r} is invalid for a state of size {n} and "
                f"{m} inputs: allowed is full ({regressors} needs chi = [x, x_d] and a "
                "scalar f)"
            )
        if not (isinstance(time_order, int | np.integer) and 0 <= time_order <= 4):
            raise ConfigError(f"outer.time_order={time_order!r} is invalid: allowed is 0 .. 4")
        if regressors == "full" and time_order != 0:
            raise ConfigError(
                f"outer.time_order={time_order!r} is invalid with outer.regressors=full: "
                "allowed is 0"
            )
        beta = check_forgetting(p["forgetting"], "outer.forgetting")
        K_beta, K_beta_min, max_cov, omega0 = rls_settings(
            p["K_beta"], p["K_beta_min"], p["max_covariance"], p["initial_covariance"]
        )
        explore = exploration(p["noise_std"], p["noise_halflife"], p["noise_floor"])
        return {
            "Q": Q, "R": R, "n": n, "m": m, "mode": mode, "regressors": regressors,
            "time_order": int(time_order), "beta": beta, "K_beta": K_beta,
            "K_beta_min": K_beta_min, "max_cov": max_cov, "omega0": omega0, **explore,
            "initial_gain": gain_array("outer.initial_gain", p["initial_gain"], m, n),
            "gain_max": check_positive("outer.gain_max", p["gain_max"]),
            "p_max": check_positive("outer.p_max", p["p_max"]),
        }  # fmt: skip

    @property
    def A_hat(self) -> np.ndarray:
        """Estimated A (B, n, n) at the newest sample."""
        if self.regressors != "full":
            return self._A.copy()
        return np.ascontiguousarray(np.swapaxes(self.W[:, : self.n, :], 1, 2))

    @property
    def B_hat(self) -> np.ndarray:
        """Estimated B (B, n, m) at the newest sample."""
        if self.regressors != "full":
            return self._B.copy()
        return np.ascontiguousarray(np.swapaxes(self.W[:, self.n :, :], 1, 2))

    def reset(self, n_runs: int, seed: Seed) -> None:
        seeds = run_seeds(seed, n_runs)
        d = self.n + self.m
        self.n_runs = n_runs
        self.reset_noise(seeds, self.m)
        self.W = np.zeros((n_runs, d, self.n))
        self.omega = np.broadcast_to(self.omega0 * np.eye(d), (n_runs, d, d)).copy()
        self.P = np.zeros((n_runs, self.n, self.n))
        self.iota = np.broadcast_to(self.initial_gain, (n_runs, self.m, self.n)).copy()
        self.safeguard_rejections = np.zeros(n_runs, dtype=int)
        self.covariance_resets = np.zeros(n_runs, dtype=int)
        self._fit = EnvRowFit(n_runs, self.time_order, self.beta)
        self._g_sums = np.zeros((n_runs, 2))  # sum x_d' x_d, sum x_d^2
        self._A = np.zeros((n_runs, self.n, self.n))
        self._B = np.zeros((n_runs, self.n, self.m))

    def _learn(
        self, chi: np.ndarray, f: np.ndarray, chi_next: np.ndarray, k: int,
        rows: np.ndarray | None,
    ) -> None:  # fmt: skip
        own = ["W", "omega", "P", "iota", "safeguard_rejections", "covariance_resets"]
        own += ["_g_sums", "_A", "_B"]
        state = [(self, a) for a in own] + [(self._fit, a) for a in ("M", "c", "samples")]
        learn_step = self._learn_full if self.regressors == "full" else self._learn_row
        masked_call(state, rows, lambda: learn_step(chi, f, chi_next))

    def _learn_row(self, chi: np.ndarray, f: np.ndarray, chi_next: np.ndarray) -> None:
        """One transition into every row's environment-row fit, then the gain of (25) on it."""
        x, x_next = chi[:, 0], chi_next[:, 0]
        if self.regressors == "env_force":
            self._fit.add(x, x_next - x, f[:, 0])  # f = alpha x + gamma (x' - x)
        else:
            self._fit.add(x, f[:, 0], x_next)  # x' = a x + b f
        self._g_sums += np.stack([chi_next[:, 1] * chi[:, 1], chi[:, 1] ** 2], axis=1)
        num, den = self._g_sums[:, 0], self._g_sums[:, 1]
        G = np.divide(num, den, out=np.zeros_like(num), where=den > 0.0)  # (B,)
        theta = self._fit.theta()
        now, ahead = self._fit.at(theta, 0.0), self._fit.at(theta, 1.0)
        ready = self._fit.samples >= self._fit.d  # (B,)
        valid = np.ones_like(ready)
        if self.regressors == "env_force":
            now, ahead = self._row_of(*now), self._row_of(*ahead)
            valid = (now[1] < 0.0) & (ahead[1] < 0.0)  # damped: b = 1 / gamma < 0
        self._A, self._B = self._augmented(now[0], now[1], G)
        A_next, B_next = self._augmented(ahead[0], ahead[1], G)
        if self.mode == "recursion":
            _, P = riccati_step(self._A, self._B, self.Q, self.R, self.P)
            K, _ = riccati_step(A_next, B_next, self.Q, self.R, P)
        else:
            K, P = self._dare(A_next, B_next)
        self._accept(K, P, ready, valid)

    @staticmethod
    def _row_of(alpha: np.ndarray, gamma: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(a, b) of x' = a x + b f from f = alpha x + gamma (x' − x); (1, 0) where gamma >= 0."""
        damped = gamma < 0.0
        g = np.where(damped, gamma, -1.0)
        return np.where(damped, 1.0 - alpha / g, 1.0), np.where(damped, 1.0 / g, 0.0)

    def _augmented(
        self, a: np.ndarray, b: np.ndarray, G: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """(A_bar (B, 2, 2), B_bar (B, 2, 1)) of (55) from a, b, G, each (B,)."""
        A = np.zeros((a.shape[0], 2, 2))
        A[:, 0, 0], A[:, 1, 1] = a, G
        B = np.zeros((a.shape[0], 2, 1))
        B[:, 0, 0] = b
        return A, B

    def _learn_full(self, chi: np.ndarray, f: np.ndarray, chi_next: np.ndarray) -> None:
        """One transition into every row's estimate, then the gain of (25) on it."""
        z = np.concatenate([chi, f], axis=1)  # (B, d)
        self.W, self.omega = ewrls_update(self.W, self.omega, z, chi_next, self.beta)
        self.omega, was_reset = covariance_reset(
            self.omega, self.K_beta, self.K_beta_min, self.max_cov
        )
        self.covariance_resets += was_reset
        A, B = self.A_hat, self.B_hat
        if self.mode == "recursion":
            K, P = riccati_step(A, B, self.Q, self.R, self.P)
        else:
            K, P = self._dare(A, B)
        self._accept(K, P, np.ones(self.n_runs, dtype=bool))

    def _accept(
        self, K: np.ndarray, P: np.ndarray, ready: np.ndarray, valid: np.ndarray | None = None
    ) -> None:
        """Apply the gains that pass the safeguard in the rows that are ``ready`` (B,) bool;
        ``valid`` (B,) bool: the estimate the gain comes from is admissible (None: all)."""
        ok = np.all(np.isfinite(K), axis=(1, 2)) & np.all(np.isfinite(P), axis=(1, 2))
        if valid is not None:
            ok &= valid
        ok &= np.all(np.abs(np.nan_to_num(K, nan=np.inf)) <= self.gain_max, axis=(1, 2))
        ok &= np.all(np.abs(np.nan_to_num(P, nan=np.inf)) <= self.p_max, axis=(1, 2))
        self.iota = np.where((ok & ready)[:, None, None], K, self.iota)
        self.P = np.where((ok & ready)[:, None, None], P, 0.0)
        self.safeguard_rejections += ~ok & ready

    def _dare(self, A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        K = np.full((self.n_runs, self.m, self.n), np.nan)
        P = np.full((self.n_runs, self.n, self.n), np.nan)
        for b in range(self.n_runs):
            try:
                K[b], P[b] = solve_dare(A[b], B[b], self.Q, self.R)
            except ConfigError:
                pass  # no stabilizing solution for this estimate: rejected below
        return K, P

    def diagnostics(self) -> dict[str, Any]:
        return {
            "safeguard_rejections": self.safeguard_rejections.tolist(),
            "covariance_resets": self.covariance_resets.tolist(),
            "gain_final": self.iota.reshape(self.n_runs, -1).tolist(),
            "A_hat": self.A_hat.reshape(self.n_runs, -1).tolist(),
            "B_hat": self.B_hat.reshape(self.n_runs, -1).tolist(),
        }
