"""``experiment=benchmark``: the speed of the closed loop of Fig. 1 against bare ``mj_step``."""

from __future__ import annotations

import platform
import resource
import statistics
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import mujoco
from omegaconf import DictConfig, OmegaConf

from admittance_bench.assets import scene_path
from admittance_bench.env.presets import plugin_config
from admittance_bench.env.sim import load_model
from admittance_bench.episode import Episode
from admittance_bench.run.compose import compose_config
from admittance_bench.run.full_stack import stack_pass
from admittance_bench.run.interaction import start_keyframe, task_pass
from admittance_bench.run.outcome import Stopped

RUNS = ("bare_wall", "bare_cpu", "closed_wall", "closed_cpu", "plain_wall", "plain_cpu")
NOTES_BATCHED = (
    "batched: the proposed stack for B runs (seeds seed .. seed+B-1) on one mujoco.batch.Batch, "
    "one thread; wall time per simulated physics step, set-up included"
)
DOCUMENTED_BATCH_SIZE = 64


def _clock() -> tuple[float, float]:
    """(wall clock [s], CPU time of this process [s]): the CPU time leaves out the time the
    process waits while other processes run (the machine is shared)."""
    return time.perf_counter(), time.process_time()


def timed_task(cfg: DictConfig) -> str:
    """The loop ``cfg``'s benchmark times: ``full_stack``, ``press3d`` or ``wipe``."""
    return str(cfg.experiment.benchmark.task)


def task_scene(cfg: DictConfig) -> tuple[str, str]:
    """(scene file, start keyframe) of the timed loop: full_stack's ``scene``, a task's own."""
    task = timed_task(cfg)
    if task == "full_stack":
        return str(cfg.scene.file), str(cfg.scene.keyframe)
    part = cfg.experiment[task]
    return str(part.scene), start_keyframe(part)


def task_model(cfg: DictConfig) -> mujoco.MjModel:
    """The timed loop's model, compiled as the loop compiles it."""
    return load_model(
        scene_path(task_scene(cfg)[0]), plugin_config=plugin_config(cfg.env),
        timestep=cfg.scene.timestep_s,
    )  # fmt: skip


def closed_loop_pass(
    cfgs: Sequence[DictConfig], progress: Callable[[str], None], nthread: int = 1
) -> list[Any]:
    """One pass of the timed loop's proposed stack (``outer`` + ``inner``) over the rows of
    ``cfgs``: per run its result, whose last element is the episode, or the stop."""
    task = timed_task(cfgs[0])
    if task == "full_stack":
        return stack_pass(cfgs, "outer", "inner", progress, nthread)
    return task_pass(task, cfgs, "outer", "inner", progress, nthread)


def _task_clik(task: str) -> DictConfig:
    """The CLIK config ``experiment=<task>`` composes (the tasks choose their own)."""
    from hydra import compose
    from hydra.core.global_hydra import GlobalHydra

    overrides = [f"experiment={task}"]
    if GlobalHydra.instance().is_initialized():  # inside the app: its config search path
        return compose("config", overrides=overrides).clik
    return compose_config(overrides).clik


def bare_mj_step_us(model: mujoco.MjModel, keyframe: str, steps: int) -> tuple[float, float]:
    """``steps`` ``mj_step`` calls from ``keyframe``, zero control: (wall, CPU) [µs/step]."""
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(keyframe).id)
    data.ctrl[:] = 0.0
    wall, cpu = _clock()
    for _ in range(steps):
        mujoco.mj_step(model, data)
    wall_end, cpu_end = _clock()
    return (wall_end - wall) / steps * 1e6, (cpu_end - cpu) / steps * 1e6


