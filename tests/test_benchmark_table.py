"""The benchmark table's sentences on recording agree with the block's keys (no timings run)."""

from __future__ import annotations

from admittance_bench.report.speed_table import recording_sentences


def block(full_recorded_s: float) -> dict:
    steps, plain_us, logged_us, write_s = 2500, 80.0, 82.0, 0.118
    full = {"steps": 18000, "plain": 1.80, "write": 0.064}
    return {
        "closed_loop_physics_steps": steps,
        "closed_loop_unrecorded_us_per_step": plain_us,
        "closed_loop_single_us_per_step": logged_us,
        "recording_write_s": write_s,
        "recording_write_s_runs": [0.2, 0.118, 0.1],
        "recording_overhead_fraction": (logged_us + 1e6 * write_s / steps) / plain_us - 1.0,
        "full_episode_physics_steps": full["steps"],
        "full_episode_unrecorded_s": full["plain"],
        "full_episode_recorded_s": full_recorded_s,
        "full_episode_recording_write_s": full["write"],
        "full_episode_recording_overhead_fraction": (full_recorded_s + full["write"])
        / full["plain"]
        - 1.0,
    }


def test_each_total_is_the_blocks_fraction_with_logging_and_write_apart() -> None:
    b = block(full_recorded_s=1.836)
    text = recording_sentences(b)
    short, full = text.split("On a full_stack episode")
    # short episode: 0.20 s unrecorded, logging 82/80 - 1 = +2.5 %, write 0.118 s = 59.0 %
    assert "2500 physics steps, 0.20 s unrecorded: the array logging +2.5 %" in short
    assert "the .rrd write 0.118 s (59.0 %)" in short
    # in all (82 + 1e6 * 0.118 / 2500) / 80 - 1 = +61.5 %, the block's recording_overhead_fraction
    assert "in all +61.5 %" in short and f"{100 * b['recording_overhead_fraction']:+.1f}" == "+61.5"
    assert "median of 3 writes, the first 0.200 s" in short
    # full episode: logging 1.836/1.8 - 1 = +2.0 %, write 0.064/1.8 = 3.6 %, in all +5.6 %
    assert "18000 physics steps, 1.80 s unrecorded: the array logging +2.0 %" in full
    assert "(3.6 %); in all +5.6 %" in full
    assert f"{100 * b['full_episode_recording_overhead_fraction']:+.1f} %" == "+5.6 %"
    assert "faster" not in text


def test_a_negative_logging_cost_is_called_noise_not_a_saving() -> None:
    text = recording_sentences(block(full_recorded_s=1.35))
    full = text.split("On a full_stack episode")[1]
    assert "the array logging -25.0 %" in full and "in all -21.4 %" in full
    assert "ran faster than the unlogged one" in full and "run-to-run noise" in full
    assert "ran faster" not in text.split("On a full_stack episode")[0]


def test_without_the_full_episode_only_the_short_one_is_described() -> None:
    b = {k: v for k, v in block(1.836).items() if not k.startswith("full_episode_")}
    del b["recording_write_s_runs"]
    text = recording_sentences(b)
    assert text.startswith("Recording the benchmark's episode (2500 physics steps")
    assert "full_stack" not in text and "median of" not in text
