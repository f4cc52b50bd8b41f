"""The critic (paper Sec. III-B) reaches the DARE gain model-free, and is batched and seeded."""

import numpy as np
import pytest
from outer_loop_sim import augmented, eq76, simulate

from admittance_bench.control.lqr import riccati_recursion, solve_dare
from admittance_bench.control.outer import CriticController
from admittance_bench.control.outer.seeding import run_seeds
from admittance_bench.errors import ConfigError

S_BAR = np.array([[1.0, -1.0], [-1.0, 1.0]])  # (56) with S = 1


def constant(A, B):
    A, B = np.asarray(A, float)[None], np.asarray(B, float)[None]
    return lambda k: (A, B)


def rel_err(gain, K):
    return np.linalg.norm(gain - K) / np.linalg.norm(K)


@pytest.mark.parametrize("k_frozen", [0.0, 30.0, 94.0])
def test_critic_reaches_dare_gain_on_frozen_eq76_admittance(k_frozen):
    A, B = augmented(*eq76(k_frozen))
    K, _ = solve_dare(A[0], B[0], S_BAR, 1.0)
    ctrl = CriticController(S=1.0, R=1.0)
    gains, _, _ = simulate(ctrl, constant(A[0], B[0]), 800, 1, seed=3, restart_every=50)
    np.testing.assert_array_equal(gains[0, 0], np.zeros((1, 2)))  # zero initial gain
    assert rel_err(gains[-1, 0], K) < 1e-6  # the spec asks 1 %; it is exact up to rounding
    assert rel_err(gains[400:, 0].mean(0), K) < 1e-6


@pytest.mark.parametrize("k_frozen", [0.0, 63.0])
def test_critic_reaches_dare_gain_on_scalar_environment(k_frozen):
    a, b = eq76(k_frozen)
    K, _ = solve_dare(a, b, 1.0, 1.0)
    ctrl = CriticController(R=1.0, state_weight=np.eye(1))
    gains, _, _ = simulate(ctrl, constant([[a]], [[b]]), 600, 1, seed=0)
    assert rel_err(gains[-1, 0], K) < 1e-6


def test_critic_reaches_dare_gain_on_generic_two_state_system():
    A = np.array([[0.95, 0.2], [-0.1, 0.9]])
    B = np.array([[0.5], [1.0]])
    Q, R = np.diag([1.0, 0.5]), np.array([[0.3]])
    K, _ = solve_dare(A, B, Q, R)
    ctrl = CriticController(R=R, state_weight=Q, forgetting=0.9, noise_std=1.0)
    gains, _, _ = simulate(ctrl, constant(A, B), 600, 1, seed=1)
    assert rel_err(gains[-1, 0], K) < 1e-6


def test_critic_windowed_paper_mode_reaches_dare_gain():
    # retarget=False: the RLS of (39)-(40) on targets computed once, target held for a window.
    A, B = augmented(*eq76(94.0))
    K, _ = solve_dare(A[0], B[0], S_BAR, 1.0)
    ctrl = CriticController(retarget=False, target_window=20, forgetting=0.5)
    gains, _, _ = simulate(ctrl, constant(A[0], B[0]), 3000, 1, seed=0, restart_every=50)
    assert rel_err(gains[-1, 0], K) < 1e-2


def test_critic_stays_finite_under_time_varying_eq76():
    def system(k):
        return augmented(*eq76(k))

    ctrl = CriticController()
    gains, chi, f = simulate(ctrl, system, 1500, 2, seed=5, restart_every=50)
    assert np.all(np.isfinite(gains)) and np.all(np.isfinite(chi)) and np.all(np.isfinite(f))
    assert np.all(np.abs(gains) <= ctrl.gain_max)
    assert np.all(np.isfinite(ctrl.omega))
    diag = ctrl.diagnostics()
    assert len(diag["safeguard_rejections"]) == 2 and len(diag["covariance_resets"]) == 2


