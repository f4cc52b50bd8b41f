"""Which runs may share a batch: ``plan(cfgs, max_batch)`` groups the runs of a sweep.

Runs may share a batch (one ``Physics`` over their rows) when their configs differ only in
``seed`` and in the controllers' parameters (``outer``, ``inner``, ``baseline_outer``,
``baseline_inner``): everything else (scene, env, durations, CLIK, cost weights, recorder) fixes
the model and the time axis. A run without a part over rows (``config.parts.Part.over_rows``)
runs alone, and so does a config with ``experiment.batched: false``.
"""

from __future__ import annotations

import json
from collections.abc import Sequence

from omegaconf import DictConfig, OmegaConf

from admittance_bench.config.parts import PARTS

# keys whose values may differ between the runs of one batch
PER_RUN_KEYS = ("seed", "outer", "inner", "baseline_outer", "baseline_inner", "rerun", "hydra")


def batch_key(cfg: DictConfig) -> str:
    """The config without what may differ per run: runs with equal keys may share a batch."""
    container = OmegaConf.to_container(cfg, resolve=True)
    assert isinstance(container, dict)
    shared = {str(k): v for k, v in container.items() if k not in PER_RUN_KEYS}
    return json.dumps(shared, sort_keys=True, default=str)


def batchable(cfg: DictConfig) -> bool:
    """Whether a run may join a batch: it has a part over rows, and its config does not opt out
    (``experiment.batched: false``, read when the key exists)."""
    if not bool(cfg.experiment.get("batched", True)):
        return False
    return any(PARTS[str(p)].over_rows for p in cfg.experiment.parts if str(p) in PARTS)


def plan(cfgs: Sequence[DictConfig], max_batch: int = 256) -> list[list[int]]:
    """Indices of ``cfgs`` grouped into batches of at most ``max_batch`` (first-seen order);
    unbatchable runs alone."""
    groups: dict[str, list[int]] = {}
    out: list[list[int]] = []
    for i, cfg in enumerate(cfgs):
        if not batchable(cfg):
            out.append([i])
            continue
        key = batch_key(cfg)
        if key not in groups or len(groups[key]) >= max_batch:
            groups[key] = []
            out.append(groups[key])
        groups[key].append(i)
    return out
