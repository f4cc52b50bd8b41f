"""Grouping runs by their config without the seed, and mean ± std over seeds of every metric.

Runs with the same config except ``seed`` form a group. Only runs with status "ok" enter the
statistics; the others are listed apart by the tables. The std is the sample standard deviation
over seeds (ddof = 1), NaN for a single seed. A metric written as null (a NaN or Inf that JSON
cannot hold) counts as NaN, so it shows in the mean instead of silently dropping a seed.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from admittance_bench.report import sweep
from admittance_bench.report.runs import Run

# Keys of metrics.json that describe the run rather than measure it.
NOT_METRICS = frozenset({"experiment", "status", "reason", "seed", "config", "metrics_version"})


@dataclass(frozen=True)
class Summary:
    """Mean and sample std of one metric over the n seeds of a group."""

    mean: float
    std: float
    n: int

    @property
    def same_every_seed(self) -> bool:
        """Several seeds, one value: printed as such, not as ``± 0``."""
        return self.n > 1 and self.std == 0.0


@dataclass
class Group:
    """Runs that share a config except for the seed."""

    id: str  # "G1", "G2", ... in order of first appearance
    label: str  # experiment and the overrides other than seed, e.g. "tracking inner.gamma=0.5"
    experiment: str
    runs: list[Run] = field(default_factory=list)

    @property
    def ok_runs(self) -> list[Run]:
        return [r for r in self.runs if r.ok]

    @property
    def failed_runs(self) -> list[Run]:
        return [r for r in self.runs if not r.ok]

    def summaries(self) -> dict[str, Summary]:
        """mean ± std over the ok runs of every numeric metric (dotted name -> Summary)."""
        values: dict[str, list[float]] = {}
        for run in self.ok_runs:
            for name, value in flatten_metrics(run.metrics).items():
                values.setdefault(name, []).append(value)
        return {name: summarize(v) for name, v in values.items()}

    def seeds(self) -> list[int | None]:
        return [r.seed for r in self.ok_runs]

    def ignores_seed(self) -> bool:
        """Whether the group has several ok seeds and every metric is the same in each: the
        experiment, as configured, does not use the seed."""
        flats = [flatten_metrics(r.metrics) for r in self.ok_runs]
        if len(flats) < 2:
            return False
        first = flats[0]
        return all(
            f.keys() == first.keys()
            and all(f[k] == first[k] or (math.isnan(f[k]) and math.isnan(first[k])) for k in f)
            for f in flats[1:]
        )


def summarize(values: list[float]) -> Summary:
    """Mean and sample std (ddof = 1; NaN when n = 1) of ``values``; 0 when they are equal."""
    arr = np.asarray(values, dtype=float)
    if arr.size > 1 and np.all(arr == arr[0]):  # exactly, not np.std's rounding of equal values
        return Summary(mean=float(arr[0]), std=0.0, n=int(arr.size))
    std = float(np.std(arr, ddof=1)) if arr.size > 1 else math.nan
    return Summary(mean=float(np.mean(arr)), std=std, n=int(arr.size))


def flatten_metrics(metrics: dict[str, Any], prefix: str = "") -> dict[str, float]:
    """Every numeric leaf of ``metrics.json`` under a dotted name; list entries get ``[i]``.

    Strings and booleans are skipped, as are the descriptive top-level keys in ``NOT_METRICS``;
    null becomes NaN.
    """
    flat: dict[str, float] = {}
    for key, value in metrics.items():
        if not prefix and key in NOT_METRICS:
            continue
        _flatten_into(flat, f"{prefix}{key}", value)
    return flat


def _flatten_into(flat: dict[str, float], name: str, value: Any) -> None:
    if isinstance(value, dict):
        for key, sub in value.items():
            _flatten_into(flat, f"{name}.{key}", sub)
    elif isinstance(value, list):
        for i, sub in enumerate(value):
            _flatten_into(flat, f"{name}[{i}]", sub)
    elif value is None:
        flat[name] = math.nan
    elif isinstance(value, int | float) and not isinstance(value, bool):
        flat[name] = float(value)


def _without_seed(config: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in config.items() if k not in ("seed", "hydra")}


def _label_overrides(overrides: list[str]) -> list[str]:
    """Overrides that name the config: not the seed, not Hydra's own (paths, launcher, ...)."""
    kept = []
    for item in overrides:
        key = item.split("=", 1)[0].lstrip("+~")
        if key in ("seed", "experiment") or key.startswith("hydra"):
            continue
        kept.append(item)
    return kept


def group_key(run: Run) -> str:
    """What runs of one group share: the config without the seed (or, lacking a config, the
    experiment and the overrides without the seed)."""
    if run.config is not None:
        return json.dumps(_without_seed(run.config), sort_keys=True, default=str)
    return json.dumps([run.experiment, sorted(_label_overrides(run.overrides))])


def group_runs(runs: list[Run]) -> list[Group]:
    """Runs grouped by :func:`group_key`, in order of first appearance; labels made unique."""
    groups: dict[str, Group] = {}
    for run in runs:
        key = group_key(run)
        if key not in groups:
            label = " ".join([run.experiment, *_label_overrides(run.overrides)])
            groups[key] = Group(id=f"G{len(groups) + 1}", label=label, experiment=run.experiment)
        groups[key].runs.append(run)
    seen: dict[str, int] = {}
    for group in groups.values():
        seen[group.label] = seen.get(group.label, 0) + 1
        if seen[group.label] > 1:  # same overrides, different config (e.g. changed defaults)
            group.label = f"{group.label} (config variant {seen[group.label]})"
    return list(groups.values())


def group_config(group: Group) -> dict[str, str]:
    """The group's config, flat (``sweep.flat_config``): its runs' ``.hydra/config.yaml``, else
    the config ``metrics.json`` records, else its overrides."""
    run = group.runs[0]
    config = run.config if run.config is not None else run.metrics.get("config")
    if isinstance(config, Mapping):
        flat = sweep.flat_config(config)
        if "experiment" not in flat:
            flat["experiment"] = group.experiment
        return flat
    return {"experiment": group.experiment, **sweep.overrides_config(run.overrides)}