def test_critic_safeguard_rejects_non_convex_fit_and_keeps_last_good_gain():
    # A transition map with x'^2 = 4 x^2 + 4 x_d^2 - 3 u^2, x_d' = 0: once the target is P = S_bar
    # (after the first improvement from P = 0), the Bellman target is exactly quadratic with
    # H_uu = R - 3 = -2 < 0, so every later improvement must be refused and the gain kept.
    ctrl = CriticController(noise_std=0.2, forgetting=0.9, warmup=20)
    ctrl.reset(1, 0)
    rng = np.random.default_rng(0)
    for k in range(80):
        chi = np.sign(rng.normal(size=(1, 2))) * (1.0 + np.abs(rng.normal(size=(1, 2))))
        f = ctrl.act(chi, k)
        x_next = np.sqrt(4.0 * chi[0, 0] ** 2 + 4.0 * chi[0, 1] ** 2 - 3.0 * f[0, 0] ** 2)
        ctrl.update(chi, f, np.array([[x_next, 0.0]]), k)
        if k == 20 - 1:  # first improvement: H ~ diag(S_bar, R) (up to the RLS prior), iota ~ 0
            gain_good, P_good = ctrl.admittance_gain(k), ctrl.P.copy()
            np.testing.assert_allclose(P_good[0], S_BAR, atol=0.05)
        if k >= 20 - 1:
            np.testing.assert_array_equal(ctrl.admittance_gain(k), gain_good)
            np.testing.assert_array_equal(ctrl.P, P_good)  # the last good target is kept
    diag = ctrl.diagnostics()
    assert diag["policy_improvements"] == [1]
    assert diag["safeguard_rejections"] == [80 - 20]
    H = ctrl.basis.to_matrix(ctrl._fit())[0]
    # the fit the safeguard refused: H_uu = R - 3 P_xx ~ -2 (exact target, prior faded)
    assert H[2, 2] == pytest.approx(1.0 - 3.0 * P_good[0, 0, 0], abs=1e-3)


def test_critic_safeguard_gain_bound_keeps_initial_gain():
    A, B = augmented(*eq76(0.0))
    ctrl = CriticController(gain_max=1e-9)
    gains, _, _ = simulate(ctrl, constant(A[0], B[0]), 100, 1, seed=0, restart_every=50)
    np.testing.assert_array_equal(gains, 0.0)
    diag = ctrl.diagnostics()
    assert diag["safeguard_rejections"][0] > 50
    assert diag["gain_bound_rejections"] == diag["safeguard_rejections"]  # all for the bound
    # held at the bound from the first improvement (sample warmup - 1) to the last sample
    assert diag["samples_held_at_bound"] == [100 - ctrl.warmup + 1]


def test_critic_batched_equals_single_runs_with_different_environments():
    ks = np.array([0.0, 30.0, 94.0])
    a, b = eq76(ks)
    A, B = augmented(a, b)
    seeds = run_seeds(11, 3)
    g_batch, chi_b, f_b = simulate(CriticController(), lambda k: (A, B), 300, 3, 11, 50)
    for i in range(3):
        g1, chi1, f1 = simulate(
            CriticController(),
            lambda k, i=i: (A[i : i + 1], B[i : i + 1]),
            300,
            1,
            [seeds[i]],
            50,
            restart_ids=[i],
        )
        np.testing.assert_array_equal(g1[:, 0], g_batch[:, i])
        np.testing.assert_array_equal(f1[:, 0], f_b[:, i])


