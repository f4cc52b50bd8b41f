"""The table of ``experiment=benchmark`` (``table.md``): the closed loop's speed against bare
``mj_step``, and what recording adds."""

from __future__ import annotations

from typing import Any


def _recording_cost(steps: int, unrecorded_s: float, logged_s: float, write_s: float) -> str:
    """What recording adds to one episode, its two parts apart: the array logging while the loop
    runs (logged against unlogged wall time, a difference of two noisy timings) and the ``.rrd``
    write (a fixed cost per recording, so it weighs most on a short episode)."""
    logging = logged_s / unrecorded_s - 1.0
    total = (logged_s + write_s) / unrecorded_s - 1.0
    text = (
        f"{steps} physics steps, {unrecorded_s:.2f} s unrecorded: the array logging "
        f"{100 * logging:+.1f} %, the .rrd write {write_s:.3f} s "
        f"({100 * write_s / unrecorded_s:.1f} %); in all {100 * total:+.1f} %"
    )
    if logging < 0:
        text += (
            " (the logged episode ran faster than the unlogged one: the logging costs less than "
            "the run-to-run noise of these timings)"
        )
    return text


def recording_sentences(block: dict[str, Any]) -> str:
    """The table's sentences on recording: this benchmark's episode, then (if measured) an episode
    of ``experiment=full_stack``'s own length."""
    steps = int(block["closed_loop_physics_steps"])
    writes = block.get("recording_write_s_runs") or []
    first = f"; median of {len(writes)} writes, the first {writes[0]:.3f} s" if writes else ""
    text = (
        "Recording the benchmark's episode ("
        + _recording_cost(
            steps,
            block["closed_loop_unrecorded_us_per_step"] * steps * 1e-6,
            block["closed_loop_single_us_per_step"] * steps * 1e-6,
            block["recording_write_s"],
        )
        + f"{first}). "
    )
    if "full_episode_recording_overhead_fraction" in block:
        text += (
            "On a full_stack episode of the experiment's own length ("
            + _recording_cost(
                int(block["full_episode_physics_steps"]),
                block["full_episode_unrecorded_s"],
                block["full_episode_recorded_s"],
                block["full_episode_recording_write_s"],
            )
            + "). "
        )
    return text


def benchmark_table(block: dict[str, Any]) -> str:
    """Markdown table of a ``benchmark`` block (``table.md`` of experiment=benchmark)."""

    def us(value: Any) -> str:
        return "n/a (not implemented)" if value is None else f"{value:.1f}"

    def ratio(value: Any) -> str:
        return "n/a" if value is None else f"{value:.1f}x"

    bare, bare_cpu = block["bare_mj_step_us"], block["bare_mj_step_cpu_us"]
    plain, plain_cpu = (
        block["closed_loop_unrecorded_us_per_step"],
        block["closed_loop_unrecorded_cpu_us_per_step"],
    )
    batched_rows = [
        (f"closed loop batched (B = {b}, {entry['runs_ok']}/{b} runs ok, peak "
         f"{entry['peak_rss_MiB']:.0f} MiB)", us(entry["wall_us"]), ratio(entry["ratio_to_bare"]),
         us(entry["cpu_us"]), ratio(entry["ratio_to_bare_cpu"]))
        for b, entry in (block.get("batched") or {}).items()
    ]  # fmt: skip
    if not batched_rows:
        size = block["batch_size"] or max(block.get("batch_sizes_requested") or [0])
        batched_rows = [(f"closed loop batched (B = {size})", us(None), "n/a", us(None), "n/a")]
    rows = [
        ("bare mj_step", us(bare), "1.0x", us(bare_cpu), "1.0x"),
        (f"closed loop single ({block.get('stack', 'full stack')}, recorder logging)",
         us(block["closed_loop_single_us_per_step"]), ratio(block["ratio_single_to_bare"]),
         us(block["closed_loop_single_cpu_us_per_step"]), ratio(block["ratio_single_to_bare_cpu"])),
        ("closed loop single, recorder logging off", us(plain), ratio(plain / bare),
         us(plain_cpu), ratio(plain_cpu / bare_cpu)),
        *batched_rows,
    ]  # fmt: skip
    lines = [
        f"### Benchmark: {block.get('task', 'full_stack')} on {block['scene']}, "
        f"dt = {1e3 * block['timestep_s']:g} ms, "
        f"MuJoCo {block['mujoco_version']}",
        "",
        "| | wall µs per physics step | × bare | CPU µs per physics step | × bare (CPU) |",
        "| --- | ---: | ---: | ---: | ---: |",
        *("| " + " | ".join(row) + " |" for row in rows),
        "",
        f"{recording_sentences(block)}Peak memory {block['peak_rss_MiB']:.0f} MiB "
        f"(ru_maxrss). Medians of {block['repeats']} interleaved runs; CPU time leaves out the "
        "time other processes of the machine took. Batched rows: ratios against a bare "
        "mj_step run timed just before each batched episode (same load).",
        "",
        f"Note: {block['notes']}.",
    ]
    return "\n".join(lines) + "\n"