def stack_config(cfg: DictConfig, recorder_logging: bool) -> DictConfig:
    """The config of the timed episode: the task's ``duration_s`` set to the benchmark's
    ``episode_s``, logging on/off; full_stack's ``settle_s`` set to the benchmark's, a
    seven-joint task's kept (its arm sags while the networks first learn gravity, and the task
    needs the time it gives itself), and its CLIK."""
    part, task = cfg.experiment.benchmark, timed_task(cfg)
    stack = OmegaConf.create(OmegaConf.to_container(cfg, resolve=True))
    assert isinstance(stack, DictConfig)
    episode = stack.experiment[task]
    if task == "full_stack":  # a seven-joint task settles as long as it does when it runs
        episode.settle_s = float(part.settle_s)
    episode.duration_s = float(part.episode_s)
    episode.eval_start_s = float(part.episode_s) / 2  # (K_0 = 0: not at 0)
    if task != "full_stack":
        stack.clik = _task_clik(task)
    stack.recorder.enabled = bool(recorder_logging)
    return stack


def physics_steps(cfg: DictConfig) -> tuple[int, int]:
    """(physics steps of one episode of the timed loop, outer samples after the settling)."""
    part = cfg.experiment[timed_task(cfg)]
    period, dt = float(cfg.env.period_s), float(cfg.scene.timestep_s)
    substeps = int(round(period / dt))
    samples = int(round(part.duration_s / period))
    settle = int(round(part.settle_s / period))
    return (settle + samples) * substeps, samples


def time_stack(
    cfg: DictConfig, progress: Callable[[str], None]
) -> tuple[float, float, Episode] | Stopped:
    """One episode of the timed loop of ``cfg`` (outer + inner): (wall [s], CPU time [s],
    series), or how it stopped."""
    wall, cpu = _clock()
    (result,) = closed_loop_pass([cfg], progress)
    wall_end, cpu_end = _clock()
    if isinstance(result, Stopped):
        return result
    return wall_end - wall, cpu_end - cpu, result[-1]


def batched_closed_loop_us_per_sim_step(
    cfg: DictConfig, batch_size: int, nthread: int = 1
) -> dict[str, Any]:
    """One episode of the proposed stack of ``cfg`` (already the benchmark's) for B runs at
    once (seeds ``seed`` .. ``seed`` + B - 1), its whole wall time (set-up included, as for the
    single run) per B x its physics steps.

    Returns wall and CPU µs per simulated physics step (``wall_us``, ``cpu_us``), the number of
    runs that ended with status ok (``runs_ok``) and the physics steps per run.
    """
    n_steps, _ = physics_steps(cfg)
    cfgs = []
    for b in range(int(batch_size)):
        run = cfg.copy()
        run.seed = int(cfg.seed) + b
        cfgs.append(run)
    wall, cpu = _clock()
    results = closed_loop_pass(cfgs, _quiet, nthread)
    wall_end, cpu_end = _clock()
    sim_steps = int(batch_size) * n_steps
    return {
        "wall_us": 1e6 * (wall_end - wall) / sim_steps,
        "cpu_us": 1e6 * (cpu_end - cpu) / sim_steps,
        "runs_ok": runs_ok(results),
        "physics_steps": n_steps,
        "nthread": nthread,
    }


def runs_ok(results: Sequence[Any]) -> int:
    """How many of a pass's per-run results ended ok (not stopped by an exception)."""
    return sum(not isinstance(r, Stopped) for r in results)


def _quiet(message: str) -> None:
    """The timed episodes print nothing (their progress lines would be timed too)."""


