"""The force sensor against closed forms: bias, filter step response, exact delay, noise."""

from __future__ import annotations

import math

import numpy as np
import pytest

from admittance_bench.config.validate import validate
from admittance_bench.env.sensor import BLOCK, ForceSensor
from admittance_bench.errors import ConfigError
from admittance_bench.run.compose import compose_config

DT = 1e-3


def reads(sensor: ForceSensor, forces: np.ndarray) -> np.ndarray:
    """Readings (T, B, 3) of forces (T, B, 3), one per step."""
    return np.array([sensor.read(f) for f in forces])


def test_ideal_sensor_returns_the_force_exactly() -> None:
    sensor = ForceSensor(2, [0, 1], DT)
    force = np.random.default_rng(0).normal(0, 10, (2, 3))
    out = sensor.read(force)
    assert sensor.ideal and np.array_equal(out, force) and out is not force


def test_bias_is_added_exactly() -> None:
    sensor = ForceSensor(2, [0, 1], DT, bias_N=[0.5, -1.0, 2.0])
    forces = np.random.default_rng(1).normal(0, 10, (5, 2, 3))
    np.testing.assert_array_equal(reads(sensor, forces), forces + [0.5, -1.0, 2.0])


@pytest.mark.parametrize("cutoff", [5.0, 50.0])
def test_lowpass_step_response_is_the_first_order_closed_form(cutoff: float) -> None:
    sensor = ForceSensor(1, [0], DT, lowpass_hz=cutoff)
    forces = np.zeros((400, 1, 3))
    forces[1:, 0] = [1.0, -2.0, 0.0]  # a step at read 1, from rest
    y = reads(sensor, forces)[:, 0]
    k = np.arange(400)
    tau = 1.0 / (2.0 * math.pi * cutoff)
    exact = 1.0 - np.exp(-k * DT / tau)  # tau y' + y = 1 sampled at t = k dt
    np.testing.assert_allclose(y[:, 0], exact, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(y[:, 1], -2.0 * exact, rtol=1e-12, atol=1e-15)
    assert np.all(y[:, 2] == 0.0)


def test_lowpass_starts_at_its_first_input_without_transient() -> None:
    sensor = ForceSensor(1, [0], DT, lowpass_hz=10.0)
    y = reads(sensor, np.full((50, 1, 3), 3.0))
    np.testing.assert_allclose(y, 3.0, rtol=1e-15)


@pytest.mark.parametrize("delay", [1, 7, BLOCK + 3])
def test_delay_is_exact(delay: int) -> None:
    sensor = ForceSensor(2, [0, 1], DT, delay_samples=delay)
    forces = np.random.default_rng(2).normal(0, 5, (delay + 300, 2, 3))
    out = reads(sensor, forces)
    np.testing.assert_array_equal(out[delay:], forces[:-delay])
    np.testing.assert_array_equal(out[:delay], np.broadcast_to(forces[0], out[:delay].shape))


def test_delay_follows_the_filter() -> None:
    forces = np.random.default_rng(3).normal(0, 5, (200, 1, 3))
    filtered = reads(ForceSensor(1, [0], DT, lowpass_hz=30.0), forces)
    delayed = reads(ForceSensor(1, [0], DT, lowpass_hz=30.0, delay_samples=4), forces)
    np.testing.assert_array_equal(delayed[4:], filtered[:-4])


def test_noise_statistics_raw_and_filtered() -> None:
    n, steps, std = 4, 20000, 0.3
    w = reads(ForceSensor(n, [0, 1, 2, 3], DT, noise_std_N=std), np.zeros((steps, n, 3)))
    flat = w.reshape(steps, n * 3)  # 12 streams: rows x axes
    assert np.all(np.abs(flat.mean(axis=0)) < 4 * std / math.sqrt(steps))
    np.testing.assert_allclose(flat.std(axis=0), std, rtol=4 / math.sqrt(2 * steps))
    corr = np.corrcoef(flat.T)
    assert np.all(np.abs(corr[~np.eye(12, dtype=bool)]) < 4 / math.sqrt(steps))  # independent
    lag1 = np.mean(flat[1:] * flat[:-1], axis=0) / std**2
    assert np.all(np.abs(lag1) < 4 / math.sqrt(steps))  # white
    # after the filter: std sqrt((1 - a) / (1 + a)); samples correlated over 1/(1 - a) steps
    cutoff = 20.0
    a = math.exp(-2 * math.pi * cutoff * DT)
    y = reads(ForceSensor(1, [9], DT, noise_std_N=std, lowpass_hz=cutoff), np.zeros((steps, 1, 3)))[
        1000:, 0
    ]  # the start-up (y_0 = the first raw value) forgotten
    effective = len(y) * (1 - a) / (1 + a)  # independent samples of an AR(1) variance estimate
    np.testing.assert_allclose(
        y.std(axis=0), std * math.sqrt((1 - a) / (1 + a)), rtol=4 / math.sqrt(2 * effective)
    )


def test_rows_are_single_runs_bit_for_bit_and_seeded() -> None:
    kwargs = {"noise_std_N": 0.2, "bias_N": [0.1, 0.0, -0.1], "lowpass_hz": 40.0,
              "delay_samples": 3}  # fmt: skip
    forces = np.random.default_rng(4).normal(0, 5, (2 * BLOCK + 50, 3, 3))
    batch = reads(ForceSensor(3, [5, 6, 7], DT, **kwargs), forces)
    for b, seed in enumerate([5, 6, 7]):
        alone = reads(ForceSensor(1, [seed], DT, **kwargs), forces[:, b : b + 1])
        assert np.array_equal(batch[:, b], alone[:, 0])
    again = ForceSensor(3, [5, 6, 7], DT, **kwargs)
    assert np.array_equal(reads(again, forces), batch)
    again.reset()  # the streams start over
    assert np.array_equal(reads(again, forces[:10]), batch[:10])
    other = reads(ForceSensor(3, [5, 6, 8], DT, **kwargs), forces)
    assert np.array_equal(other[:, :2], batch[:, :2]) and not np.array_equal(
        other[:, 2], batch[:, 2]
    )


@pytest.mark.parametrize(
    ("override", "line"),
    [
        ("sensor.noise_std_N=-0.1", "sensor.noise_std_N=-0.1 is invalid: allowed is a number >= 0"),
        ("sensor.bias_N=[1.0,2.0]", "sensor.bias_N=[1.0, 2.0] is invalid: allowed is 3 finite"),
        ("sensor.lowpass_hz=500", "sensor.lowpass_hz=500.0 is invalid: allowed is 0 (off) or a "
         "cutoff below the physics step's Nyquist frequency 500 Hz"),
        ("sensor.lowpass_hz=-1", "sensor.lowpass_hz=-1.0 is invalid"),
        ("sensor.delay_samples=-2", "sensor.delay_samples=-2 is invalid: allowed is an integer in"),
        ("sensor.delay_samples=1000000", "sensor.delay_samples=1000000 is invalid"),
    ],
)  # fmt: skip
def test_bad_sensor_values_are_one_line(override: str, line: str) -> None:
    with pytest.raises(ConfigError) as err:
        validate(compose_config([override]))
    assert str(err.value).startswith(line) and "\n" not in str(err.value), str(err.value)


def test_sensor_options_compose_and_validate() -> None:
    cfg = compose_config([])
    assert cfg.sensor.name == "ideal"
    assert ForceSensor.from_config(cfg.sensor, 1, [0], DT).ideal
    cfg = compose_config(["sensor=wrist_ft"])
    validate(cfg)
    assert not ForceSensor.from_config(cfg.sensor, 2, [0, 1], DT).ideal
