"""The sensor in the loops: the controllers read the measured force, the series keep the true one,
and the rows of a batch read what their single runs read."""

from __future__ import annotations

import numpy as np

from admittance_bench.run.compose import compose_config
from admittance_bench.run.full_stack import stack_pass
from admittance_bench.run.tracking import episode_pass

SHORT_STACK = [
    "experiment=full_stack", "recorder=off", "experiment.record_timings=false",
    "experiment.full_stack.settle_s=0.2", "experiment.full_stack.duration_s=0.6",
    "experiment.full_stack.eval_start_s=0.3",
]  # fmt: skip
SHORT_TRACKING = [
    "experiment=tracking", "recorder=off", "experiment.record_timings=false",
    "experiment.tracking.duration_s=0.3", "experiment.tracking.eval_start_s=0.1",
]  # fmt: skip
LABEL = "full_stack/critic+prbfnn"


def quiet(_: str) -> None:
    pass


def stack(*extra: str, seeds: tuple[int, ...] = (0,)) -> list:
    cfgs = [compose_config([*SHORT_STACK, *extra, f"seed={s}"]) for s in seeds]
    return stack_pass(cfgs, "outer", "inner", quiet)


def test_full_stack_controllers_read_a_biased_force_and_the_series_keep_the_true_one() -> None:
    ((_, _, ideal),) = stack()
    ((_, _, biased),) = stack("sensor.bias_N=[-1.5,0.5,0.25]")
    f_true, f_meas = biased[f"{LABEL}/force_N"], biased[f"{LABEL}/force_measured_N"]
    assert np.array_equal(ideal[f"{LABEL}/force_measured_N"], ideal[f"{LABEL}/force_N"])
    # bias only: the measured normal force is the true one plus u . b, the same at every sample
    offset = f_meas - f_true
    assert abs(offset.mean()) > 0.1 and np.ptp(offset) < 1e-12
    assert np.all(f_true <= 0.0)  # the true force: the plugin's, which never pulls
    # the series "force" (what the metrics score) is the true force, normalized
    scale = float(compose_config(SHORT_STACK).env.force_scale)
    np.testing.assert_allclose(biased[f"{LABEL}/force"] * scale, f_true, rtol=1e-15)
    # the controllers read the bias: the runs part
    assert not np.array_equal(ideal[f"{LABEL}/x_r"], biased[f"{LABEL}/x_r"])


def test_full_stack_rows_with_a_noisy_sensor_equal_their_single_runs() -> None:
    sensor = ["sensor=wrist_ft"]
    batch = stack(*sensor, seeds=(0, 1))
    for b, seed in enumerate((0, 1)):
        ((_, _, alone),) = stack(*sensor, seeds=(seed,))
        _, _, row = batch[b]
        for key, value in alone.items():
            assert np.array_equal(value, row[key], equal_nan=True), key
    measured = [batch[b][2][f"{LABEL}/force_measured_N"] for b in (0, 1)]
    assert not np.array_equal(measured[0], measured[1])  # each run its own noise


def test_tracking_reads_the_sensor_in_free_motion() -> None:
    def run(*extra: str) -> dict:
        ((_, series),) = episode_pass([compose_config([*SHORT_TRACKING, *extra])], "inner", quiet)
        return series

    ideal, biased = run(), run("sensor.bias_N=[0.0,0.0,-4.0]")
    name = "tracking/prbfnn/force_measured_N"
    assert not ideal[name].any()
    np.testing.assert_array_equal(biased[name], np.broadcast_to([0.0, 0.0, -4.0], (300, 3)))
    # tau_e = J^T f of the (biased) reading reaches the controller: the joints move otherwise
    assert not np.array_equal(ideal["tracking/prbfnn/q"], biased["tracking/prbfnn/q"])
