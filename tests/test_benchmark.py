"""experiment=benchmark: the documented keys, their consistency, the config checks (no timings)."""

from __future__ import annotations

import json
import math
import re
import statistics
import sys
from pathlib import Path

import pytest

from admittance_bench.errors import ConfigError
from admittance_bench.report.speed_table import benchmark_table
from admittance_bench.run.app import run
from admittance_bench.run.benchmark import (
    batched_closed_loop_us_per_sim_step,
    peak_rss_mib,
    physics_steps,
    run_benchmark,
    stack_config,
)
from admittance_bench.run.compose import compose_config

# tiny settings: 2 runs of 50 bare steps, 2 x 2 closed-loop episodes of (0.05 + 0.1) s
TINY = [
    "experiment=benchmark",
    "recorder=off",
    "experiment.benchmark.steps=50",
    "experiment.benchmark.repeats=2",
    "experiment.benchmark.episode_s=0.1",
    "experiment.benchmark.settle_s=0.05",
    # recording on a "full" episode: once, 0.05 + 0.2 s
    "experiment.benchmark.full_episode_repeats=1",
    "experiment.full_stack.settle_s=0.05",
    "experiment.full_stack.duration_s=0.2",
    "experiment.full_stack.eval_start_s=0.1",
]
DOCUMENTED_KEYS = {
    "scene", "bare_mj_step_us", "closed_loop_single_us_per_step", "batch_size",
    "closed_loop_batched_us_per_sim_step", "ratio_batched_to_bare", "ratio_single_to_bare",
}  # fmt: skip
BATCHED_KEYS = {"batch_size", "closed_loop_batched_us_per_sim_step", "ratio_batched_to_bare"}


def _positive(value: object) -> bool:
    return isinstance(value, float) and math.isfinite(value) and value > 0


@pytest.fixture(scope="module")
def metrics(tmp_path_factory: pytest.TempPathFactory) -> dict:
    folder = tmp_path_factory.mktemp("benchmark")
    returned = run(compose_config(TINY), folder)
    written = json.loads((folder / "metrics.json").read_text())
    assert written["status"] == "ok" and written["experiment"] == "benchmark"
    assert written["benchmark"] == returned["benchmark"]
    return written


def test_benchmark_block_has_the_contract_keys(metrics: dict) -> None:
    block = metrics["benchmark"]
    assert DOCUMENTED_KEYS <= set(block)
    assert block["scene"] == "scene_contact.xml"
    for key in DOCUMENTED_KEYS - BATCHED_KEYS - {"scene"}:
        assert _positive(block[key]), (key, block[key])


def test_batched_keys_are_measured_at_every_requested_size(metrics: dict) -> None:
    block = metrics["benchmark"]
    assert block["batch_sizes_requested"] == [1, 16, 64]
    assert block["batch_size"] == 64
    assert set(block["batched"]) == {"1", "16", "64"}
    for size, entry in block["batched"].items():
        assert entry["runs_ok"] == int(size)  # every run of the batch finished
        assert entry["ratio_to_bare"] == pytest.approx(
            entry["wall_us"] / entry["bare_mj_step_us"], rel=1e-12
        )
        assert _positive(entry["cpu_us"]) and _positive(entry["peak_rss_MiB"])
    entry = block["batched"]["64"]
    assert block["closed_loop_batched_us_per_sim_step"] == entry["wall_us"]
    assert block["ratio_batched_to_bare"] == entry["ratio_to_bare"]
    for key in BATCHED_KEYS - {"batch_size"}:
        assert _positive(block[key]), key
    # sizes run in increasing order: the process's peak memory never decreases
    peaks = [block["batched"][b]["peak_rss_MiB"] for b in ("1", "16", "64")]
    assert peaks == sorted(peaks) and peaks[-1] <= block["peak_rss_MiB"]
    assert block["batched"]["1"]["runs"] == 2 == block["batched"]["16"]["runs"]


