"""``run(cfg, run_dir)``: one run of an experiment, from a composed config to the run folder;
``run_all(cfgs, run_dirs)``: many, those that may share a batch over the rows of one physics.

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
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from omegaconf import DictConfig

from admittance_bench import episode as trajectory
from admittance_bench.config.parts import PARTS, parts_of
from admittance_bench.config.validate import validate
from admittance_bench.episode import Episode
from admittance_bench.errors import ConfigError, DivergenceError, ModelError
from admittance_bench.metrics.layout import METRICS_VERSION
from admittance_bench.run import io, status
from admittance_bench.run.outcome import Stopped
from admittance_bench.run.plan import plan

PartResult = tuple[dict[str, Any], Episode]
Outcome = Any  # a part's PartResult for one run, or the Stopped of how it stopped
Progress = Callable[[str], None]


def _part(name: str, cfgs: Sequence[DictConfig], say: Progress, nthread: int) -> list[Outcome]:
    """Part ``name`` of every run of ``cfgs`` (runs that may share a batch): one Outcome each."""
    module, function = PARTS[name].loop  # imported here: a tracking run need not import the rest
    fn = getattr(importlib.import_module(module), function)
    if PARTS[name].over_rows:  # (cfgs, progress, nthread) -> one Outcome per run
        outcomes: list[Outcome] = fn(cfgs, say, nthread)
        return outcomes
    out: list[Outcome] = []
    for cfg in cfgs:
        if out and isinstance(out[-1], Stopped) and isinstance(out[-1].error, KeyboardInterrupt):
            out.append(out[-1])  # the runs after it never start
            continue
        try:
            out.append(fn(cfg, say))
        except (ConfigError, ModelError):
            raise
        except BaseException as err:  # a stop outside the part's loop (e.g. a bug)
            out.append(Stopped(err))
    return out


def progress(message: str) -> None:
    """One progress line on stderr (stdout is kept for the tables)."""
    print(f"[admittance-bench] {message}", file=sys.stderr, flush=True)


def run(cfg: DictConfig, run_dir: str | Path, label: str = "") -> dict[str, Any]:
    """Run the experiment ``cfg.experiment.name`` and write its files into ``run_dir``.

    Returns the metrics dictionary that was written to ``metrics.json``. A run folder whose
    ``metrics.json`` says ok for the same config (``config_hash``) is skipped unless
    ``cfg.rerun``. A part that diverges ends the run with status diverged (returned); an
    interruption (Ctrl-C, SIGTERM) or a bug ends it with status interrupted or failed and is
    re-raised after the files are written. Either way the episode recorded until the stop is
    kept, and ``stopped_at`` holds the part, episode, step and time. ``label`` (the keys that
    tell the run apart in its sweep, ``env=slow``) goes into the printed table's status line.
    """
    return run_all([cfg], [run_dir], labels=[label])[0]


def run_all(
    cfgs: Sequence[DictConfig], run_dirs: Sequence[str | Path], nthread: int = 1,
    max_batch: int = 256, say: Progress = progress, labels: Sequence[str] | None = None,
) -> list[dict[str, Any]]:  # fmt: skip
    """``run(cfgs[i], run_dirs[i])`` for every i: runs that may share a batch (``plan``, at most
    ``max_batch``) run each part over their rows together (the physics on ``nthread`` threads).

    Every run writes exactly the files it writes alone. Every config is validated first; a stop
    that is not a divergence is re-raised once its group's files are written. ``labels[i]``
    names what tells run i apart in its sweep, for its table's status line.
    """
    labels = list(labels) if labels is not None else [""] * len(cfgs)
    if len(cfgs) != len(run_dirs) or len(labels) != len(cfgs):
        raise ValueError(
            f"run_all: {len(cfgs)} configs for {len(run_dirs)} run folders, {len(labels)} labels"
        )
    for cfg in cfgs:
        validate(cfg)
    metrics: list[dict[str, Any]] = [{} for _ in cfgs]
    for group in plan(cfgs, max_batch):
        done = _run_group(
            [cfgs[i] for i in group], [Path(run_dirs[i]) for i in group], nthread, say,
            [labels[i] for i in group],
        )  # fmt: skip
        for i, m in zip(group, done, strict=True):
            metrics[i] = m
    return metrics


def _run_group(
    cfgs: Sequence[DictConfig], run_dirs: Sequence[Path], nthread: int, say: Progress,
    labels: Sequence[str],
) -> list[dict[str, Any]]:  # fmt: skip
    """The runs of one batch: skip the finished ones, run the parts, write every run's files."""
    n = len(cfgs)
    metrics: list[dict[str, Any]] = [{} for _ in range(n)]
    going: list[int] = []
    for r, (cfg, run_dir) in enumerate(zip(cfgs, run_dirs, strict=True)):
        run_dir.mkdir(parents=True, exist_ok=True)
        digest = status.config_hash(cfg)
        previous = None if cfg.get("rerun", False) else _finished_ok(run_dir, digest)
        if previous is not None:
            say(f"skipped {run_dir}: ok with the same config (rerun=true runs it again)")
            metrics[r] = previous
            continue
        for name in OUTPUTS:  # a rerun replaces everything; a hard kill leaves no stale metrics
            (run_dir / name).unlink(missing_ok=True)
        metrics[r] = {
            "metrics_version": METRICS_VERSION,
            "experiment": cfg.experiment.name,
            "status": "ok",
            "reason": "",
            "seed": int(cfg.seed),
            "config_hash": digest,
            "config": status.run_config(cfg),
        }
        going.append(r)
    if not going:
        return metrics
    written = list(going)
    name = cfgs[going[0]].experiment.name
    parts = parts_of(cfgs[going[0]].experiment.parts)
    episodes: list[Episode] = [{} for _ in range(n)]
    stops: list[Stopped | None] = [None] * n
    pose_parts: list[str | None] = [None] * n  # the last part that logged body poses (robot/*)
    started = time.perf_counter()
    deferred = _SignalsDeferred()
    part = parts[0]
    try:
        for part in parts:
            if not going:
                break
            rows = f" ({len(going)} runs)" if len(going) > 1 else ""
            say(f"{name}: {part}{rows} ...")
            t0 = time.perf_counter()
            outcomes = _part(part, [cfgs[r] for r in going], say, nthread)
            still = []
            for r, outcome in zip(going, outcomes, strict=True):
                if isinstance(outcome, Stopped):  # diverged, interrupted, or a bug
                    deferred.start()  # first: a second Ctrl-C waits until the files are written
                    stops[r] = outcome
                    _stopped(metrics[r], episodes[r], part, outcome, say)
                    if _has_poses(outcome.series):
                        pose_parts[r] = part
                    continue
                block, part_episode = outcome
                metrics[r].update(block)
                episodes[r].update(part_episode)
                pose_parts[r] = part if _has_poses(part_episode) else pose_parts[r]
                still.append(r)
            going = still
            say(f"{name}: {part} done in {time.perf_counter() - t0:.1f} s")
    except (ConfigError, ModelError):
        raise  # a user error found late: nothing but Hydra's record is written
    except BaseException as err:  # a stop outside a part's own handling (e.g. in a progress line)
        deferred.start()
        stopped = Stopped(err)
        for r in going:
            stops[r] = stopped
            _stopped(metrics[r], episodes[r], part, stopped, say)
    wall = time.perf_counter() - started
    deferred.start()
    try:
        for r in written:
            metrics[r]["wall_time_s"] = wall
            _write_outputs(
                cfgs[r], run_dirs[r], metrics[r], episodes[r], pose_parts[r], say, labels[r]
            )
    finally:
        deferred.finish()
    for stop in stops:
        if stop is not None and not isinstance(stop.error, DivergenceError):
            raise stop.error
    return metrics


