"""LQRController: the time-varying gain of (27) on the true model, batched, and the DARE option."""

import numpy as np
import pytest
from outer_loop_sim import augmented, eq76, simulate

from admittance_bench.control.interfaces import OuterController
from admittance_bench.control.lqr import riccati_recursion, solve_dare
from admittance_bench.control.outer import LQRController
from admittance_bench.errors import ConfigError

S_BAR = np.array([[1.0, -1.0], [-1.0, 1.0]])


def test_lqr_controller_equals_riccati_recursion_on_eq76():
    T = 300
    ctrl = LQRController(lambda k: eq76(k), S=1.0, R=1.0, G=0.98)
    assert isinstance(ctrl, OuterController)
    ctrl.reset(1, 0)
    gains = np.stack([ctrl.admittance_gain(k)[0] for k in range(T)])
    A_seq, B_seq = augmented(*eq76(np.arange(T)))
    K_seq = riccati_recursion(A_seq, B_seq, S_BAR, 1.0)
    np.testing.assert_array_equal(gains, K_seq)


def test_lqr_controller_skipping_samples_still_advances_the_recursion():
    ctrl = LQRController(lambda k: eq76(k))
    ctrl.reset(1, 0)
    A_seq, B_seq = augmented(*eq76(np.arange(50)))
    K_seq = riccati_recursion(A_seq, B_seq, S_BAR, 1.0)
    np.testing.assert_array_equal(ctrl.admittance_gain(49)[0], K_seq[49])
    np.testing.assert_array_equal(ctrl.admittance_gain(49)[0], K_seq[49])  # idempotent
    with pytest.raises(ConfigError, match="^k=3 is invalid: allowed is a sample k >= the current"):
        ctrl.admittance_gain(3)


def test_lqr_controller_dare_mode_and_convergence_on_a_constant_environment():
    a, b = eq76(40.0)
    A, B = augmented(a, b)
    K_dare, _ = solve_dare(A[0], B[0], S_BAR, 1.0)
    dare = LQRController(lambda k: (a, b), mode="dare")
    rec = LQRController(lambda k: (a, b))
    dare.reset(2, 0)
    rec.reset(2, 0)
    np.testing.assert_array_equal(dare.admittance_gain(0), np.stack([K_dare, K_dare]))
    np.testing.assert_allclose(rec.admittance_gain(1000), np.stack([K_dare, K_dare]), rtol=1e-10)


def test_lqr_controller_act_is_the_admittance_model_58():
    ctrl = LQRController(lambda k: eq76(k))
    ctrl.reset(2, 0)
    chi = np.array([[0.3, -1.0], [2.0, 0.5]])
    gain = ctrl.admittance_gain(10)
    np.testing.assert_array_equal(ctrl.act(chi, 10), np.einsum("bmn,bn->bm", gain, chi))
    assert ctrl.act(chi, 10).shape == (2, 1) and gain.shape == (2, 1, 2)


def test_lqr_controller_batched_equals_single_runs_with_different_environments():
    rates = np.array([0.05, 0.01, 0.002])

    def system(k, r=rates):
        return augmented(*eq76(k, r))

    g_b, chi_b, _ = simulate(LQRController(lambda k: eq76(k, rates)), system, 200, 3, 0, 50)
    for i, r in enumerate(rates):
        g1, chi1, _ = simulate(
            LQRController(lambda k, r=r: eq76(k, r)),
            lambda k, r=r: augmented(*eq76(k, r)),
            200,
            1,
            0,
            50,
            restart_ids=[i],
        )
        np.testing.assert_array_equal(g1[:, 0], g_b[:, i])
        np.testing.assert_array_equal(chi1[:, 0], chi_b[:, i])


def test_lqr_controller_generic_system_model():
    A = np.array([[[1.0, 0.1], [0.0, 1.0]]])
    B = np.array([[[0.0], [0.1]]])
    ctrl = LQRController(system_model=lambda k: (A, B), state_weight=np.eye(2), R=0.1)
    ctrl.reset(1, 0)
    K, _ = solve_dare(A[0], B[0], np.eye(2), 0.1)
    np.testing.assert_allclose(ctrl.admittance_gain(3000)[0], K, rtol=1e-9)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({}, "exactly one of the environment's model and system_model"),
        ({"system_model": "abc"}, "^outer.system_model='abc' is invalid: allowed is a function"),
        ({"env_model": eq76, "system_model": eq76}, "exactly one"),
        (
            {"env_model": eq76, "mode": "bogus"},
            "^outer.mode='bogus' is invalid: allowed is recursion or",
        ),
        ({"env_model": eq76, "R": -1.0}, "admittance.R"),
        ({"env_model": eq76, "G": float("nan")}, "admittance.G"),
    ],
)
def test_lqr_controller_rejects_bad_config(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        LQRController(**kwargs)