def test_figures_are_the_medians_and_the_ratio_of_the_same_runs(metrics: dict) -> None:
    block = metrics["benchmark"]
    assert (
        len(block["bare_mj_step_us_runs"]) == 2 == len(block["closed_loop_single_us_per_step_runs"])
    )
    assert all(_positive(v) for v in block["bare_mj_step_us_runs"])
    assert block["bare_mj_step_us"] == statistics.median(block["bare_mj_step_us_runs"])
    closed = block["closed_loop_single_us_per_step"]
    assert closed == statistics.median(block["closed_loop_single_us_per_step_runs"])
    cpu = block["closed_loop_single_cpu_us_per_step"]
    assert block["ratio_single_to_bare_cpu"] == pytest.approx(
        cpu / block["bare_mj_step_cpu_us"], rel=1e-12
    )
    for key in ("bare_mj_step_cpu_us", "closed_loop_single_cpu_us_per_step",
                "closed_loop_unrecorded_cpu_us_per_step"):  # fmt: skip
        assert _positive(block[key]), key
    assert block["ratio_single_to_bare"] == pytest.approx(
        closed / block["bare_mj_step_us"], rel=1e-12
    )
    assert _positive(block["closed_loop_unrecorded_us_per_step"])
    assert _positive(block["recording_write_s"])
    assert math.isfinite(block["recording_overhead_fraction"])
    assert _positive(block["peak_rss_MiB"])
    # 0.05 s settling + 0.1 s interaction at T = 10 ms, 10 physics steps of 1 ms per sample
    assert block["closed_loop_physics_steps"] == (5 + 10) * 10
    # the full_stack episode's own length, not the benchmark's
    assert block["full_episode_physics_steps"] == (5 + 20) * 10
    for key in ("full_episode_unrecorded_s", "full_episode_recorded_s",
                "full_episode_recording_write_s"):  # fmt: skip
        assert _positive(block[key]), key
    assert block["full_episode_recording_overhead_fraction"] == pytest.approx(
        (block["full_episode_recorded_s"] + block["full_episode_recording_write_s"])
        / block["full_episode_unrecorded_s"] - 1.0, rel=1e-12
    )  # fmt: skip
    assert block["timestep_s"] == 0.001


def test_benchmark_writes_no_series(tmp_path: Path) -> None:
    cfg = compose_config(TINY)
    block, episode = run_benchmark(cfg, lambda message: None)
    assert episode == {}
    assert set(block) == {"benchmark"}


def test_timed_episodes_are_the_benchmark_lengths_with_logging_switched() -> None:
    cfg = compose_config(TINY)
    on, off = stack_config(cfg, True), stack_config(cfg, False)
    assert on.recorder.enabled and not off.recorder.enabled
    assert not cfg.recorder.enabled  # the run's own config is not changed
    assert on.experiment.full_stack.duration_s == 0.1
    assert on.experiment.full_stack.settle_s == 0.05
    assert physics_steps(on) == (150, 10)
    episode_keys = ("experiment.benchmark.episode_s", "experiment.benchmark.settle_s")
    default_episode = [o for o in TINY if not o.startswith(episode_keys)]
    long = stack_config(compose_config([*default_episode, "scene.timestep_s=0.0005"]), True)
    # default 0.5 s + 2 s at T = 10 ms, 20 physics steps of 0.5 ms per sample
    assert physics_steps(long) == ((50 + 200) * 20, 200)


