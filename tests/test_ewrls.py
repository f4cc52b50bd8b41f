"""EWRLS (39)-(41) equals the closed-form exponentially weighted least-squares fit (38)."""

import numpy as np
import pytest

from admittance_bench.control.ewrls import (
    check_forgetting,
    covariance_reset,
    ewrls_update,
)
from admittance_bench.errors import ConfigError


def ewrls_init(
    n_runs: int, n_params: int, n_outputs: int, K_beta: float, W0: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Initial (W (B, p, o) = W0 or 0, omega (B, p, p) = K_beta I), as the controllers start."""
    W = np.zeros((n_runs, n_params, n_outputs)) + (0.0 if W0 is None else W0)
    omega = np.broadcast_to(K_beta * np.eye(n_params), (n_runs, n_params, n_params)).copy()
    return W, omega


def weighted_fit(Phi, G, beta, W0, K_beta):
    """argmin beta^N (W-W0)^T (I/K)(W-W0) + sum_i beta^(N-i) |g_i - W^T phi_i|^2, closed form."""
    N, p = Phi.shape
    w = beta ** (N - 1 - np.arange(N))  # beta^(N-i), i = 1..N
    info = beta**N * np.eye(p) / K_beta + (Phi * w[:, None]).T @ Phi
    rhs = beta**N * W0 / K_beta + (Phi * w[:, None]).T @ G
    return np.linalg.solve(info, rhs), info


def run_rls(Phi, G, beta, W, omega):
    for i in range(Phi.shape[0]):
        W, omega = ewrls_update(W, omega, Phi[i][None], G[i][None], beta)
    return W, omega


@pytest.mark.parametrize("beta", [1.0, 0.97, 0.8])
def test_ewrls_equals_batch_weighted_least_squares(beta):
    rng = np.random.default_rng(11)
    N, p, o, K_beta = 60, 4, 2, 10.0
    Phi = rng.normal(size=(N, p))
    G = Phi @ rng.normal(size=(p, o)) + 0.3 * rng.normal(size=(N, o))
    W0 = rng.normal(size=(p, o))
    W, omega = ewrls_init(1, p, o, K_beta, W0=W0)
    W, omega = run_rls(Phi, G, beta, W, omega)
    W_ref, info = weighted_fit(Phi, G, beta, W0, K_beta)
    np.testing.assert_allclose(W[0], W_ref, rtol=1e-9, atol=1e-10)
    np.testing.assert_allclose(omega[0], np.linalg.inv(info), rtol=1e-8, atol=1e-12)


def test_ewrls_after_covariance_reset_is_the_fit_of_later_data_with_prior():
    rng = np.random.default_rng(5)
    p, o, beta, K_beta = 3, 1, 0.9, 4.0
    Phi1, Phi2 = rng.normal(size=(40, p)), rng.normal(size=(25, p))
    G1, G2 = rng.normal(size=(40, o)), rng.normal(size=(25, o))
    W, omega = ewrls_init(1, p, o, K_beta)
    W, omega = run_rls(Phi1, G1, beta, W, omega)
    W_r = W[0].copy()
    omega, reset = covariance_reset(omega, K_beta, K_beta_min=np.inf)  # force the reset
    assert reset.tolist() == [True]
    np.testing.assert_array_equal(omega[0], K_beta * np.eye(p))
    W, omega = run_rls(Phi2, G2, beta, W, omega)
    W_ref, _ = weighted_fit(Phi2, G2, beta, W_r, K_beta)
    np.testing.assert_allclose(W[0], W_ref, rtol=1e-9, atol=1e-10)


def test_covariance_reset_rule_41():
    omega = np.stack([np.diag([1e-4, 1.0]), np.diag([0.5, 2.0]), np.diag([0.5, 50.0])])
    omega_nan = omega.copy()
    omega_nan[1, 0, 1] = np.nan
    out, reset = covariance_reset(omega, K_beta=3.0, K_beta_min=1e-3)
    assert reset.tolist() == [True, False, False]
    np.testing.assert_array_equal(out[0], 3.0 * np.eye(2))
    np.testing.assert_array_equal(out[1:], omega[1:])
    _, reset = covariance_reset(omega, K_beta=3.0, K_beta_min=1e-3, max_eig=10.0)
    assert reset.tolist() == [True, False, True]
    out, reset = covariance_reset(omega_nan, K_beta=3.0, K_beta_min=1e-3)
    assert reset.tolist() == [True, True, False]
    assert np.all(np.isfinite(out))


def test_ewrls_batched_equals_single_exactly():
    rng = np.random.default_rng(2)
    Bn, N, p, o = 4, 30, 6, 1
    Phi = rng.normal(size=(N, Bn, p))
    G = rng.normal(size=(N, Bn, o))
    W, omega = ewrls_init(Bn, p, o, 100.0)
    for i in range(N):
        W, omega = ewrls_update(W, omega, Phi[i], G[i], 0.95)
    for b in range(Bn):
        W1, om1 = ewrls_init(1, p, o, 100.0)
        for i in range(N):
            W1, om1 = ewrls_update(W1, om1, Phi[i, b : b + 1], G[i, b : b + 1], 0.95)
        np.testing.assert_array_equal(W1[0], W[b])
        np.testing.assert_array_equal(om1[0], omega[b])


@pytest.mark.parametrize("beta", [0.0, -0.5, 1.01, float("nan")])
def test_check_forgetting_rejects_out_of_range(beta):
    with pytest.raises(
        ConfigError, match=r"^outer.forgetting=\S+ is invalid: allowed is 0 < beta <= 1$"
    ):
        check_forgetting(beta, key="outer.forgetting")
