"""``run(cfg, run_dir)``: one run of an experiment, from a composed config to the run folder.

It validates the config, runs the experiment's parts (``tracking``, ``admittance``,
``full_stack``, ``benchmark``), and writes ``metrics.json``, ``trajectories.npz``, ``table.md``
and ``recording.rrd`` into ``run_dir``. The command line (``admittance_bench.cli``) is a thin
Hydra wrapper around it; tests call it directly.
"""

from __future__ import annotations

import functools
import importlib
import json
import signal
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from omegaconf import DictConfig

from admittance_bench import episode as trajectory
from admittance_bench.config.validate import validate
from admittance_bench.episode import Episode
from admittance_bench.errors import ConfigError, DivergenceError, ModelError
from admittance_bench.run import io, precomputed, status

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

    Returns the metrics dictionary that was written to ``metrics.json``. A run folder whose
    ``metrics.json`` says ok for the same config (``config_hash``) is skipped unless
    ``cfg.rerun``. A part that diverges ends the run with status diverged (returned); an
    interruption (Ctrl-C, SIGTERM) or a bug ends it with status interrupted or failed and is
    re-raised after the files are written. Either way the episode recorded until the stop is
    kept, and ``stopped_at`` holds the part, episode, step and time.
    """
    validate(cfg)
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    digest = status.config_hash(cfg)
    if not cfg.get("rerun", False):
        previous = _finished_ok(run_dir, digest)
        if previous is not None:
            progress(f"skipped {run_dir}: ok with the same config (rerun=true runs it again)")
            return previous
    for name in OUTPUTS:  # a rerun replaces everything; a hard kill leaves no stale metrics
        (run_dir / name).unlink(missing_ok=True)
    name = cfg.experiment.name
    parts = [p for p in EXPERIMENTS[name] if p in cfg.experiment.parts]
    metrics: dict[str, Any] = {
        "experiment": name,
        "status": "ok",
        "reason": "",
        "seed": int(cfg.seed),
        "config_hash": digest,
        "config": status.run_config(cfg),
    }
    episode: Episode = {}
    started = time.perf_counter()
    stop: BaseException | None = None
    deferred = _SignalsDeferred()
    pose_part: str | None = None  # the last part that logged body poses (robot/*)
    for part in parts:
        progress(f"{name}: {part} ...")
        t0 = time.perf_counter()
        try:
            # a part computed beforehand for this very run (a batch) is taken, not recomputed
            done = precomputed.take(part, cfg)
            block, part_episode = done if done is not None else _part(part)(cfg, progress)
        except (ConfigError, ModelError):
            raise  # a user error found late: nothing but Hydra's record is written
        except BaseException as err:  # diverged, interrupted (KeyboardInterrupt) or a bug
            deferred.start()  # first: a second Ctrl-C now waits until the files are complete
            stop = err
            _stopped(metrics, episode, part, err)
            pose_part = part if "robot/xpos" in status.partial(err) else pose_part
            break
        metrics.update(block)
        episode.update(part_episode)
        pose_part = part if "robot/xpos" in part_episode else pose_part
        progress(f"{name}: {part} done in {time.perf_counter() - t0:.1f} s")
    metrics["wall_time_s"] = time.perf_counter() - started
    deferred.start()
    try:
        _write_outputs(cfg, run_dir, metrics, episode, pose_part)
    finally:
        deferred.finish()
    if stop is not None and not isinstance(stop, DivergenceError):
        raise stop
    return metrics


# what a run writes (besides Hydra's .hydra/)
OUTPUTS = ("metrics.json", "table.md", trajectory.FILENAME, "recording.rrd")


def finished_ok(cfg: DictConfig, run_dir: str | Path) -> dict[str, Any] | None:
    """The metrics of a run of ``cfg`` that ended ok in ``run_dir`` (what ``run`` would skip),
    None if there is none or ``cfg.rerun`` asks for a rerun; launchers can skip such runs too."""
    if cfg.get("rerun", False):
        return None
    return _finished_ok(Path(run_dir), status.config_hash(cfg))


def _finished_ok(run_dir: Path, digest: str) -> dict[str, Any] | None:
    """The metrics of an earlier run in ``run_dir`` that ended ok with this config, if any."""
    try:
        previous = json.loads((run_dir / "metrics.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if isinstance(previous, dict) and previous.get("status") == "ok":
        if previous.get("config_hash") == digest:
            return previous
    return None


def _stopped(metrics: dict[str, Any], episode: Episode, part: str, err: BaseException) -> None:
    """Status, reason, location and the partial episode of a part stopped by ``err``."""
    kind = status.status_of(err)
    if kind == "diverged":
        reason = f"{part}: {err}"
    elif kind == "interrupted":
        reason = f"{part}: {status.signal_name(err)} received"
    else:
        reason = f"{part}: {type(err).__name__}: {err}".splitlines()[0]
    metrics.update(status.partial_metrics(err))
    metrics.update(status=kind, reason=reason, stopped_at={"part": part, **status.stopped_at(err)})
    episode.update(status.partial(err))
    at = metrics["stopped_at"]
    where = ", ".join(f"{k} {at[k]}" for k in ("episode", "step", "time_s") if k in at)
    progress(f"{metrics['experiment']}: {kind} ({reason}){' at ' + where if where else ''}")


class _SignalsDeferred:
    """From ``start`` on, SIGINT and SIGTERM are only noted (main thread); ``finish`` restores
    the handlers and raises ``RunInterrupted`` if one came. Blocking the signals would not do:
    the recorder's threads would take them."""

    def __init__(self) -> None:
        self.received: list[str] = []
        self.previous: dict[int, Any] = {}

    def _note(self, signum: int, _frame: object) -> None:
        self.received.append(signal.Signals(signum).name)
        progress(f"{self.received[-1]} received: stopping once the files are written")

    def start(self) -> None:
        if not self.previous and threading.current_thread() is threading.main_thread():
            self.previous = {
                s: signal.signal(s, self._note) for s in (signal.SIGINT, signal.SIGTERM)
            }

    def finish(self) -> None:
        for sig, handler in self.previous.items():
            signal.signal(sig, handler)
        self.previous = {}
        if self.received:
            raise status.RunInterrupted(self.received[0])


