"""Parts of runs computed elsewhere (a batch), for ``app.run`` to take instead of computing them.

``app.run(cfg, run_dir)`` runs an experiment's parts in order. When a part of that very run (the
same config, ``run_key``) was computed beforehand, together with other runs in one batch
(``batched.compute_parts``), ``app.run`` takes its result from here: within ``provide(cfgs,
results)``, ``take(part, cfg)`` returns what was computed, or raises how it stopped (a divergence
as ``DivergenceError``, with what the batch recorded attached), or returns None for a part or a run
that was not precomputed. Everything else (status, skipping, writing) stays ``app.run``'s own.
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import Any

from omegaconf import DictConfig, OmegaConf

from admittance_bench.errors import DivergenceError

PartResult = tuple[dict[str, Any], dict[str, Any]]
Outcome = PartResult | str | BaseException  # a part's result, or how it stopped

# run_key -> part -> outcome, while ``provide`` is on
_RESULTS: dict[str, dict[str, Outcome]] = {}


def run_key(cfg: DictConfig) -> str:
    """The whole config (less Hydra's node and ``rerun``): which run a precomputed part is for."""
    container = OmegaConf.to_container(cfg, resolve=True)
    assert isinstance(container, dict)
    kept = {str(k): v for k, v in container.items() if k not in ("hydra", "rerun")}
    return json.dumps(kept, sort_keys=True, default=str)


@contextmanager
def provide(cfgs: Sequence[DictConfig], results: Sequence[dict[str, Outcome]]) -> Iterator[None]:
    """Within the block, ``take`` finds ``results[i]`` (part -> outcome) for ``cfgs[i]``."""
    keys = [run_key(cfg) for cfg in cfgs]
    for key, result in zip(keys, results, strict=True):
        if result:
            _RESULTS[key] = result
    try:
        yield
    finally:
        for key in keys:
            _RESULTS.pop(key, None)


def take(part: str, cfg: DictConfig) -> PartResult | None:
    """The precomputed result of ``part`` for the run ``cfg`` (None: compute it as usual); a
    stored divergence or error is raised."""
    if not _RESULTS:
        return None
    outcome = _RESULTS.get(run_key(cfg), {}).get(part)
    if outcome is None:
        return None
    if isinstance(outcome, BaseException):
        raise outcome
    if isinstance(outcome, str):
        raise DivergenceError(outcome)
    return outcome