def peak_rss_mib() -> float:
    """Peak resident memory of this process so far [MiB] (``ru_maxrss``: KiB on Linux)."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / 2**20 if platform.system() == "Darwin" else peak / 2**10


def run_benchmark(
    cfg: DictConfig, progress: Callable[[str], None]
) -> tuple[dict[str, Any], Episode] | Stopped:
    """Measure bare ``mj_step`` and the closed loop single: the ``benchmark`` block.

    Measured in one process, on the scene of the loop timed, with the model compiled exactly as that
    loop compiles it (``env`` plugin config, ``scene.timestep_s``). ``task`` selects the loop:
    ``full_stack`` (Fig. 1 on ``scene.file``, scene_contact.xml by default, from ``scene.keyframe``)
    or a seven-joint task, ``press3d`` or ``wipe`` (``run.interaction.task_pass`` on the task's own
    scene from its start pose, with the task's CLIK as ``experiment=<task>`` composes it: damped
    least
    squares on position and orientation; the inner networks one per joint). Below, "the closed loop"
    is that loop and "its episode" is its settling plus interaction phase:

    - bare ``mj_step`` [µs/step]: from the ``scene.keyframe`` (home) pose, ``steps`` consecutive
      ``mj_step`` calls with zero control; the median over ``repeats`` runs;
    - the closed loop, single: the loop at B = 1 (an MjData), the proposed stack
      (``outer`` + ``inner``, e.g. critic + CLIK + PRBFNN + contact plugin + sensors + the
      recorder's array logging) for an episode of
      ``settle_s`` + ``episode_s``; its whole wall time (set-up included: nothing is subtracted)
      divided by its physics steps; the median over ``repeats`` episodes;
    - the same closed loop with the recorder's logging off, and the time to write the episode's
      ``.rrd`` from the arrays: what recording adds to a run;
    - what recording adds to a run of the experiment's own length: the same closed loop for an
      episode of the task's own ``settle_s`` + ``duration_s`` (``experiment.full_stack``'s: 18 s by
      default, what ``experiment=full_stack`` runs per stack), with logging and the ``.rrd`` written
      and without, ``full_episode_repeats`` times (0: skipped); the short episode above is dominated
      by the fixed cost of a recording (the Rerun stream, the 3D scene, the blueprint: tens of ms);
    - peak memory of the process (``ru_maxrss``).

    The runs are interleaved (bare, closed loop, closed loop without logging; ``repeats`` times) and
    each is timed by the wall clock (the documented keys) and by the process's CPU time (``*_cpu_*``
    keys), which leaves out the time the process waited while others ran on a shared machine.

    - the closed loop, batched: the same loop at B rows, the same episode for B runs (seeds
      ``seed`` … ``seed`` + B − 1) on one ``mujoco.batch.Batch`` (one thread, as bare ``mj_step``),
      for
      each B of ``batch_sizes`` in increasing order; its whole wall time divided by B × its physics
      steps, after a bare ``mj_step`` run of its own for the ratio at the same load; once per size
      (``repeats`` times for B <= 16). The documented ``batch_size`` is 64 when it is requested (the
      largest size otherwise); ``batched`` holds every size, with the peak memory after it (sizes
      run
      in increasing order, so the peak after the largest is that of the largest batch).

    A benchmark measures; no test asserts a time.
    """
    part = cfg.experiment.benchmark
    steps, repeats = int(part.steps), int(part.repeats)
    task = timed_task(cfg)
    model = task_model(cfg)

    recorded, unrecorded = stack_config(cfg, True), stack_config(cfg, False)
    n_steps, samples = physics_steps(recorded)
    progress(
        f"benchmark: {repeats} x (bare mj_step {steps} steps, closed loop {n_steps} physics steps "
        "with recorder logging and without)"
    )
    runs: dict[str, list[float]] = {name: [] for name in RUNS}
    series: Episode = {}
    scene, keyframe = task_scene(cfg)
    for _ in range(repeats):  # interleaved, so that a change of load on the machine hits all
        wall, cpu = bare_mj_step_us(model, keyframe, steps)
        runs["bare_wall"].append(wall)
        runs["bare_cpu"].append(cpu)
        timed = time_stack(recorded, _quiet)
        if isinstance(timed, Stopped):
            return timed
        wall, cpu, series = timed
        runs["closed_wall"].append(wall / n_steps * 1e6)
        runs["closed_cpu"].append(cpu / n_steps * 1e6)
        timed = time_stack(unrecorded, _quiet)
        if isinstance(timed, Stopped):
            return timed
        wall, cpu, _ = timed
        runs["plain_wall"].append(wall / n_steps * 1e6)
        runs["plain_cpu"].append(cpu / n_steps * 1e6)
    # the stack's own samples, <task>/<stack>/time (not its poses' <task>/<stack>/robot/time)
    times = [v for k, v in series.items() if k.startswith(f"{task}/") and k.count("/") == 2
             and k.endswith("/time")]  # fmt: skip
    if len(times) != 1 or len(times[0]) != samples:
        found = [len(t) for t in times]
        raise RuntimeError(f"benchmark: run_stack gave {found} outer samples, expected {samples}")
    med = {name: statistics.median(values) for name, values in runs.items()}
    bare, closed, plain = med["bare_wall"], med["closed_wall"], med["plain_wall"]
    progress(f"benchmark: writing the episode's recording ({repeats} x)")
    writes = [_time_recording(recorded, series) for _ in range(repeats)]
    write_s = statistics.median(writes)
    recorded_run_us = closed + 1e6 * write_s / n_steps
    full = _time_full_episode(cfg, int(part.full_episode_repeats), progress)
    if isinstance(full, Stopped):
        return full
    # the batches last: what they leave in memory slows what comes after (the writes, measured)
    batched = _time_batched(recorded, model, keyframe, steps, repeats, part.batch_sizes, progress)
    sizes = sorted(batched)
    size = DOCUMENTED_BATCH_SIZE if DOCUMENTED_BATCH_SIZE in batched else sizes[-1]

    inner = str(cfg.inner.name)
    if task != "full_stack" and "networks" in cfg.inner:
        inner += f" ({cfg.experiment[task].networks})"
    block = {
        "task": task,
        "scene": scene,
        "mujoco_version": mujoco.__version__,
        "timestep_s": float(model.opt.timestep),
        "stack": f"{cfg.outer.name} + {recorded.clik.name} CLIK + {inner}",
        "bare_mj_step_us": bare,
        "bare_mj_step_us_runs": runs["bare_wall"],
        "bare_mj_step_cpu_us": med["bare_cpu"],
        "bare_steps_per_run": steps,
        "closed_loop_single_us_per_step": closed,
        "closed_loop_single_us_per_step_runs": runs["closed_wall"],
        "closed_loop_single_cpu_us_per_step": med["closed_cpu"],
        "closed_loop_physics_steps": n_steps,
        "closed_loop_unrecorded_us_per_step": plain,
        "closed_loop_unrecorded_cpu_us_per_step": med["plain_cpu"],
        "recording_write_s": write_s,
        "recording_write_s_runs": writes,
        "recording_overhead_fraction": recorded_run_us / plain - 1.0,
        **full,
        "batch_size": size,
        "batch_sizes_requested": [int(b) for b in part.batch_sizes],
        "closed_loop_batched_us_per_sim_step": batched[size]["wall_us"],
        "ratio_batched_to_bare": batched[size]["ratio_to_bare"],
        "batched": {str(b): batched[b] for b in sizes},
        "ratio_single_to_bare": closed / bare,
        "ratio_single_to_bare_cpu": med["closed_cpu"] / med["bare_cpu"],
        "peak_rss_MiB": peak_rss_mib(),
        "repeats": repeats,
        "notes": NOTES_BATCHED,
    }
    return {"benchmark": block}, {}


def _time_batched(
    cfg: DictConfig, model: mujoco.MjModel, keyframe: str, steps: int, repeats: int,
    sizes: Any, progress: Callable[[str], None],
) -> dict[int, dict[str, Any]]:  # fmt: skip
    """Per batch size B (increasing): the batched closed loop and a bare run beside it."""
    out: dict[int, dict[str, Any]] = {}
    for size in sorted({int(b) for b in sizes}):
        progress(f"benchmark: closed loop batched, B = {size}")
        walls, cpus, bares, bares_cpu = [], [], [], []
        for _ in range(repeats if size <= 16 else 1):
            bare_wall, bare_cpu = bare_mj_step_us(model, keyframe, steps)
            timed = batched_closed_loop_us_per_sim_step(cfg, size)
            walls.append(timed["wall_us"])
            cpus.append(timed["cpu_us"])
            bares.append(bare_wall)
            bares_cpu.append(bare_cpu)
        wall, cpu = statistics.median(walls), statistics.median(cpus)
        bare, bare_c = statistics.median(bares), statistics.median(bares_cpu)
        out[size] = {
            "wall_us": wall, "cpu_us": cpu, "bare_mj_step_us": bare, "bare_mj_step_cpu_us": bare_c,
            "ratio_to_bare": wall / bare, "ratio_to_bare_cpu": cpu / bare_c,
            "runs_ok": timed["runs_ok"], "runs": len(walls), "peak_rss_MiB": peak_rss_mib(),
        }  # fmt: skip
    return out


def _time_full_episode(
    cfg: DictConfig, repeats: int, progress: Callable[[str], None]
) -> dict[str, Any] | Stopped:
    """Recording on an episode of the timed task's own length (``experiment.full_stack``'s by
    default): ``full_episode_*`` keys (logged episode + .rrd write against the episode without
    logging, medians), or how a timed episode stopped."""
    if repeats == 0:
        return {}
    on, off = _recorder(cfg, True), _recorder(cfg, False)
    steps, _ = physics_steps(on)
    progress(
        f"benchmark: recording on a {timed_task(cfg)} episode ({steps} physics steps, {repeats} x)"
    )
    logged, plain, writes = [], [], []
    for _ in range(repeats):
        timed = time_stack(on, _quiet)
        if isinstance(timed, Stopped):
            return timed
        wall, _, series = timed
        logged.append(wall)
        writes.append(_time_recording(on, series))
        untimed = time_stack(off, _quiet)
        if isinstance(untimed, Stopped):
            return untimed
        plain.append(untimed[0])
    run_s, write_s, plain_s = (statistics.median(v) for v in (logged, writes, plain))
    return {
        "full_episode_physics_steps": steps,
        "full_episode_unrecorded_s": plain_s,
        "full_episode_recorded_s": run_s,
        "full_episode_recording_write_s": write_s,
        "full_episode_recording_overhead_fraction": (run_s + write_s) / plain_s - 1.0,
    }


def _recorder(cfg: DictConfig, logging: bool) -> DictConfig:
    """``cfg`` with the recorder's array logging on or off, durations untouched (a seven-joint
    task: its CLIK)."""
    out = OmegaConf.create(OmegaConf.to_container(cfg, resolve=True))
    assert isinstance(out, DictConfig)
    out.recorder.enabled = bool(logging)
    if timed_task(cfg) != "full_stack":
        out.clik = _task_clik(timed_task(cfg))
    return out


def _time_recording(cfg: DictConfig, series: Episode) -> float:
    """Wall time [s] of writing ``series`` (and the 3D view) to a ``.rrd`` in a temporary folder,
    the scene's compilation for the 3D view included (as ``app`` writes a run's recording)."""
    from admittance_bench.record import record_episode

    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        model = load_model(scene_path(task_scene(cfg)[0]), plugin_config=plugin_config(cfg.env))
        record_episode(
            Path(folder) / "recording.rrd", series, model,
            pose_rate_hz=float(cfg.recorder.robot_rate_hz),
            tested_joint=str(cfg.experiment.tracking.joint),
        )  # fmt: skip
        return time.perf_counter() - start


def write_benchmark(run_dir: Path, block: dict[str, Any], record: bool = False) -> str:
    """The Markdown table of a ``benchmark`` block (its recordings are timed, not kept)."""
    from admittance_bench.report.speed_table import benchmark_table

    return benchmark_table(block)
