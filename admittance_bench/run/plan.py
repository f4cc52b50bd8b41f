"""Many runs of one sweep in one process: the MuJoCo parts stepped together (``mujoco.batch``).

``run_batched(cfgs, run_dirs)`` gives every run exactly the files ``app.run(cfg, run_dir)`` writes
(the same ``metrics.json``, ``trajectories.npz``, ``table.md``, ``recording.rrd``): runs that may
share a batch (``batch_key``) are grouped; for each group the batched parts (``tracking``:
``batched_tracking``, ``full_stack``: ``batched_stack``) are computed together, and then each run
goes through ``app.run`` with those parts taken from the batch instead of recomputed
(``precomputed.provide``), so status, divergence, skipping and writing stay ``app.run``'s own. The
other parts (``admittance`` on the exact discrete model, in milliseconds) run per run as usual.

Runs may share a batch when their configs differ only in ``seed`` and in the controllers'
parameters (``outer``, ``inner``, ``baseline_outer``, ``baseline_inner``): everything else
(scene, env, durations, CLIK, cost weights, recorder) fixes the model and the time axis.
``experiment=benchmark`` is never batched (it measures one process).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from admittance_bench.run.precomputed import Outcome, provide

# keys whose values may differ between the runs of one batch
PER_RUN_KEYS = ("seed", "outer", "inner", "baseline_outer", "baseline_inner", "rerun", "hydra")
BATCHED_PARTS = ("tracking", "full_stack")
NOT_BATCHED_EXPERIMENTS = ("benchmark", "admittance")


def batch_key(cfg: DictConfig) -> str:
    """The config without what may differ per run: runs with equal keys may share a batch."""
    container = OmegaConf.to_container(cfg, resolve=True)
    assert isinstance(container, dict)
    shared = {str(k): v for k, v in container.items() if k not in PER_RUN_KEYS}
    return json.dumps(shared, sort_keys=True, default=str)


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
        with provide(members, results):
            for i in group:
                metrics[i] = app.run(cfgs[i], run_dirs[i])
    return metrics
