"""IdentifiedController: EWRLS identification of (A, B), then LQR on the estimate."""

import numpy as np
import pytest
from outer_loop_sim import augmented, eq76, simulate

from admittance_bench.control.interfaces import OuterController
from admittance_bench.control.lqr import solve_dare
from admittance_bench.control.outer import IdentifiedController
from admittance_bench.control.outer.seeding import run_seeds
from admittance_bench.errors import ConfigError

S_BAR = np.array([[1.0, -1.0], [-1.0, 1.0]])


def constant(A, B):
    return lambda k: (A[None], B[None])


@pytest.mark.parametrize("mode", ["recursion", "dare"])
@pytest.mark.parametrize("k_frozen", [0.0, 94.0])
def test_identified_reaches_true_model_and_dare_gain(mode, k_frozen):
    A, B = augmented(*eq76(k_frozen))
    K, _ = solve_dare(A[0], B[0], S_BAR, 1.0)
    ctrl = IdentifiedController(mode=mode)
    assert isinstance(ctrl, OuterController)
    gains, _, _ = simulate(ctrl, constant(A[0], B[0]), 400, 1, seed=2, restart_every=50)
    np.testing.assert_allclose(ctrl.A_hat[0], A[0], atol=1e-8)
    np.testing.assert_allclose(ctrl.B_hat[0], B[0], atol=1e-8)
    assert np.linalg.norm(gains[-1, 0] - K) / np.linalg.norm(K) < 1e-6


def test_identified_generic_two_state_system():
    A = np.array([[0.95, 0.2], [-0.1, 0.9]])
    B = np.array([[0.5], [1.0]])
    Q, R = np.diag([1.0, 0.5]), np.array([[0.3]])
    K, _ = solve_dare(A, B, Q, R)
    ctrl = IdentifiedController(R=R, state_weight=Q)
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
