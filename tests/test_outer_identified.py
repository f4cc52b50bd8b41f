"""IdentifiedController: EWRLS identification of (A, B), then LQR on the estimate."""

import numpy as np
import pytest
from outer_loop_sim import augmented, eq76, simulate

from admittance_bench.control.interfaces import OuterController
from admittance_bench.control.lqr import riccati_recursion, solve_dare
from admittance_bench.control.outer import IdentifiedController
from admittance_bench.control.outer.seeding import run_seeds
from admittance_bench.errors import ConfigError

S_BAR = np.array([[1.0, -1.0], [-1.0, 1.0]])


def constant(A, B):
    return lambda k: (A[None], B[None])


FULL = {"regressors": "full", "time_order": 0, "forgetting": 0.75}


@pytest.mark.parametrize("k_frozen", [0.0, 94.0])
@pytest.mark.parametrize(
    ("mode", "params"),
    [("recursion", {}), ("recursion", {"time_order": 0}), ("recursion", FULL), ("dare", {}),
     ("dare", FULL)],
)  # fmt: skip
def test_identified_reaches_true_model_and_dare_gain(mode, k_frozen, params):
    A, B = augmented(*eq76(k_frozen))
    K, _ = solve_dare(A[0], B[0], S_BAR, 1.0)
    ctrl = IdentifiedController(mode=mode, **params)
    assert isinstance(ctrl, OuterController)
    gains, _, _ = simulate(ctrl, constant(A[0], B[0]), 400, 1, seed=2, restart_every=50)
    np.testing.assert_allclose(ctrl.A_hat[0], A[0], atol=1e-8)
    np.testing.assert_allclose(ctrl.B_hat[0], B[0], atol=1e-8)
    assert np.linalg.norm(gains[-1, 0] - K) / np.linalg.norm(K) < 1e-6


def polynomial_env(k):
    """x' = a(k) x + b(k) f with a, b quadratic in k (exactly an order-2 time model)."""
    k = np.atleast_1d(np.asarray(k, dtype=float))
    return 0.9 + 1e-4 * k - 1e-7 * k**2, -0.05 - 2e-4 * k + 1e-7 * k**2


def impedance_env(k):
    # the force row f = alpha x + gamma (x' - x) quadratic in time (a stiffness and a damping
    # that drift): a = 1 - alpha / gamma, b = 1 / gamma are not polynomials
    k = np.atleast_1d(np.asarray(k, dtype=float))
    alpha, gamma = -1.2 - 1e-3 * k + 2e-6 * k**2, -20.0 + 2e-2 * k - 3e-5 * k**2
    return 1.0 - alpha / gamma, 1.0 / gamma


@pytest.mark.parametrize("order", [2, 3])
@pytest.mark.parametrize(
    ("regressors", "env"), [("env_row", polynomial_env), ("env_force", impedance_env)]
)
def test_identified_time_local_fit_follows_the_recursion_27_exactly(order, regressors, env):
    # the fitted row quadratic in time (env_row: a, b; env_force: the stiffness and damping
    # terms alpha, gamma): an order >= 2 fit is exact, its one-step extrapolation too, so the
    # gains equal the Riccati recursion (27) on the true sequence once P(0) is forgotten.
    T = 600
    A, B = augmented(*env(np.arange(T)))
    K = riccati_recursion(A, B, S_BAR, np.eye(1))[:, 0]
    ctrl = IdentifiedController(time_order=order, regressors=regressors)
    gains, _, _ = simulate(ctrl, lambda k: augmented(*env(k)), T, 1, 4, 50)
    a, b = env(T - 1)
    np.testing.assert_allclose(ctrl.A_hat[0], augmented(a, b)[0][0], atol=1e-9)
    np.testing.assert_allclose(ctrl.B_hat[0], augmented(a, b)[1][0], atol=1e-9)
    err = np.linalg.norm(gains[300:, 0, 0] - K[300:], axis=1) / np.linalg.norm(K[300:], axis=1)
    assert err.max() < 1e-7
    assert ctrl.diagnostics()["safeguard_rejections"] == [0]