def test_table_shows_every_row(metrics: dict) -> None:
    block = metrics["benchmark"]
    table = benchmark_table(block)
    assert f"{block['bare_mj_step_us']:.1f}" in table
    assert f"{block['closed_loop_single_us_per_step']:.1f}" in table
    assert f"{block['ratio_single_to_bare']:.1f}x" in table
    assert "closed loop batched (B = 64" in table and "n/a" not in table
    assert f"{block['ratio_batched_to_bare']:.1f}x" in table
    assert table.count("\n| ") == 8  # header, separator, three single rows, three batched
    assert f"{block['ratio_single_to_bare_cpu']:.1f}x" in table


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc/self/status is Linux")
def test_peak_memory_is_the_kernels_high_water_mark() -> None:
    status = Path("/proc/self/status").read_text().splitlines()
    hwm_kib = next(int(line.split()[1]) for line in status if line.startswith("VmHWM:"))
    assert peak_rss_mib() == pytest.approx(hwm_kib / 1024, rel=0.05)


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("experiment.benchmark.steps=0", "experiment.benchmark.steps=0"),
        ("experiment.benchmark.repeats=0", "experiment.benchmark.repeats=0"),
        ("experiment.benchmark.episode_s=0", "experiment.benchmark.episode_s=0"),
        ("experiment.benchmark.settle_s=-1", "experiment.benchmark.settle_s=-1"),
        ("experiment.benchmark.batch_sizes=[]", "experiment.benchmark.batch_sizes=[]"),
        (
            "experiment.benchmark.full_episode_repeats=-1",
            "experiment.benchmark.full_episode_repeats=-1",
        ),
        ("experiment.benchmark.batch_sizes=[64,0]", "experiment.benchmark.batch_sizes=[64, 0]"),
        ("experiment.benchmark.task=lift", "experiment.benchmark.task='lift'"),
    ],
)
def test_bad_settings_raise_one_line_naming_the_key(override: str, key: str) -> None:
    from admittance_bench.config.validate import validate

    cfg = compose_config([*TINY, override])
    with pytest.raises(ConfigError, match="^" + re.escape(key)) as err:
        validate(cfg)
    assert "\n" not in str(err.value) and "allowed is" in str(err.value)


def test_runs_ok_counts_runs_by_their_status_a_diverged_batch_counts_none() -> None:
    # the wrist outruns 4.5 rad/s just after the surface is placed (t = 0.2 s): every run diverges
    cfg = stack_config(compose_config([*TINY, "scene.max_joint_speed_rad_s=4.5"]), False)
    cfg.experiment.full_stack.settle_s, cfg.experiment.full_stack.duration_s = 0.2, 0.1
    assert batched_closed_loop_us_per_sim_step(cfg, 2)["runs_ok"] == 0
    cfg.scene.max_joint_speed_rad_s = 100.0
    assert batched_closed_loop_us_per_sim_step(cfg, 2)["runs_ok"] == 2


# the seven-joint press, tiny: 2 runs of 50 bare steps, 2 x 2 episodes of (0.05 + 0.1) s, B = 2
TINY_PRESS = [
    *[o for o in TINY if not o.startswith("experiment.full_stack")],
    "experiment.benchmark.task=press3d",
    "experiment.benchmark.full_episode_repeats=0",
    "experiment.benchmark.batch_sizes=[2]",
    "experiment.press3d.settle_s=0.05",
]


def test_the_task_switch_times_the_seven_joint_loop_on_its_own_scene() -> None:
    cfg = compose_config(TINY_PRESS)
    on = stack_config(cfg, True)
    # the task's CLIK (as experiment=press3d composes it), its own settling, the benchmark's length
    assert on.clik.method == "dls" and on.clik.orientation
    assert on.experiment.press3d.settle_s == 0.05 and on.experiment.press3d.duration_s == 0.1
    assert physics_steps(on) == (150, 10)
    block = run_benchmark(cfg, lambda message: None)[0]["benchmark"]
    assert block["task"] == "press3d" and block["scene"] == "scene_press.xml"
    assert block["stack"] == "critic + dls CLIK + prbfnn (per_joint)"
    assert block["closed_loop_physics_steps"] == 150
    assert block["batched"]["2"]["runs_ok"] == 2 and block["batch_size"] == 2
    assert _positive(block["ratio_batched_to_bare"]) and _positive(block["bare_mj_step_us"])
    assert benchmark_table(block).startswith("### Benchmark: press3d on scene_press.xml")
