"""The numpy reference of the compliant environment: profiles, force law, discrete model, (76)."""

from __future__ import annotations

import numpy as np
import pytest
from compliant_cases import BAD_CONFIGS, PROFILE_CONFIGS, with_sites

from admittance_bench.env.compliant import (
    ConstantProfile,
    EnvironmentModel,
    PaperProfile,
    PiecewiseProfile,
    SinusoidProfile,
    paper_c,
    paper_eq76,
    sample_index,
)
from admittance_bench.errors import ConfigError


def paper_env(**kwargs: float) -> EnvironmentModel:
    return EnvironmentModel(PaperProfile(**kwargs))


# ---------------------------------------------------------------------------- eq. (76)


def test_eq76_at_hand_computed_samples() -> None:
    # k = 0: c = 0.15 * 1.1 = 0.165; k = 10 pi: sin(0.5 pi) = 1, c = 0.315
    A, B = paper_eq76(np.array([0.0, 10 * np.pi]))
    np.testing.assert_allclose(A, [0.99 - 0.01 / 0.165, 0.99 - 0.01 / 0.315], rtol=1e-15)
    np.testing.assert_allclose(B, [-0.01 / 0.165, -0.01 / 0.315], rtol=1e-15)
    assert paper_c(20 * np.pi * 1.5) == pytest.approx(0.15 * 0.1, rel=1e-12)  # sin = -1


def test_paper_discrete_model_is_eq76_at_the_paper_period() -> None:
    k = np.arange(0, 5000)
    A76, B76 = paper_eq76(k)
    A, B = paper_env(scale=1.0).discrete(k, 0.01)
    np.testing.assert_allclose(A, A76, rtol=1e-13)
    np.testing.assert_allclose(B, B76, rtol=1e-13)
    # the force scale s leaves A_e unchanged and divides B_e by s (N instead of normalized units)
    A_s, B_s = paper_env().discrete(k, 0.01)
    np.testing.assert_allclose(A_s, A76, rtol=1e-13)
    np.testing.assert_allclose(B_s * 1000.0, B76, rtol=1e-13)


def test_paper_rate_scales_the_variation() -> None:
    k = np.arange(0, 300)
    A, _ = paper_env(scale=1.0, rate=20.0).discrete(k, 0.01)
    A76, _ = paper_eq76(20 * k)
    np.testing.assert_allclose(A, A76, rtol=1e-13)


def test_discrete_model_inverts_to_the_continuous_coefficients() -> None:
    env = paper_env(scale=321.0, period=0.02, rate=3.0)
    k, T = np.arange(0, 400), 0.02
    A, B = env.discrete(k, T)
    C = -T / B
    np.testing.assert_allclose(C, env.damping(k * T), rtol=1e-12)
    np.testing.assert_allclose((1 - A) * C / T, env.stiffness(k * T), rtol=1e-12)


def test_discrete_model_is_one_explicit_euler_step() -> None:
    env = EnvironmentModel(SinusoidProfile(900.0, 40.0, 300.0, 0.7, 0.3, -25.0, 1.3, -1.0))
    rng = np.random.default_rng(0)
    T = 0.005
    for k in rng.integers(0, 2000, 20):
        x, f = rng.normal(0, 0.01), rng.normal(0, 5.0)
        K, C = env.stiffness(k * T), env.damping(k * T)
        x_dot = (-f - K * x) / C  # C x' + K x = -f
        A, B = env.discrete(k, T)
        assert A * x + B * f == pytest.approx(x + T * x_dot, rel=1e-12, abs=1e-15)


def test_discrete_rejects_zero_damping_and_bad_periods() -> None:
    with pytest.raises(
        ConfigError, match="^damping=0.0 is invalid: allowed is a profile with damping C > 0"
    ):
        EnvironmentModel(ConstantProfile(100.0, 0.0)).discrete(3, 0.01)
    with pytest.raises(ConfigError, match=r"^period=0.0 is invalid: allowed is > 0 \[s\]$"):
        paper_env().discrete(3, 0.0)


# ---------------------------------------------------------------------------- sample index