# what a run writes (besides Hydra's .hydra/)
OUTPUTS = ("metrics.json", "table.md", trajectory.FILENAME, "recording.rrd")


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


def _stopped(
    metrics: dict[str, Any], episode: Episode, part: str, stop: Stopped, say: Progress
) -> None:
    """Status, reason, location and the partial episode of a part stopped as ``stop`` says."""
    err, kind = stop.error, stop.status
    if kind == "diverged":
        reason = f"{part}: {err}"
    elif kind == "interrupted":
        reason = f"{part}: {status.signal_name(err)} received"
    else:
        reason = f"{part}: {type(err).__name__}: {err}".splitlines()[0]
    metrics.update(stop.metrics)
    metrics.update(status=kind, reason=reason, stopped_at={"part": part, **stop.location})
    episode.update(stop.series)
    at = metrics["stopped_at"]
    where = ", ".join(f"{k} {at[k]}" for k in ("episode", "step", "time_s") if k in at)
    say(f"{metrics['experiment']}: {kind} ({reason}){' at ' + where if where else ''}")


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

    scene = PARTS[pose_part].scene
    if scene == "contact":
        config = tuple(sorted(plugin_config(cfg.env).items()))
        return _scene_model(str(cfg.scene.file), config)
    if scene == "task":
        config = tuple(sorted(plugin_config(cfg.env).items()))
        return _scene_model(str(cfg.experiment[pose_part].scene), config)
    return _scene_model(str(cfg.experiment.tracking.scene), None)


