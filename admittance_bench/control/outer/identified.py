"""Indirect adaptive baseline: identify (A, B) with EWRLS, then LQR on the estimate.

Model-free in the sense of no prior knowledge of the environment. Regression (4)/(55):
chi_{k+1} = [A B] [chi_k; f_k], fitted with the same EWRLS (38)-(41) as the critic, one output per
state (W = [A B]^T, shape (B, n + m, n)); exploration (42) keeps the regressor exciting. After every
transition the gain for the next sample comes from the estimate (A_hat, B_hat):

- ``mode="recursion"`` (default): one step of (25), (27) on the estimate, from P(0) = 0;
- ``mode="dare"``: the DARE (26) of the estimate (kept from the last success when it has none).

Safeguard: a gain that is not finite, has an entry beyond ``gain_max``, or whose P exceeds
``p_max`` is rejected (the recursion restarts from P = 0); ``safeguard_rejections`` counts it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from admittance_bench.control.admittance import augmented_weights
from admittance_bench.control.ewrls import check_forgetting, covariance_reset, ewrls_update
from admittance_bench.control.lqr import riccati_step, solve_dare
from admittance_bench.control.outer.common import check_positive, gain_array, rls_settings, weights
from admittance_bench.control.outer.seeding import GaussianNoise, Seed, run_seeds
from admittance_bench.errors import ConfigError, invalid


class IdentifiedController:
    """Args: as ``CriticController`` (S, R, state_weight, forgetting, noise_std, K_beta,
    K_beta_min, max_covariance, initial_covariance, initial_gain, gain_max), plus
    mode: "recursion" or "dare"; p_max: largest plausible |P| entry.
    """

    def __init__(
        self,
        S: float = 1.0,
        R: float | np.ndarray = 1.0,
        *,
        state_weight: np.ndarray | None = None,
        forgetting: float = 0.75,
        noise_std: float = 0.5,
        mode: str = "recursion",
        K_beta: float = 100.0,
        K_beta_min: float = 1e-8,
        max_covariance: float | None = 1e8,
        initial_covariance: float | None = None,
        initial_gain: np.ndarray | None = None,
        gain_max: float = 1e3,
        p_max: float = 1e8,
    ):
        self.Q, self.R = weights(S, R, state_weight, augmented_weights)
        self.n, self.m = self.Q.shape[0], self.R.shape[0]
        if mode not in ("recursion", "dare"):
            raise invalid("outer.mode", mode, "recursion or dare")
        self.mode = mode
        self.beta = check_forgetting(forgetting, "outer.forgetting")
        self.noise_std, self.K_beta, self.K_beta_min, self.max_cov, self.omega0 = rls_settings(
            noise_std, K_beta, K_beta_min, max_covariance, initial_covariance
        )
        self.initial_gain = gain_array("outer.initial_gain", initial_gain, self.m, self.n)
        self.gain_max = check_positive("outer.gain_max", gain_max)
        self.p_max = check_positive("outer.p_max", p_max)
        self.n_runs = 0

    @property
    def A_hat(self) -> np.ndarray:
        """Estimated A (B, n, n)."""
        return np.ascontiguousarray(np.swapaxes(self.W[:, : self.n, :], 1, 2))

    @property
    def B_hat(self) -> np.ndarray:
        """Estimated B (B, n, m)."""
        return np.ascontiguousarray(np.swapaxes(self.W[:, self.n :, :], 1, 2))

    def reset(self, n_runs: int, seed: Seed) -> None:
        seeds = run_seeds(seed, n_runs)
        d = self.n + self.m
        self.n_runs = n_runs
        self._noise = GaussianNoise(seeds, self.m, self.noise_std)
        self.W = np.zeros((n_runs, d, self.n))
        self.omega = np.broadcast_to(self.omega0 * np.eye(d), (n_runs, d, d)).copy()
        self.P = np.zeros((n_runs, self.n, self.n))
        self.iota = np.broadcast_to(self.initial_gain, (n_runs, self.m, self.n)).copy()
        self.safeguard_rejections = np.zeros(n_runs, dtype=int)
        self.covariance_resets = np.zeros(n_runs, dtype=int)

    def admittance_gain(self, k: int) -> np.ndarray:
        return self.iota.copy()

    def act(self, chi: np.ndarray, k: int) -> np.ndarray:
        return np.einsum("bmn,bn->bm", self.iota, chi) + self._noise.draw()

    def update(self, chi: np.ndarray, f: np.ndarray, chi_next: np.ndarray, k: int) -> None:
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
        ok = np.all(np.isfinite(K), axis=(1, 2)) & np.all(np.isfinite(P), axis=(1, 2))
        ok &= np.all(np.abs(np.nan_to_num(K, nan=np.inf)) <= self.gain_max, axis=(1, 2))
        ok &= np.all(np.abs(np.nan_to_num(P, nan=np.inf)) <= self.p_max, axis=(1, 2))
        self.iota = np.where(ok[:, None, None], K, self.iota)
        self.P = np.where(ok[:, None, None], P, 0.0)
        self.safeguard_rejections += ~ok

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
