"""Scores of the admittance comparison: frozen DARE by doubling, greedy replay, cost_ratio."""

import json

import numpy as np
import pytest

from admittance_bench.control.admittance import augmented_system, greedy_rollout
from admittance_bench.control.lqr import dare_doubling, solve_dare
from admittance_bench.metrics._checks import MetricsInputError
from admittance_bench.metrics.admittance import greedy_metrics, quadratic_cost
from admittance_bench.report.runs import controller_view
from admittance_bench.run.app import run
from admittance_bench.run.compose import compose_config

S_BAR = np.array([[1.0, -1.0], [-1.0, 1.0]])


def test_dare_doubling_equals_scipys_dare_on_every_sample():
    k = np.arange(0.0, 400.0, 7.0)
    c = 0.15 * (np.sin(0.05 * k) + 1.1)
    A, B = augmented_system(0.99 - 0.01 / c, -0.01 / c, 0.98)
    K, P = dare_doubling(A, B, S_BAR, np.eye(1))
    for i in range(len(k)):
        K1, P1 = solve_dare(A[i], B[i], S_BAR, 1.0)
        np.testing.assert_allclose(P[i], P1, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(K[i], K1, rtol=1e-12, atol=1e-12)


def test_dare_doubling_scalar_closed_form():
    # x' = a x + b u, cost q x^2 + r u^2: P solves b^2 P^2 + (r - a^2 r - q b^2) P - q r = 0
    a, b, q, r = 1.2, 0.5, 2.0, 0.7
    lin = r - a**2 * r - q * b**2
    P_exact = (-lin + np.sqrt(lin**2 + 4 * b**2 * q * r)) / (2 * b**2)
    _, P = dare_doubling(np.array([[[a]]]), np.array([[[b]]]), np.array([[q]]), np.array([[r]]))
    assert P[0, 0, 0] == pytest.approx(P_exact, rel=1e-13)


def test_dare_doubling_gives_nan_without_a_stabilizing_solution():
    A, B = np.array([[[2.0]]]), np.array([[[0.0]]])  # unstable and not controllable
    K, P = dare_doubling(A, B, np.eye(1), np.eye(1))
    assert np.isnan(P).all() and np.isnan(K).all()


def test_greedy_rollout_is_the_closed_loop_recursion():
    rng = np.random.default_rng(0)
    n = 30
    a, b = 0.9 + 0.05 * rng.random(n), -0.1 * rng.random(n)
    x_d, gain = rng.standard_normal(n), rng.standard_normal((n, 2))
    x, f = greedy_rollout(a, b, x_d, gain, 0.3)
    x_k = 0.3
    for k in range(n):
        f_k = gain[k, 0] * x_k + gain[k, 1] * x_d[k]
        assert (x[k], f[k]) == (x_k, f_k)
        x_k = a[k] * x_k + b[k] * f_k
    # batched over a trailing run axis: each column is its own rollout
    xb, fb = greedy_rollout(a, b, np.stack([x_d, -x_d], 1), np.stack([gain, gain], 1), 0.3)
    np.testing.assert_array_equal(xb[:, 0], x)
    np.testing.assert_array_equal(fb[:, 1], greedy_rollout(a, b, -x_d, gain, 0.3)[1])


def test_cost_ratio_is_the_greedy_cost_over_the_oracles():
    t = np.arange(5.0)
    x, x_d, f = np.array([1.0, 0, 0, 0, 0]), np.zeros(5), np.array([0, 2.0, 0, 0, -1])
    out = greedy_metrics(t, x, x_d, f, 2.0, 0.5, 4.0)
    cost = 2.0 * 1.0 + 0.5 * (4.0 + 1.0)  # S (x - x_d)^2 + R f^2
    assert out["greedy_cost"] == cost == quadratic_cost(x, x_d, f, 2.0, 0.5)
    assert out["cost_ratio"] == cost / 4.0
    assert (out["greedy_force_peak_abs_N"], out["greedy_force_final_abs_N"]) == (2.0, 1.0)


def test_cost_ratio_is_null_where_undefined():
    t = np.arange(3.0)
    zero = np.zeros(3)
    assert greedy_metrics(t, zero, zero, zero, 0.0, 1.0, 0.0)["cost_ratio"] is None
    blown = greedy_metrics(t, np.array([0.0, 1e200, np.inf]), zero, zero, 1.0, 1.0, 2.0)
    assert blown["cost_ratio"] is None and blown["greedy_cost"] is None
    with pytest.raises(MetricsInputError, match="oracle_cost"):
        greedy_metrics(t, zero, zero, zero, 1.0, 1.0, -1.0)


def test_the_lqrs_greedy_replay_is_its_own_episode(tmp_path):
    overrides = ["experiment=admittance", "recorder=off", "experiment.admittance.duration_s=12"]
    run(compose_config(overrides), tmp_path)
    block = controller_view(json.loads((tmp_path / "metrics.json").read_text()))["admittance"]
    assert block["lqr"]["cost_ratio"] == pytest.approx(1.0, rel=1e-12)
    assert block["lqr"]["greedy_cost"] == pytest.approx(block["lqr"]["cost"], rel=1e-12)
    critic = block["critic"]
    assert critic["cost_ratio"] == pytest.approx(critic["greedy_cost"] / block["lqr"]["cost"])
    assert critic["cost_ratio"] > 1.0  # the oracle is optimal for its own sequence
    assert 0.0 < critic["gain_rel_error_dare_mean"]
