"""The optimal-admittance problem (53)-(58): augmented system, cost and modified reference."""

import numpy as np
import pytest

from admittance_bench.control.admittance import (
    augmented_model,
    augmented_system,
    augmented_weights,
    modified_reference,
    stage_cost,
)
from admittance_bench.errors import ConfigError


def test_augmented_system_55_56():
    A, B = augmented_system(np.array([0.9, 0.5]), np.array([-0.1, -0.2]), 0.98)
    np.testing.assert_array_equal(A, [[[0.9, 0.0], [0.0, 0.98]], [[0.5, 0.0], [0.0, 0.98]]])
    np.testing.assert_array_equal(B, [[[-0.1], [0.0]], [[-0.2], [0.0]]])
    A1, B1 = augmented_model(lambda k: (0.9, -0.1), 0.5)(3)
    assert A1.shape == (1, 2, 2) and B1.shape == (1, 2, 1) and A1[0, 1, 1] == 0.5


def test_cost_57_equals_cost_53():
    S, R = 2.5, 0.7
    S_bar, R_bar = augmented_weights(S, R)
    rng = np.random.default_rng(0)
    chi, f = rng.normal(size=(5, 2)), rng.normal(size=(5, 1))
    expected = S * (chi[:, 0] - chi[:, 1]) ** 2 + R * f[:, 0] ** 2
    np.testing.assert_allclose(stage_cost(chi, f, S_bar, R_bar), expected, rtol=1e-12)


def test_modified_reference_satisfies_the_admittance_model():
    iota = np.array([[[0.35, -0.5]], [[-2.0, 1.0]]])
    f_e, x_d = np.array([0.2, -1.0]), np.array([1.0, 0.3])
    x_r, guarded = modified_reference(f_e, x_d, iota)
    assert not guarded.any()
    np.testing.assert_allclose(iota[:, 0, 0] * x_r + iota[:, 0, 1] * x_d, f_e, rtol=1e-12)


def test_modified_reference_guards_vanishing_iota_x():
    iota = np.array([[[0.0, -0.5]], [[1e-12, 1.0]], [[np.nan, 1.0]], [[0.5, 1.0]]])
    x_r, guarded = modified_reference(np.ones(4), np.array([1.0, 2.0, 3.0, 4.0]), iota)
    assert guarded.tolist() == [True, True, True, False]
    np.testing.assert_array_equal(x_r[:3], [1.0, 2.0, 3.0])  # no modification: x_r = x_d
    assert x_r[3] == pytest.approx((1.0 - 4.0) / 0.5)


def test_modified_reference_tracks_the_lqr_closed_loop():
    # With perfect tracking (x = x_r) the measured force of the environment model is f = iota chi.
    iota = np.array([[[0.35, -0.53]]])
    x, x_d = np.array([0.2]), np.array([1.0])
    f_e = iota[:, 0, 0] * x + iota[:, 0, 1] * x_d
    x_r, _ = modified_reference(f_e, x_d, iota)
    np.testing.assert_allclose(x_r, x, rtol=1e-12)


@pytest.mark.parametrize(
    "call,match",
    [
        (
            lambda: augmented_weights(-1.0, 1.0),
            "^admittance.S=-1.0 is invalid: allowed is a number S >= 0",
        ),
        (
            lambda: augmented_weights(1.0, 0.0),
            "^admittance.R=0.0 is invalid: allowed is a number R",
        ),
        (lambda: augmented_system(0.9, -0.1, float("inf")), "admittance.G"),
        (lambda: augmented_system(np.ones((2, 2)), -0.1, 0.98), r"^A_e.shape=\(2, 2\) is invalid"),
        (lambda: modified_reference(1.0, 1.0, np.ones((1, 2))), r"^iota.shape=\(1, 2\) is invalid"),
    ],
)
def test_admittance_rejects_bad_input(call, match):
    with pytest.raises(ConfigError, match=match):
        call()