def test_the_environment_rows_quadratic_fit_is_not_exact_for_a_drifting_damping():
    # the same environment through x' = a x + b f of order 2: a, b are not polynomials in time
    T = 600
    A, B = augmented(*impedance_env(np.arange(T)))
    K = riccati_recursion(A, B, S_BAR, np.eye(1))[:, 0]
    errs = {}
    for regressors in ("env_force", "env_row"):
        ctrl = IdentifiedController(time_order=2, regressors=regressors)
        gains, _, _ = simulate(ctrl, lambda k: augmented(*impedance_env(k)), T, 1, 4, 50)
        e = np.linalg.norm(gains[300:, 0, 0] - K[300:], axis=1) / np.linalg.norm(K[300:], axis=1)
        errs[regressors] = e.max()
    assert errs["env_row"] > 1e3 * errs["env_force"]


def test_identified_order_0_lags_a_quadratic_environment():
    # the same environment with a constant-in-time fit: a lag error, far above the exact fit
    T = 600
    A, B = augmented(*polynomial_env(np.arange(T)))
    K = riccati_recursion(A, B, S_BAR, np.eye(1))[:, 0]
    ctrl = IdentifiedController(time_order=0)
    gains, _, _ = simulate(ctrl, lambda k: augmented(*polynomial_env(k)), T, 1, 4, 50)
    err = np.linalg.norm(gains[300:, 0, 0] - K[300:], axis=1) / np.linalg.norm(K[300:], axis=1)
    assert err.mean() > 1e-5


def test_identified_tracks_eq76_at_the_papers_rate():
    # the recursion (27) on eq. (76), 0.05 rad/sample: within 1 % on average (0.58 % measured)
    T = 3000
    A, B = augmented(*eq76(np.arange(T)))
    K = riccati_recursion(A, B, S_BAR, np.eye(1))[:, 0]
    gains, _, _ = simulate(IdentifiedController(), lambda k: augmented(*eq76(k)), T, 1, 0, 50)
    err = np.linalg.norm(gains[1000:, 0, 0] - K[1000:], axis=1) / np.linalg.norm(K[1000:], axis=1)
    assert err.mean() < 0.01


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"regressors": "x"}, r"outer.regressors='x' is invalid: allowed is env_row, env_force"),
        ({"time_order": -1}, r"outer.time_order=-1 is invalid: allowed is 0 .. 4"),
        ({"regressors": "full", "time_order": 1}, r"outer.time_order=1 is invalid with"),
        ({"state_weight": np.eye(3), "R": 1.0}, r"outer.regressors='env_force' is invalid for"),
        (
            {"state_weight": np.eye(3), "R": 1.0, "regressors": "env_row"},
            r"outer.regressors='env_row' is invalid for",
        ),
    ],
)
def test_identified_rejects_bad_regressors_and_orders(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        IdentifiedController(**kwargs)


def test_identified_generic_two_state_system():
    A = np.array([[0.95, 0.2], [-0.1, 0.9]])
    B = np.array([[0.5], [1.0]])
    Q, R = np.diag([1.0, 0.5]), np.array([[0.3]])
    K, _ = solve_dare(A, B, Q, R)
    ctrl = IdentifiedController(
        R=R, state_weight=Q, regressors="full", time_order=0, forgetting=0.75
    )
    gains, _, _ = simulate(ctrl, constant(A, B), 400, 1, seed=0)
    np.testing.assert_allclose(ctrl.A_hat[0], A, atol=1e-8)
    assert np.linalg.norm(gains[-1, 0] - K) / np.linalg.norm(K) < 1e-6


def test_identified_batched_equals_single_runs():
    rates = np.array([0.05, 0.01, 0.002])
    seeds = run_seeds(3, 3)
    g_b, _, f_b = simulate(
        IdentifiedController(), lambda k: augmented(*eq76(k, rates)), 200, 3, 3, 50
    )
    for i, r in enumerate(rates):
        g1, _, f1 = simulate(
            IdentifiedController(),
            lambda k, r=r: augmented(*eq76(k, r)),
            200,
            1,
            [seeds[i]],
            50,
            restart_ids=[i],
        )
        np.testing.assert_array_equal(g1[:, 0], g_b[:, i])
        np.testing.assert_array_equal(f1[:, 0], f_b[:, i])


def test_identified_same_seed_same_numbers():
    A, B = augmented(*eq76(0.0))
    run = lambda: simulate(IdentifiedController(), constant(A[0], B[0]), 80, 2, 9, 50)[0]  # noqa: E731
    np.testing.assert_array_equal(run(), run())


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"mode": "x"}, "outer.mode"),
        ({"forgetting": 0.0}, "outer.forgetting"),
        ({"p_max": -1.0}, "outer.p_max"),
    ],
)
def test_identified_rejects_bad_config(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        IdentifiedController(**kwargs)