def test_sample_index_survives_accumulated_time() -> None:
    t_1010 = sum([0.002] * 1010)  # the rounding the tolerance is for: 2.019999999999999
    assert t_1010 < 2.02 and np.floor(t_1010 / 0.01) == 201 and sample_index(t_1010, 0.01) == 202
    t, dt, T = 0.0, 0.002, 0.01
    expected_wrong = 0
    for n in range(1, 200_001):
        t += dt  # as mj_step accumulates d.time
        if n % 5 == 0:
            assert sample_index(t, T) == n // 5
            expected_wrong += np.floor(t / T) != n // 5
    assert expected_wrong > 1000  # without the tolerance, floor(t/T) would be off this often
    assert sample_index(0.01 - 1e-6, 0.01) == 0  # a genuinely earlier time stays in sample 0


# ---------------------------------------------------------------------------- profiles


def test_profiles_at_closed_form_instants() -> None:
    sinus = SinusoidProfile(900.0, 40.0, 300.0, 0.5, 0.0, -25.0, 0.25, np.pi / 2)
    K, C = sinus.coefficients(np.array([0.0, 0.5, 1.0]))  # sin(pi t), sin(pi/2 t + pi/2)
    np.testing.assert_allclose(K, [900.0, 1200.0, 900.0], atol=1e-12)
    np.testing.assert_allclose(C, [15.0, 40.0 - 25.0 * np.cos(np.pi / 4), 40.0], atol=1e-12)
    piece = PiecewiseProfile((0.0, 0.5, 1.25), (500.0, 1500.0, 0.0), (10.0, 30.0, 5.0))
    K, C = piece.coefficients(np.array([-1.0, 0.0, 0.4999, 0.5, 1.2, 1.25, 100.0]))
    np.testing.assert_array_equal(K, [500, 500, 500, 1500, 1500, 0, 0])
    np.testing.assert_array_equal(C, [10, 10, 10, 30, 30, 5, 5])
    K, C = ConstantProfile(800.0, 15.0).coefficients(np.zeros((2, 3)))
    assert K.shape == C.shape == (2, 3) and np.all(K == 800.0) and np.all(C == 15.0)


def test_batch_of_environments_broadcasts() -> None:
    rates = np.array([0.5, 1.0, 20.0])
    scales = np.array([1.0, 10.0, 1000.0])
    env = paper_env(scale=scales, rate=rates)
    k = np.arange(0, 50)[:, None]  # (T, 1) against (B,)
    A, B = env.discrete(k, 0.01)
    assert A.shape == B.shape == (50, 3)
    for j in range(3):
        A_j, B_j = paper_env(scale=float(scales[j]), rate=float(rates[j])).discrete(k[:, 0], 0.01)
        np.testing.assert_array_equal(A[:, j], A_j)
        np.testing.assert_array_equal(B[:, j], B_j)


# ---------------------------------------------------------------------------- force law


def test_force_law_unilateral_and_clamped() -> None:
    env = EnvironmentModel(ConstantProfile(1000.0, 20.0))
    delta = np.array([-0.01, 0.0, 0.01, 0.01, 0.01])
    rate = np.array([-1.0, -1.0, 0.0, 0.5, -1.0])
    np.testing.assert_allclose(env.force(delta, rate, 0.0), [0.0, 0.0, -10.0, -20.0, 0.0])
    loose = EnvironmentModel(ConstantProfile(1000.0, 20.0), clamp=False)
    np.testing.assert_allclose(loose.force(delta, rate, 0.0), [0.0, 0.0, -10.0, -20.0, 10.0])


# ---------------------------------------------------------------------------- config parsing


@pytest.mark.parametrize("name", sorted(PROFILE_CONFIGS))
def test_from_config_builds_each_profile(name: str) -> None:
    config = {"site": "tip", "surface": "surface", **PROFILE_CONFIGS[name]}
    env = EnvironmentModel.from_config(config)
    assert env.profile.name == config["profile"]
    assert env.clamp == (config.get("clamp", "true") == "true")
    assert (env.site, env.surface) == ("tip", "surface")


def test_from_config_paper_defaults() -> None:
    env = EnvironmentModel.from_config({"site": "a", "surface": "b", "profile": "paper"})
    assert env.profile == PaperProfile(scale=1000.0, period=0.01, rate=1.0)
    assert env.stiffness(0.0) == pytest.approx(1000.0 * 1.165) and env.damping(0.0) == 165.0


@pytest.mark.parametrize(("config", "start", "rest"), BAD_CONFIGS, ids=[c[1] for c in BAD_CONFIGS])
def test_from_config_rejects_what_the_plugin_rejects(config, start, rest) -> None:
    with pytest.raises(ConfigError) as err:
        EnvironmentModel.from_config(with_sites(config))
    message = str(err.value)
    assert message.startswith(start) and rest in message, message
