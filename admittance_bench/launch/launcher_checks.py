"""The launcher of a multirun, checked before Hydra instantiates it: its values and its machine.

A launcher's own checks run inside Hydra's instantiation (a wrapped, repeated message) and the
SLURM launcher finds a missing ``sbatch`` only when it submits (a traceback); here both are one
line naming ``hydra.launcher.<key>`` or ``hydra/launcher=<name>``, before any folder exists.
``n_jobs`` follows joblib's convention: -1 is every core.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable
from typing import Any

from omegaconf import DictConfig, OmegaConf

from admittance_bench.errors import ConfigError


def _int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _n_jobs(v: Any) -> bool:
    return _int(v) and (v >= 1 or v == -1)


def _positive(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and v > 0 and v < float("inf")


def _optional_count(v: Any) -> bool:
    return v is None or (_int(v) and v >= 1)


N_JOBS = "an integer >= 1, or -1 for every core"
COUNT = "an integer >= 1"
# launcher (hydra/launcher=<name>) -> (key, predicate, what is allowed)
RULES: dict[str, list[tuple[str, Callable[[Any], bool], str]]] = {
    "batched": [
        ("nthread", lambda v: _int(v) and v >= 0, "an integer >= 0 (0: every core)"),
        ("max_batch", lambda v: _int(v) and v >= 1, COUNT),
        ("n_jobs", _n_jobs, N_JOBS),
    ],
    "joblib": [
        ("n_jobs", _n_jobs, N_JOBS),
        ("timeout", lambda v: v is None or _positive(v), "null or a time > 0 [s]"),
        (
            "backend",
            lambda v: v in (None, "loky", "multiprocessing", "threading", "sequential"),
            "null, loky, multiprocessing, threading or sequential",
        ),
        ("prefer", lambda v: v in (None, "processes", "threads"), "null, processes or threads"),
        ("require", lambda v: v in (None, "sharedmem"), "null or sharedmem"),
        ("mmap_mode", lambda v: v in (None, "r+", "r", "w+", "c"), "null, r+, r, w+ or c"),
        ("verbose", lambda v: _int(v) and v >= 0, "an integer >= 0"),
    ],
}
for _name in ("submitit_local", "submitit_slurm"):
    RULES[_name] = [
        ("timeout_min", _positive, "a time > 0 [min]"),
        ("cpus_per_task", _optional_count, f"null or {COUNT}"),
        ("tasks_per_node", _optional_count, f"null or {COUNT}"),
        ("nodes", _optional_count, f"null or {COUNT}"),
        ("mem_gb", lambda v: v is None or _positive(v), "null or a size > 0 [GB]"),
    ]
RULES["submitit_slurm"].append(("array_parallelism", lambda v: _int(v) and v >= 1, COUNT))


def cores() -> int:
    """The cores this process may run on (what ``n_jobs=-1`` means)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def check_launcher(hydra_cfg: DictConfig) -> None:
    """``ConfigError`` for a bad value of the chosen launcher, or SLURM without ``sbatch``."""
    name = str(hydra_cfg.hydra.runtime.choices.get("hydra/launcher", ""))
    node = hydra_cfg.hydra.launcher
    from admittance_bench.config.numbers import check_numbers

    check_numbers(OmegaConf.create({"hydra": {"launcher": node}}), under_hydra=True)
    for key, ok, allowed in RULES.get(name, []):
        if key in node and not ok(node[key]):
            value = node[key]
            raise ConfigError(f"hydra.launcher.{key}={value!r} is invalid: allowed is {allowed}")
    if name == "submitit_slurm" and shutil.which("sbatch") is None:
        raise ConfigError(
            "hydra/launcher=submitit_slurm is invalid: sbatch is not on PATH (no SLURM here); "
            "allowed is a machine with SLURM, or hydra/launcher=batched, joblib, submitit_local "
            "or basic"
        )
