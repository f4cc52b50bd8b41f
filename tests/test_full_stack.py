"""The full stack's reference smoothing and the integral x_r reading against closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from admittance_bench.config.validate import validate
from admittance_bench.control.admittance import augmented_system, augmented_weights
from admittance_bench.control.lqr import solve_dare
from admittance_bench.env.presets import discrete_sequence
from admittance_bench.errors import ConfigError
from admittance_bench.run.compose import compose_config
from admittance_bench.run.full_stack import Smoother, stack_pass


def test_smoother_step_response_is_the_critically_damped_closed_form() -> None:
    omega, dt = 60.0, 1e-4
    smoother = Smoother(omega, 2)
    t = dt * np.arange(1, 2001)
    rows = np.array([smoother.step(np.array([1.0, 0.0]), dt)[0] for _ in t])  # (T, 2)
    assert np.all(rows[:, 1] == 0.0)  # rows are independent: row 1 stays at rest
    x = rows[:, 0]
    exact = 1.0 - (1.0 + omega * t) * np.exp(-omega * t)  # x'' = w^2 (1 - x) - 2 w x', at rest
    assert np.max(np.abs(x - exact)) < 0.01  # first order in omega dt = 0.006
    assert np.all(x <= 1.0)  # critically damped: no overshoot


def test_smoother_off_passes_the_reference_through() -> None:
    smoother = Smoother(0.0, 1)
    smoother.x[:] = 0.5
    x, v = smoother.step(np.array([0.7]), 1e-3)
    assert x.tolist() == [0.7] and v.tolist() == [0.0]


def test_smoother_rejects_a_negative_bandwidth() -> None:
    cfg = compose_config(["experiment=full_stack", "experiment.full_stack.smoothing_rad_s=-1"])
    with pytest.raises(ConfigError, match="smoothing_rad_s=-1"):
        validate(cfg)


def test_bad_length_scale_is_a_one_line_config_error() -> None:
    cfg = compose_config(["experiment=full_stack", "experiment.full_stack.length_scale_m=0"])
    with pytest.raises(ConfigError, match="experiment.full_stack.length_scale_m=0"):
        validate(cfg)


def test_integral_reading_settles_on_the_admittance_model() -> None:
    """Fixed iota, constant x_d (G = 1), constant environment, exact inner loop: the integral's
    fixed point f_e = iota_x x + iota_d x_d with f_e = -K x gives
    x = -iota_d x_d / (K + iota_x) and f_e = -K x (K normalized by force_scale)."""
    iota_x, iota_d, depth = 0.3, -0.5, 0.02
    cfg = compose_config([
        "experiment=full_stack", "recorder=off", "env=constant", "admittance.G=1.0",
        "outer=fixed", f"outer.gain=[{iota_x},{iota_d}]",
        "inner=computed_torque", "inner@baseline_inner=computed_torque",
        "experiment.full_stack.settle_s=0.2", "experiment.full_stack.duration_s=2.0",
        "experiment.full_stack.eval_start_s=1.0", "experiment.full_stack.xd_restart_s=0",
        f"experiment.full_stack.depth_m={depth}", "experiment.full_stack.integral_gain=0.05",
    ])  # fmt: skip
    ((_, _, series),) = stack_pass([cfg], "outer", "inner", lambda _: None)
    stiffness = float(cfg.env.stiffness)  # normalized [per m]
    x_expected = -iota_d * depth / (stiffness + iota_x)
    x = series["full_stack/fixed+computed_torque/x"]
    force = series["full_stack/fixed+computed_torque/force_N"]
    assert x[-1] == pytest.approx(x_expected, rel=1e-3)
    assert force[-1] == pytest.approx(
        -float(cfg.env.force_scale) * stiffness * x_expected, rel=1e-3
    )


def test_a_learners_full_loop_block_scores_it_against_the_recursion_the_dare_and_the_oracle():
    """A fixed gain equal to the frozen DARE's on env=constant: zero error against the DARE, the
    recursion's error, and model_replay_cost_ratio: the gains replayed on model (4) over the
    loop's x_d,
    against the recursion's (the forward recursion from P(0) = 0 is not the finite-horizon
    optimum: its first gains are myopic, so a ratio below 1 is possible)."""
    cfg0 = compose_config(["experiment=full_stack", "env=constant"])
    A_e, B_e = discrete_sequence(cfg0.env, 1)
    A, B = augmented_system(A_e[0], B_e[0], float(cfg0.admittance.G))
    Q, R = augmented_weights(float(cfg0.admittance.S), float(cfg0.admittance.R))
    K, _ = solve_dare(A.reshape(2, 2), B.reshape(2, 1), Q, R)
    cfg = compose_config([
        "experiment=full_stack", "recorder=off", "env=constant", "outer=fixed",
        f"outer.gain=[{float(K[0, 0])!r},{float(K[0, 1])!r}]",
        "inner=computed_torque", "experiment.full_stack.settle_s=0.2",
        "experiment.full_stack.duration_s=1.0", "experiment.full_stack.eval_start_s=0.5",
    ])  # fmt: skip
    ((adm, _, series),) = stack_pass([cfg], "outer", "inner", lambda _: None)
    assert adm["gain_rel_error_dare_mean"] == pytest.approx(0.0, abs=1e-12)
    lqr = series["full_stack/fixed+computed_torque/gain_lqr"]
    window = series["full_stack/fixed+computed_torque/time"] >= 0.5
    expected = np.linalg.norm(K[0] - lqr[window], axis=1) / np.linalg.norm(lqr[window], axis=1)
    assert adm["gain_rel_error_mean"] == pytest.approx(float(expected.mean()), rel=1e-12)
    x_d = series["full_stack/fixed+computed_torque/x_d"]

    def replay_cost(gains):
        x, cost = 0.0, 0.0
        for k, xd in enumerate(x_d):
            f = gains[k][0] * x + gains[k][1] * xd
            cost += (x - xd) ** 2 + f**2  # S = R = 1
            x = A_e[0] * x + B_e[0] * f
        return cost

    ours, oracle = replay_cost([K[0]] * len(x_d)), replay_cost(lqr)
    assert adm["greedy_cost"] == pytest.approx(ours, rel=1e-9)
    assert adm["model_replay"] == "stable" and "cost_ratio" not in adm
    assert adm["model_replay_cost_ratio"] == pytest.approx(ours / oracle, rel=1e-9)
    assert adm["gain_norm_max"] == pytest.approx(float(np.linalg.norm(K)), rel=1e-12)
