"""The metric functions against answers known in closed form on synthetic trajectories."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from admittance_bench.errors import AdmittanceBenchError, ConfigError
from admittance_bench.metrics import (
    MetricsInputError,
    admittance_block,
    approximation_error,
    force_metrics,
    gain_errors,
    joint_error_metrics,
    node_counts,
    quadratic_cost,
    tracking_block,
    tracking_error,
)

# Keys that must exist in metrics.json blocks (the README lists them).
TRACKING_KEYS = {
    "max_abs_error_rad",
    "rms_error_rad",
    "eval_start_s",
    "approx_error_mean",
    "approx_error_max_abs",
    "nodes_initial",
    "nodes_final",
    "nodes_added",
    "nodes_pruned",
    "controller_us_per_step",
}
LQR_KEYS = {"gain_final", "force_rms_N", "force_peak_abs_N", "force_final_abs_N", "cost"}
CRITIC_KEYS = LQR_KEYS | {"gain_rel_error_mean", "gain_rel_error_final", "gain_norm_rel_error_mean"}

DT = 0.01  # [s]
TIME = np.arange(1200) * DT  # (1200,) 0 .. 11.99 s


def _sinusoid_case(amplitude: float, offset: float) -> tuple[np.ndarray, np.ndarray]:
    """q_d = sin(t/10); q lags by offset + amplitude sin(2 pi t) after 2 s, by 5 rad before."""
    q_d = np.sin(TIME / 10.0)
    error = np.where(TIME < 2.0, 5.0, offset + amplitude * np.sin(2.0 * np.pi * TIME))
    return q_d, q_d - error


def test_tracking_error_of_a_sinusoid_has_known_max_and_rms():
    # Window [2, 11.99] s holds 1000 samples = 10 whole periods of 100 samples each:
    # sum_k sin^2(2 pi k / 100) = 50 per period, so RMS = A / sqrt(2); max = A at t = n + 0.25.
    q_d, q = _sinusoid_case(amplitude=0.037, offset=0.0)
    got = tracking_error(TIME, q_d, q, eval_start_s=2.0)
    assert got["max_abs_error_rad"] == pytest.approx(0.037, rel=1e-12)
    assert got["rms_error_rad"] == pytest.approx(0.037 / math.sqrt(2.0), rel=1e-12)
    assert got["eval_start_s"] == 2.0
    # The 5 rad transient before the window is excluded; from t = 0 it dominates.
    assert tracking_error(TIME, q_d, q, eval_start_s=0.0)["max_abs_error_rad"] == pytest.approx(5.0)


def test_joint_error_metrics_equal_tracking_error_from_the_error_series():
    q_d, q = _sinusoid_case(amplitude=0.016, offset=0.002)
    assert joint_error_metrics(TIME, q_d - q, 2.0) == tracking_error(TIME, q_d, q, 2.0)


def test_window_start_on_a_rounded_sample_time_includes_that_sample():
    time = np.array([0.0, 0.1, 0.2, 0.30000000000000004 - 1e-16, 0.4])
    error = np.array([9.0, 9.0, 9.0, 1.0, 0.5])
    assert joint_error_metrics(time, error, 0.3)["max_abs_error_rad"] == 1.0


def test_approximation_error_gives_signed_mean_and_signed_extreme():
    # e = F - F_hat = -0.5 + 0.3 sin(2 pi t): mean -0.5 over whole periods, extreme -0.8 at
    # t = n + 0.75 s (the paper's PRBFNN: "about -0.5", "about -0.8").
    F = 2.0 * np.cos(TIME)
    e = np.where(TIME < 2.0, 40.0, -0.5 + 0.3 * np.sin(2.0 * np.pi * TIME))
    got = approximation_error(TIME, F, F - e, eval_start_s=2.0)
    assert got["approx_error_mean"] == pytest.approx(-0.5, rel=1e-12)
    assert got["approx_error_max_abs"] == pytest.approx(0.8, rel=1e-12)
    assert got["approx_error_at_max_abs"] == pytest.approx(-0.8, rel=1e-12)
    t_max = got["approx_error_time_at_max_abs_s"]
    assert t_max >= 2.0 and (t_max - 0.75) % 1.0 == pytest.approx(0.0, abs=1e-9)
    # mean |e| = 0.5 (e < 0 throughout the window); RMS^2 = 0.25 + 0.09 / 2.
    assert got["approx_error_mean_abs"] == pytest.approx(0.5, rel=1e-12)
    assert got["approx_error_rms"] == pytest.approx(math.sqrt(0.25 + 0.045), rel=1e-12)


def test_approximation_error_with_nan_propagates_nan():
    F = np.ones(5)
    F_hat = np.array([0.0, 0.0, np.nan, 0.0, 0.0])
    got = approximation_error(np.arange(5.0), F, F_hat, 0.0)
    assert math.isnan(got["approx_error_mean"]) and math.isnan(got["approx_error_at_max_abs"])


def test_node_counts_match_the_paper_bookkeeping():
    assert node_counts(256, 30, 123) == {
        "nodes_initial": 256,
        "nodes_added": 30,
        "nodes_pruned": 123,
        "nodes_final": 163,
    }


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((256, -1, 0), "nodes_added = -1: must be an integer >= 0"),
        ((256, 0, 1.5), "nodes_pruned = 1.5: must be an integer >= 0"),
        ((10, 2, 13), "nodes_pruned = 13: cannot exceed nodes_initial + nodes_added = 12"),
    ],
)
def test_node_counts_reject_impossible_counts(args, message):
    with pytest.raises(MetricsInputError, match=re.escape(message)):
        node_counts(*args)


def test_gain_errors_of_scaled_gains_equal_the_scale_offset():
    # iota_c = s_k iota_lqr: both relative errors are |s_k - 1|.
    k = np.arange(4.0)
    lqr = np.array([[-3.0, 4.0], [-1.0, 1.0], [2.0, 0.5], [0.3, -0.4]])
    s = np.array([3.0, 1.5, 0.5, 1.25])
    got = gain_errors(k, s[:, None] * lqr, lqr, eval_start_s=1.0)
    assert got["gain_rel_error_mean"] == pytest.approx((0.5 + 0.5 + 0.25) / 3.0, rel=1e-12)
    assert got["gain_rel_error_final"] == pytest.approx(0.25, rel=1e-12)
    assert got["gain_rel_error_max"] == pytest.approx(0.5, rel=1e-12)
    assert got["gain_norm_rel_error_mean"] == pytest.approx((0.5 + 0.5 + 0.25) / 3.0, rel=1e-12)
    assert got["gain_norm_rel_error_final"] == pytest.approx(0.25, rel=1e-12)


def test_gain_errors_of_rotated_gains_separate_direction_from_norm():
    # iota_c = R(theta) iota_lqr: same norm (Fig. 16 sees no error), distance 2 sin(theta / 2).
    theta = 0.3
    rot = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    lqr = np.array([[-1.2, 0.7], [-1.1, 0.6], [-1.0, 0.5]])
    got = gain_errors(np.arange(3.0), lqr @ rot.T, lqr[:, None, :], eval_start_s=0.0)
    assert got["gain_rel_error_mean"] == pytest.approx(2.0 * math.sin(theta / 2.0), rel=1e-12)
    assert got["gain_norm_rel_error_mean"] == pytest.approx(0.0, abs=1e-15)


def test_gain_errors_reject_a_zero_lqr_gain_and_bad_shapes():
    with pytest.raises(MetricsInputError, match="gain_lqr is zero at some sample"):
        gain_errors(np.arange(2.0), np.ones((2, 2)), np.zeros((2, 2)), 0.0)
    with pytest.raises(MetricsInputError, match=r"gain has shape \(2, 3\)"):
        gain_errors(np.arange(2.0), np.ones((2, 3)), np.ones((2, 2)), 0.0)
    with pytest.raises(MetricsInputError, match="gain_lqr has 3 samples"):
        gain_errors(np.arange(2.0), np.ones((2, 2)), np.ones((3, 2)), 0.0)


def test_force_metrics_by_hand():
    t = np.arange(4.0)
    f = np.array([3.0, -4.0, 1.0, -2.0])
    got = force_metrics(t, f)
    assert got == {
        "force_rms_N": pytest.approx(math.sqrt(7.5)),
        "force_peak_abs_N": 4.0,
        "force_final_abs_N": 2.0,
    }
    windowed = force_metrics(t, f, eval_start_s=2.0)
    assert windowed["force_rms_N"] == pytest.approx(math.sqrt(2.5))
    assert windowed["force_peak_abs_N"] == 2.0


def test_quadratic_cost_by_hand():
    # S (x - x_d)^2 = 2 * (1 + 1 + 1) = 6; R f^2 = 0.5 * (1 + 1 + 4) = 3.
    x, x_d, f = np.array([1.0, 2.0, 0.0]), np.array([0.0, 1.0, 1.0]), np.array([1.0, -1.0, 2.0])
    assert quadratic_cost(x, x_d, f, S=2.0, R=0.5) == pytest.approx(9.0, rel=1e-14)


def test_quadratic_cost_equals_the_augmented_state_form():
    rng = np.random.default_rng(0)
    x, x_d, f = rng.normal(size=(3, 50))
    S, R = 1.7, 0.3
    S_bar = np.array([[S, -S], [-S, S]])
    by_loop = sum(
        np.array([xi, di]) @ S_bar @ np.array([xi, di]) + R * fi * fi
        for xi, di, fi in zip(x, x_d, f, strict=True)
    )
    assert quadratic_cost(x, x_d, f, S, R) == pytest.approx(by_loop, rel=1e-12)


@pytest.mark.parametrize(
    ("S", "R", "message"),
    [
        (-1.0, 1.0, r"^admittance.S=-1.0 is invalid: allowed is a number S >= 0$"),
        (1.0, 0.0, r"^admittance.R=0.0 is invalid: allowed is a number R > 0$"),
    ],
)
def test_quadratic_cost_rejects_bad_weights(S, R, message):
    with pytest.raises(ConfigError, match=message):
        quadratic_cost(np.zeros(2), np.zeros(2), np.zeros(2), S, R)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: tracking_error(TIME, TIME, TIME, 12.5), r"eval_start_s = 12.5: must lie within"),
        (lambda: tracking_error(TIME, TIME, TIME[:-1], 0.0), r"q has 1199 samples"),
        (lambda: tracking_error(TIME[::-1], TIME, TIME, 0.0), r"time is not strictly increasing"),
        (lambda: tracking_error(TIME, np.ones((1200, 7)), TIME, 0.0), r"q_d has shape \(1200, 7\)"),
    ],
)
def test_bad_inputs_raise_one_line_errors_naming_the_argument(call, message):
    with pytest.raises(AdmittanceBenchError, match=message) as info:
        call()
    assert "\n" not in str(info.value)


def test_blocks_hold_every_contract_key():
    q_d, q = _sinusoid_case(0.01, 0.0)
    tracking = tracking_block(TIME, q_d, q, q_d, q, 2.0, 256, 30, 123, 12.5)
    assert TRACKING_KEYS <= tracking.keys()
    assert tracking["nodes_final"] == 163 and tracking["controller_us_per_step"] == 12.5
    k = np.arange(5.0)
    lqr_gain = np.tile([-0.8, 0.6], (5, 1))
    x, x_d, f = np.linspace(0.1, 0.0, 5), 0.98**k, np.linspace(1.0, 0.1, 5)
    lqr = admittance_block(k, x, x_d, f, lqr_gain, S=1.0, R=1.0)
    critic = admittance_block(k, x, x_d, f, 1.1 * lqr_gain, 1.0, 1.0, gain_lqr=lqr_gain)
    assert LQR_KEYS <= lqr.keys() and CRITIC_KEYS <= critic.keys()
    assert critic["gain_final"] == pytest.approx([-0.88, 0.66])
    assert critic["gain_rel_error_final"] == pytest.approx(0.1)
    assert lqr["cost"] == pytest.approx(quadratic_cost(x, x_d, f, 1.0, 1.0))


@settings(max_examples=50, deadline=None)
@given(arrays(np.float64, st.integers(1, 40), elements=st.floats(-1e3, 1e3)))
def test_rms_never_exceeds_max_abs(error):
    got = joint_error_metrics(np.arange(len(error), dtype=float), error, 0.0)
    assert 0.0 <= got["rms_error_rad"] <= got["max_abs_error_rad"] * (1 + 1e-12)
    assert got["max_abs_error_rad"] == np.max(np.abs(error))


@pytest.mark.parametrize("scale", [1e-200, 6.1e-158, 1.0, 1e200])
def test_rms_keeps_its_precision_for_tiny_and_huge_values(scale):
    error = scale * np.array([3.0, -4.0])
    got = joint_error_metrics(np.arange(2, dtype=float), error, 0.0)["rms_error_rad"]
    assert got == pytest.approx(scale * np.sqrt(12.5), rel=1e-15)  # sqrt((9 + 16) / 2)


def test_safeguard_metrics_sum_the_learners_counts_and_time_the_held_samples():
    from admittance_bench.metrics.admittance import safeguard_metrics

    diag = {
        "safeguard_rejections": [7],
        "gain_bound_rejections": [5],
        "samples_held_at_bound": [40],
    }
    out = safeguard_metrics(diag | {"gain_final": [[0.1, 0.2]]}, 0.01)
    assert out == {
        "safeguard_rejections": 7, "gain_bound_rejections": 5, "time_held_at_gain_bound_s": 0.4,
    }  # fmt: skip
    assert safeguard_metrics({"gain_final": [[0.0, 0.0]]}, 0.01) == {}  # a learner without one


def test_gain_sign_agreement_is_the_fraction_of_the_window_with_the_lqr_signs():
    from admittance_bench.metrics.admittance import gain_errors

    lqr = np.tile([0.3, -0.5], (4, 1))
    gain = np.array([[0.1, -0.2], [0.2, 0.1], [-0.1, -0.4], [0.4, -0.6]])  # signs: ok, no, no, ok
    assert gain_errors(np.arange(4.0), gain, lqr, 0.0)["gain_sign_agreement"] == 0.5
    assert gain_errors(np.arange(4.0), gain, lqr, 3.0)["gain_sign_agreement"] == 1.0