@functools.lru_cache(maxsize=4)
def _scene_model(scene: str, config: tuple[tuple[str, str], ...] | None) -> Any:
    """A scene compiled for the recorder, which only reads it: compiled once per process (the
    runs of a batch share it)."""
    from admittance_bench.assets import scene_path
    from admittance_bench.env.sim import load_model

    return load_model(scene_path(scene), plugin_config=None if config is None else dict(config))


def _has_poses(episode: Mapping[str, Any]) -> bool:
    """Whether an episode holds body poses: ``robot/xpos`` or a stack's ``<group>/robot/xpos``."""
    return any(k == "robot/xpos" or k.endswith("/robot/xpos") for k in episode)


def _nonempty(episode: Episode) -> Episode:
    """Without the groups that have no sample (a part stopped at its first step); a stack's
    body poses (``<group>/robot/*``, a group of their own) stay if they have samples."""
    empty = {g for g in trajectory.groups(episode) if len(episode[g + "/time"]) == 0}
    return {k: v for k, v in episode.items() if k.rsplit("/", 1)[0] not in empty}


def _write_outputs(
    cfg: DictConfig, run_dir: Path, metrics: dict[str, Any], episode: Episode,
    pose_part: str | None, say: Progress, label: str = "",
) -> None:  # fmt: skip
    from admittance_bench.report.tables import comparison_tables

    # wall time varies between runs: keep it out of the reproducible metrics file
    wall = metrics.pop("wall_time_s")
    table = comparison_tables(metrics, run_label=label)
    for name, part in PARTS.items():  # the parts with files and a table of their own
        if part.files is not None and isinstance(metrics.get(name), dict):
            write = getattr(importlib.import_module(part.files[0]), part.files[1])
            table += "\n" + write(run_dir, metrics[name], bool(cfg.recorder.enabled))
    io.write_text_atomic(run_dir / "table.md", table)
    episode = _nonempty(episode)
    if episode:
        trajectory.save(episode, run_dir)
        if cfg.recorder.enabled:
            _record(cfg, run_dir, metrics, episode, pose_part if _has_poses(episode) else None)
    io.write_json_atomic(run_dir / "metrics.json", metrics)
    print(table)
    say(f"wrote {run_dir} in {wall:.1f} s")


def _record(
    cfg: DictConfig, run_dir: Path, metrics: dict[str, Any], episode: Episode,
    pose_part: str | None,
) -> None:  # fmt: skip
    """``recording.rrd``; for a run that stopped early a failure to record is noted, not raised."""
    from admittance_bench.record import record_episode
    from admittance_bench.record.layout import poses_of

    try:
        record_episode(
            run_dir / "recording.rrd",
            poses_of(episode, pose_part),
            _recorded_model(cfg, pose_part),
            pose_rate_hz=float(cfg.recorder.robot_rate_hz),
            tested_joint=str(cfg.experiment.tracking.joint),
            experiment=str(cfg.experiment.name),
        )
    except Exception as err:
        if metrics["status"] == "ok":
            raise
        metrics["recording"] = f"not written: {type(err).__name__}: {err}".splitlines()[0]
