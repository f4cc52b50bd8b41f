"""``run(cfg, run_dir)``: one run of an experiment, from a composed config to the run folder.

It validates the config, runs the experiment's parts (``tracking``, ``admittance``,
``full_stack``, ``benchmark``), and writes ``metrics.json``, ``trajectories.npz``, ``table.md``
and ``recording.rrd`` into ``run_dir``. The command line (``admittance_bench.cli``) is a thin
Hydra wrapper around it; tests call it directly.
"""

from __future__ import annotations

import importlib
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from admittance_bench.config.validate import validate
from admittance_bench.errors import DivergenceError
from admittance_bench.run import io, trajectory
from admittance_bench.run.trajectory import Episode

# name -> the parts it runs, in order
EXPERIMENTS: dict[str, tuple[str, ...]] = {
    "tracking": ("tracking",),
    "admittance": ("admittance",),
    "full_stack": ("full_stack",),
    "paper": ("tracking", "admittance", "full_stack"),
    "benchmark": ("benchmark",),
}

PartResult = tuple[dict[str, Any], Episode]


# part -> (module, function); imported lazily, so a tracking run need not import the benchmark
PARTS: dict[str, tuple[str, str]] = {
    "tracking": ("admittance_bench.run.tracking", "run_tracking"),
    "admittance": ("admittance_bench.run.admittance", "run_admittance"),
    "full_stack": ("admittance_bench.run.full_stack", "run_full_stack"),
    "benchmark": ("admittance_bench.run.benchmark", "run_benchmark"),
}


def _part(name: str) -> Callable[[DictConfig, Callable[[str], None]], PartResult]:
    module, function = PARTS[name]
    fn: Callable[[DictConfig, Callable[[str], None]], PartResult]
    fn = getattr(importlib.import_module(module), function)
    return fn


def progress(message: str) -> None:
    """One progress line on stderr (stdout is kept for the tables)."""
    print(f"[admittance-bench] {message}", file=sys.stderr, flush=True)


def run(cfg: DictConfig, run_dir: str | Path) -> dict[str, Any]:
    """Run the experiment ``cfg.experiment.name`` and write its files into ``run_dir``.

    Returns the metrics dictionary that was written to ``metrics.json``.
    """
    validate(cfg)
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    name = cfg.experiment.name
    parts = [p for p in EXPERIMENTS[name] if p in cfg.experiment.parts]
    metrics: dict[str, Any] = {
        "experiment": name,
        "status": "ok",
        "reason": "",
        "seed": int(cfg.seed),
        "config": OmegaConf.to_container(cfg, resolve=True),
    }
    episode: Episode = {}
    started = time.perf_counter()
    for part in parts:
        progress(f"{name}: {part} ...")
        t0 = time.perf_counter()
        try:
            block, part_episode = _part(part)(cfg, progress)
        except DivergenceError as err:
            metrics.update(status="diverged", reason=f"{part}: {err}")
            break
        metrics.update(block)
        episode.update(part_episode)
        progress(f"{name}: {part} done in {time.perf_counter() - t0:.1f} s")
    metrics["wall_time_s"] = time.perf_counter() - started
    _write_outputs(cfg, run_dir, metrics, episode)
    return metrics


def _recorded_model(cfg: DictConfig, episode: Episode) -> Any:
    """The MuJoCo model whose body poses the episode holds (``robot/*``), for the 3D view."""
    if "robot/xpos" not in episode:
        return None
    from admittance_bench.assets import scene_path
    from admittance_bench.config.environment import plugin_config
    from admittance_bench.env.sim import load_model

    if "full_stack" in cfg.experiment.parts:  # the last part that logs poses wins
        return load_model(scene_path(cfg.scene.file), plugin_config=plugin_config(cfg.env))
    return load_model(scene_path(cfg.experiment.tracking.scene))


def _write_outputs(
    cfg: DictConfig, run_dir: Path, metrics: dict[str, Any], episode: Episode
) -> None:
    from admittance_bench.report.tables import comparison_tables

    # wall time varies between runs: keep it out of the reproducible metrics file
    wall = metrics.pop("wall_time_s")
    table = comparison_tables(metrics)
    if isinstance(metrics.get("benchmark"), dict):
        from admittance_bench.run.benchmark import benchmark_table

        table += "\n" + benchmark_table(metrics["benchmark"])
    stack = metrics.get("full_stack")
    if metrics["experiment"] == "paper" and isinstance(stack, dict):
        # the same comparisons inside the full loop of Fig. 1 (MuJoCo, contact plugin)
        body = comparison_tables({"status": metrics["status"], **stack}).split("\n", 1)[1]
        table += "\n## Fig. 1, the full loop in MuJoCo (contact plugin, CLIK)\n" + body
    io.write_text_atomic(run_dir / "table.md", table)
    if episode:
        trajectory.save(episode, run_dir)
        if cfg.recorder.enabled:
            from admittance_bench.record import record_episode

            record_episode(
                run_dir / "recording.rrd",
                episode,
                _recorded_model(cfg, episode),
                pose_rate_hz=float(cfg.recorder.robot_rate_hz),
                tested_joint=str(cfg.experiment.tracking.joint),
            )
    io.write_json_atomic(run_dir / "metrics.json", metrics)
    print(table)
    progress(f"wrote {run_dir} in {wall:.1f} s")
