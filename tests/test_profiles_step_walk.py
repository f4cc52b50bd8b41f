"""The ``step`` and ``random_walk`` profiles: plugin against twin, closed forms, seeds, bounds."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from compliant_cases import PROFILE_CONFIGS, scene_config, slider_xml

from admittance_bench.env.compliant import EnvironmentModel
from admittance_bench.env.presets import discrete_sequence, plugin_config
from admittance_bench.env.profiles import RandomWalkProfile, StepProfile, _splitmix64, random_walk
from admittance_bench.run.compose import compose_config


def stepped_coefficients(config: dict[str, str], samples: int, sub: int = 5) -> np.ndarray:
    """The plugin's (K, C) at each sample k of T = 0.01 s, read at the time mj_step accumulated
    (``sub`` physics steps per sample) (samples, 2)."""
    model = mujoco.MjModel.from_xml_string(slider_xml(scene_config(config), 0.01 / sub))
    d = mujoco.MjData(model)
    out = np.empty((samples, 2))
    for n in range(samples * sub):
        if n % sub == 0:
            mujoco.mj_forward(model, d)
            out[n // sub] = d.sensordata[2:4]
        mujoco.mj_step(model, d)
    return out


def test_splitmix64_known_outputs() -> None:
    # the reference sequence of splitmix64 seeded with 0
    state, outputs = 0, []
    for _ in range(3):
        state, z = _splitmix64(state)
        outputs.append(z)
    assert outputs == [0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4, 0x06C45D188009454F]


def test_step_switches_at_the_samples_in_its_window() -> None:
    config = PROFILE_CONFIGS["step"]  # 500/50 -> 5000/500 on [1, 2.5) s -> 500/50
    KC = stepped_coefficients(config, 400)
    k = np.arange(400)
    hard = (k >= 100) & (k < 250)
    np.testing.assert_array_equal(KC[:, 0], np.where(hard, 5000.0, 500.0))
    np.testing.assert_array_equal(KC[:, 1], np.where(hard, 500.0, 50.0))
    A, B = EnvironmentModel.from_config(scene_config(config)).discrete(k, 0.01)
    np.testing.assert_allclose(A, 0.9, rtol=1e-15)  # C/K = 0.1 s on both sides
    np.testing.assert_allclose(B, np.where(hard, -0.01 / 500, -0.01 / 50), rtol=1e-15)


def test_random_walk_plugin_equals_twin_bit_for_bit_and_holds_after_the_horizon() -> None:
    config = PROFILE_CONFIGS["random_walk"]  # horizon 4 s: samples 0 .. 400
    KC = stepped_coefficients(config, 500, sub=2)
    profile = EnvironmentModel.from_config(scene_config(config)).profile
    assert isinstance(profile, RandomWalkProfile) and profile.samples == 401
    K, C = profile.walk()
    np.testing.assert_array_equal(KC[:401, 0], K)
    np.testing.assert_array_equal(KC[:401, 1], C)
    assert np.all(KC[401:] == KC[400]) and len(np.unique(K)) > 390


def test_random_walk_is_bounded_and_steps_at_most_walk_step() -> None:
    K, C = random_walk(1165.0, 165.0, 0.05, 0.693, 7, 20001)
    for x, x0 in ((K, 1165.0), (C, 165.0)):
        w = np.log(x / x0)
        assert np.all(np.abs(w) <= 0.693 + 1e-12)
        assert np.all(np.abs(np.diff(w)) <= 0.05 + 1e-12)
        assert w.max() > 0.6 and w.min() < -0.6  # it wanders across the whole band
    assert abs(np.corrcoef(np.diff(np.log(K)), np.diff(np.log(C)))[0, 1]) < 0.05  # independent


def test_random_walk_increments_are_uniform_in_plus_minus_walk_step() -> None:
    # a bound never reached: the increments are step (2u - 1), u uniform: mean 0, std step/sqrt(3)
    n, step = 40001, 0.01
    K, C = random_walk(1.0, 1.0, step, 1e6, 3, n)
    for x in (K, C):
        d = np.diff(np.log(x))
        assert abs(d.mean()) < 4 * step / math.sqrt(3 * n)
        assert d.std() == pytest.approx(step / math.sqrt(3), rel=0.02)
        assert d.min() > -step and d.max() < step and d.min() < -0.99 * step


def test_random_walk_reproducible_from_config_and_seed() -> None:
    a = stepped_coefficients(PROFILE_CONFIGS["random_walk"], 200)
    b = stepped_coefficients(PROFILE_CONFIGS["random_walk"], 200)
    other = stepped_coefficients({**PROFILE_CONFIGS["random_walk"], "seed": "8"}, 200)
    assert np.array_equal(a, b) and not np.array_equal(a, other)
    assert np.array_equal(a[0], [1165.0, 165.0]) and np.array_equal(other[0], a[0])


@pytest.mark.parametrize("name", ["step", "random_walk"])
def test_env_options_give_the_plugin_the_oracles_model(name: str) -> None:
    """``env=step``/``env=random_walk``: the plugin's K, C at each sample are the ones the LQR
    oracle's (A_e, B_e) from ``discrete_sequence`` imply, scaled by force_scale."""
    env = compose_config([f"env={name}"]).env
    T, scale, samples = float(env.period_s), float(env.force_scale), 1600
    A, B = discrete_sequence(env, samples)
    C = -T / B  # normalized
    K = (1 - A) * C / T
    KC = stepped_coefficients(plugin_config(env, site="tip", surface="surface"), samples, sub=1)
    np.testing.assert_allclose(KC[:, 1], scale * C, rtol=1e-12)
    np.testing.assert_allclose(KC[:, 0], scale * K, rtol=1e-12)
    assert len(np.unique(KC[:, 0])) == (2 if name == "step" else samples)


def test_step_profile_broadcasts_a_batch() -> None:
    prof = StepProfile(1.0, 0.1, np.array([5.0, 7.0]), 0.5, 0.02, 0.05)
    K, _ = prof.coefficients(np.array([[0.0], [0.02], [0.049], [0.05]]))  # (4, 1) vs (2,)
    np.testing.assert_array_equal(K, [[1.0, 1.0], [5.0, 7.0], [5.0, 7.0], [1.0, 1.0]])
