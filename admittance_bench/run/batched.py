"""Many runs of one sweep in one process: the MuJoCo parts stepped together (``mujoco.batch``).

``run_batched(cfgs, run_dirs)`` gives every run exactly the files ``app.run(cfg, run_dir)`` writes
(the same ``metrics.json``, ``trajectories.npz``, ``table.md``, ``recording.rrd``): runs that may
share a batch (``batch_key``) are grouped; for each group the batched parts (``tracking``:
``batched_tracking``, ``full_stack``: ``batched_stack``) are computed together, and then each run
goes through ``app.run`` with those parts taken from the batch instead of recomputed
(``precomputed_parts``), so status, divergence, skipping and writing stay ``app.run``'s own. The
other parts (``admittance`` on the exact discrete model, in milliseconds) run per run as usual.

Runs may share a batch when their configs differ only in ``seed`` and in the controllers'
parameters (``outer``, ``inner``, ``baseline_outer``, ``baseline_inner``): everything else
(scene, env, durations, CLIK, cost weights, recorder) fixes the model and the time axis.
``experiment=benchmark`` is never batched (it measures one process).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from admittance_bench.errors import DivergenceError

# keys whose values may differ between the runs of one batch
PER_RUN_KEYS = ("seed", "outer", "inner", "baseline_outer", "baseline_inner", "rerun", "hydra")
BATCHED_PARTS = ("tracking", "full_stack")
NOT_BATCHED_EXPERIMENTS = ("benchmark", "admittance")

PartResult = tuple[dict[str, Any], dict[str, Any]]
Outcome = PartResult | str | BaseException  # a part's result, or how it stopped


def batch_key(cfg: DictConfig) -> str:
    """The config without what may differ per run: runs with equal keys may share a batch."""
    container = OmegaConf.to_container(cfg, resolve=True)
    assert isinstance(container, dict)
    shared = {str(k): v for k, v in container.items() if k not in PER_RUN_KEYS}
    return json.dumps(shared, sort_keys=True, default=str)


def run_key(cfg: DictConfig) -> str:
    """The whole config (less Hydra's node and ``rerun``): which run a precomputed part is for."""
    container = OmegaConf.to_container(cfg, resolve=True)
    assert isinstance(container, dict)
    kept = {str(k): v for k, v in container.items() if k not in ("hydra", "rerun")}
    return json.dumps(kept, sort_keys=True, default=str)


def batchable(cfg: DictConfig) -> bool:
    """Whether a run may join a batch: it has a part that batching speeds up, and its config does
    not opt out (``experiment.batched: false``, read when the key exists)."""
    name = str(cfg.experiment.name)
    if not bool(cfg.experiment.get("batched", True)):
        return False
    return name not in NOT_BATCHED_EXPERIMENTS and any(
        p in cfg.experiment.parts for p in BATCHED_PARTS
    )


def plan(cfgs: Sequence[DictConfig]) -> list[list[int]]:
    """Indices of ``cfgs`` grouped into batches (first-seen order); unbatchable runs alone."""
    groups: dict[str, list[int]] = {}
    out: list[list[int]] = []
    for i, cfg in enumerate(cfgs):
        if not batchable(cfg):
            out.append([i])
            continue
        key = batch_key(cfg)
        if key not in groups:
            groups[key] = []
            out.append(groups[key])
        groups[key].append(i)
    return out


def compute_parts(
    cfgs: Sequence[DictConfig], progress: Callable[[str], None], nthread: int = 1
) -> list[dict[str, Outcome]]:
    """The batched parts of runs that share a batch: per run, part -> result or divergence."""
    from admittance_bench.run.batched_stack import full_stack_blocks
    from admittance_bench.run.batched_tracking import tracking_blocks

    parts = [p for p in BATCHED_PARTS if p in cfgs[0].experiment.parts]
    out: list[dict[str, Outcome]] = [{} for _ in cfgs]
    for part in parts:
        fn = tracking_blocks if part == "tracking" else full_stack_blocks
        progress(f"batched {part}: {len(cfgs)} runs in one batch")
        for i, result in enumerate(fn(cfgs, progress, nthread)):
            out[i][part] = result
    return out


# run_key -> part -> result, read by the part functions below while ``precomputed_parts`` is on
_CACHE: dict[str, dict[str, Outcome]] = {}


def _cached(part: str, cfg: DictConfig) -> PartResult:
    result = _CACHE[run_key(cfg)][part]
    if isinstance(result, BaseException):
        raise result
    if isinstance(result, str):
        raise DivergenceError(result)
    return result


@contextmanager
def precomputed_parts(
    cfgs: Sequence[DictConfig], results: Sequence[dict[str, Outcome]]
) -> Iterator[None]:
    """Within the block, ``app.run`` takes these runs' batched parts from ``results``.

    It points ``app.PARTS`` (part -> (module, function)) at ``cached_*`` for the runs' parts and
    puts the table back afterwards; a run not in ``results`` is computed as usual.
    """
    from admittance_bench.run import app

    saved = dict(app.PARTS)
    for cfg, result in zip(cfgs, results, strict=True):
        _CACHE[run_key(cfg)] = result
    uncached = {part: saved[part] for part in BATCHED_PARTS}

    def lookup(part: str) -> Callable[[DictConfig, Callable[[str], None]], PartResult]:
        def fn(cfg: DictConfig, progress: Callable[[str], None]) -> PartResult:
            if part in _CACHE.get(run_key(cfg), {}):
                return _cached(part, cfg)
            module, function = uncached[part]
            import importlib

            single: Callable[[DictConfig, Callable[[str], None]], PartResult]
            single = getattr(importlib.import_module(module), function)
            return single(cfg, progress)

        return fn

    global _LOOKUP
    _LOOKUP = {part: lookup(part) for part in BATCHED_PARTS}
    for part in BATCHED_PARTS:
        app.PARTS[part] = (__name__, f"_dispatch_{part}")
    try:
        yield
    finally:
        app.PARTS.clear()
        app.PARTS.update(saved)
        for cfg in cfgs:
            _CACHE.pop(run_key(cfg), None)


_LOOKUP: dict[str, Callable[[DictConfig, Callable[[str], None]], PartResult]] = {}


def _dispatch_tracking(cfg: DictConfig, progress: Callable[[str], None]) -> PartResult:
    return _LOOKUP["tracking"](cfg, progress)


def _dispatch_full_stack(cfg: DictConfig, progress: Callable[[str], None]) -> PartResult:
    return _LOOKUP["full_stack"](cfg, progress)


def run_batched(
    cfgs: Sequence[DictConfig],
    run_dirs: Sequence[str | Path],
    progress: Callable[[str], None] | None = None,
    nthread: int = 1,
) -> list[dict[str, Any]]:
    """``app.run(cfgs[i], run_dirs[i])`` for every i, the MuJoCo parts batched; the metrics."""
    from admittance_bench.config.validate import validate
    from admittance_bench.run import app

    say = app.progress if progress is None else progress
    for cfg in cfgs:
        validate(cfg)
    metrics: list[dict[str, Any]] = [{} for _ in cfgs]
    for group in plan(cfgs):
        members = [cfgs[i] for i in group]
        alone = len(members) == 1 or not batchable(members[0])
        results = [{}] * len(members) if alone else compute_parts(members, say, nthread)
        with precomputed_parts(members, results):
            for i in group:
                metrics[i] = app.run(cfgs[i], run_dirs[i])
    return metrics