def test_critic_seeds_reproduce_and_differ():
    A, B = augmented(*eq76(0.0))
    run = lambda s: simulate(CriticController(), constant(A[0], B[0]), 100, 2, s, 50)[2]  # noqa: E731
    np.testing.assert_array_equal(run(4), run(4))
    f = run(4)
    assert not np.array_equal(f[:, 0], f[:, 1])  # independent streams per run
    assert not np.array_equal(run(4), run(5))


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"forgetting": 1.5}, "outer.forgetting=1.5 is invalid: allowed is 0 < beta <= 1"),
        ({"target_window": 0}, "outer.target_window"),
        ({"noise_std": -1.0}, "outer.noise_std"),
        ({"K_beta": 0.0}, "outer.K_beta"),
        ({"S": -1.0}, "admittance.S"),
        ({"R": 0.0}, "admittance.R"),
        ({"initial_gain": np.zeros(3)}, "outer.initial_gain"),
        ({"backups": 0}, "outer.backups=0 is invalid: allowed is an integer >= 1"),
        (
            {"backups": 2, "retarget": False},
            "outer.backups=2 is invalid: allowed is 1 unless outer.retarget",
        ),
        ({"rho_max": 0.0}, "outer.rho_max"),
        ({"warmup": -1}, "outer.warmup=-1 is invalid: allowed is an integer >= 0"),
        ({"safeguard_forgetting": 2.0}, "outer.safeguard_forgetting"),
    ],
)
def test_critic_rejects_bad_knobs(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        CriticController(**kwargs)


def test_psd_part_clips_negative_eigenvalues():
    from admittance_bench.control.outer.safeguard import psd_part

    V = np.array([[np.cos(0.3), -np.sin(0.3)], [np.sin(0.3), np.cos(0.3)]])
    P = np.stack([V @ np.diag([-0.5, 2.0]) @ V.T, V @ np.diag([0.1, 2.0]) @ V.T])
    P_plus, clipped = psd_part(P)
    assert clipped.tolist() == [True, False]
    np.testing.assert_allclose(P_plus[0], V @ np.diag([0.0, 2.0]) @ V.T, atol=1e-14)
    np.testing.assert_allclose(P_plus[1], P[1], atol=1e-14)


def test_transition_stats_closed_loop_radius_from_exact_data():
    from admittance_bench.control.outer.safeguard import TransitionStats

    A = np.array([[0.9, 0.2], [0.0, 0.98]])
    B = np.array([[-0.5], [0.0]])
    stats = TransitionStats(1, 2, 1, beta=0.9)
    rng = np.random.default_rng(0)
    for _ in range(30):
        z = rng.normal(size=(1, 3))
        stats.add(z, z[:, :2] @ A.T + z[:, 2:] @ B.T)
    for iota in ([[0.0, 0.0]], [[0.5, 0.1]], [[-1.0, 0.0]], [[4.0, 0.0]]):
        iota = np.array(iota)
        expected = np.abs(np.linalg.eigvals(A + B @ iota)).max()
        assert stats.closed_loop_radius(iota[None])[0] == pytest.approx(expected, rel=1e-6)


def test_critic_stability_veto_refuses_gains_that_destabilize_the_observed_loop():
    # rho_max below the open-loop radius of the x_d block (G = 0.98): no gain can pass.
    A, B = augmented(*eq76(0.0))
    ctrl = CriticController(rho_max=0.9)
    gains, _, _ = simulate(ctrl, constant(A[0], B[0]), 200, 1, seed=0, restart_every=50)
    np.testing.assert_array_equal(gains, 0.0)
    assert ctrl.diagnostics()["safeguard_rejections"][0] == 200 - ctrl.warmup + 1


@pytest.mark.parametrize("order", [1, 2])
def test_time_local_critic_reaches_dare_gain_on_a_constant_environment(order):
    A, B = augmented(*eq76(30.0))
    K, _ = solve_dare(A[0], B[0], S_BAR, 1.0)
    ctrl = CriticController(time_order=order, forgetting=0.95)
    gains, _, _ = simulate(ctrl, constant(A[0], B[0]), 800, 1, seed=3, restart_every=50)
    assert rel_err(gains[-1, 0], K) < 1e-8
    assert ctrl.diagnostics()["contraction_rejections"] == [0]


def test_time_local_critic_tracks_a_slow_environment_better_than_the_papers():
    # eq. (76) at 0.0025 rad/sample, against the recursion (27): order 1 0.34 %, order 0 3.1 %
    w, T = 0.0025, 3000
    A, B = augmented(*eq76(np.arange(T), w))
    K = riccati_recursion(A, B, S_BAR, np.eye(1))[:, 0]
    errs = {}
    for order in (0, 1):
        ctrl = CriticController(time_order=order, forgetting=0.9)
        g, _, _ = simulate(ctrl, lambda k: augmented(*eq76(k, w)), T, 1, seed=0, restart_every=50)
        e = np.linalg.norm(g[1000:, 0, 0] - K[1000:], axis=1) / np.linalg.norm(K[1000:], axis=1)
        errs[order] = e.mean()
    assert errs[1] < 0.01 < errs[0]


def test_contraction_safeguard_refuses_an_expanding_bellman_operator():
    # with the target held, a fit whose closed-loop Bellman operator expands is refused: forcing
    # the check to see radius >= 1 (a discount > 1 on the fitted C) stops every advance
    A, B = augmented(*eq76(30.0))
    ctrl = CriticController(time_order=1, forgetting=0.95, warmup=30)
    ctrl.reset(1, 0)
    rng = np.random.default_rng(0)
    chi = rng.standard_normal((1, 2))
    for k in range(60):
        f = ctrl.act(chi, k)
        chi_next = np.einsum("bij,bj->bi", A, chi) + np.einsum("bij,bj->bi", B, f)
        if k == 29:
            ctrl._local.C *= 1e3  # the fitted target dependence now expands
        ctrl.update(chi, f, chi_next, k)
        chi = chi_next + (k % 10 == 0) * rng.standard_normal((1, 2))
    d = ctrl.diagnostics()
    assert d["contraction_rejections"][0] > 0
    assert d["policy_improvements"][0] + d["safeguard_rejections"][0] == 31


def test_time_order_needs_retarget_and_a_small_order():
    with pytest.raises(ConfigError, match=r"outer.time_order=3 is invalid: allowed is 0, 1 or 2"):
        CriticController(time_order=3)
    with pytest.raises(ConfigError, match=r"outer.time_order=1 is invalid with outer.retarget"):
        CriticController(time_order=1, retarget=False)