def _recorded_model(cfg: DictConfig, pose_part: str | None) -> Any:
    """The MuJoCo model whose body poses the episode holds (``robot/*``), for the 3D view."""
    if pose_part is None:
        return None
    from admittance_bench.env.presets import plugin_config

    if pose_part == "full_stack":
        config = tuple(sorted(plugin_config(cfg.env).items()))
        return _scene_model(str(cfg.scene.file), config)
    return _scene_model(str(cfg.experiment.tracking.scene), None)


@functools.lru_cache(maxsize=4)
def _scene_model(scene: str, config: tuple[tuple[str, str], ...] | None) -> Any:
    """A scene compiled for the recorder, which only reads it: compiled once per process (the
    runs of a batch share it)."""
    from admittance_bench.assets import scene_path
    from admittance_bench.env.sim import load_model

    return load_model(scene_path(scene), plugin_config=None if config is None else dict(config))


def _nonempty(episode: Episode) -> Episode:
    """Without the groups that have no sample (a part stopped at its first step)."""
    empty = [g for g in trajectory.groups(episode) if len(episode[g + "/time"]) == 0]
    return {k: v for k, v in episode.items() if not any(k.startswith(g + "/") for g in empty)}


def _write_outputs(
    cfg: DictConfig, run_dir: Path, metrics: dict[str, Any], episode: Episode,
    pose_part: str | None = None,
) -> None:  # fmt: skip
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
    episode = _nonempty(episode)
    if episode:
        trajectory.save(episode, run_dir)
        if cfg.recorder.enabled:
            _record(cfg, run_dir, metrics, episode, pose_part if "robot/xpos" in episode else None)
    io.write_json_atomic(run_dir / "metrics.json", metrics)
    print(table)
    progress(f"wrote {run_dir} in {wall:.1f} s")


def _record(
    cfg: DictConfig, run_dir: Path, metrics: dict[str, Any], episode: Episode,
    pose_part: str | None,
) -> None:  # fmt: skip
    """``recording.rrd``; for a run that stopped early a failure to record is noted, not raised."""
    from admittance_bench.record import record_episode

    try:
        record_episode(
            run_dir / "recording.rrd",
            episode,
            _recorded_model(cfg, pose_part),
            pose_rate_hz=float(cfg.recorder.robot_rate_hz),
            tested_joint=str(cfg.experiment.tracking.joint),
        )
    except Exception as err:
        if metrics["status"] == "ok":
            raise
        metrics["recording"] = f"not written: {type(err).__name__}: {err}".splitlines()[0]
