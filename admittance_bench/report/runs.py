"""Finding and reading run folders: metrics.json, .hydra/config.yaml, .hydra/overrides.yaml.

A run folder is any folder holding a ``metrics.json``; single runs and Hydra multirun folders
(``multirun/DATE/TIME/0/``, ``1/``, ...) are searched recursively. A folder with ``.hydra/`` but no
``metrics.json`` is a run that ended before writing its metrics: it is kept as status "missing".
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from admittance_bench.errors import AdmittanceBenchError

METRICS = "metrics.json"


class ReportInputError(AdmittanceBenchError):
    """A folder given to the report does not exist or holds no run: the message names it."""


@dataclass
class Run:
    """One run folder as the report sees it."""

    path: Path
    metrics: dict[str, Any]
    config: dict[str, Any] | None = None  # .hydra/config.yaml, None when absent
    overrides: list[str] = field(default_factory=list)  # .hydra/overrides.yaml

    @property
    def status(self) -> str:
        return str(self.metrics.get("status", "unknown"))

    @property
    def reason(self) -> str:
        return str(self.metrics.get("reason") or "")

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def seed(self) -> int | None:
        seed = self.metrics.get("seed", (self.config or {}).get("seed"))
        return None if seed is None else int(seed)

    @property
    def experiment(self) -> str:
        experiment = self.metrics.get("experiment") or (self.config or {}).get("experiment")
        if isinstance(experiment, dict):  # a config group: its name, if it records one
            experiment = experiment.get("name")
        return str(experiment or "unknown")


def _read_yaml(path: Path) -> Any:
    try:
        return yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError):
        return None


def read_run(folder: Path) -> Run:
    """Read one run folder; an unreadable ``metrics.json`` becomes status "unreadable"."""
    try:
        metrics = json.loads((folder / METRICS).read_text(encoding="utf-8"))
        if not isinstance(metrics, dict):
            raise ValueError("not a JSON object")
    except FileNotFoundError:
        metrics = {"status": "missing", "reason": f"no {METRICS} (the run ended before writing it)"}
    except (OSError, ValueError) as err:
        metrics = {"status": "unreadable", "reason": f"{METRICS}: {err}".splitlines()[0]}
    config = _read_yaml(folder / ".hydra" / "config.yaml")
    overrides = _read_yaml(folder / ".hydra" / "overrides.yaml")
    return Run(
        path=folder,
        metrics=metrics,
        config=config if isinstance(config, dict) else None,
        overrides=[str(o) for o in overrides] if isinstance(overrides, list) else [],
    )


def find_run_folders(directory: str | Path) -> list[Path]:
    """Run folders under ``directory`` (itself included), sorted; raises if there is none.

    Raises:
        ReportInputError: ``directory`` does not exist, or holds no ``metrics.json``.
    """
    root = Path(directory)
    if not root.is_dir():
        raise ReportInputError(f"DIR {str(directory)!r} does not exist or is not a folder")
    with_metrics = {p.parent for p in root.rglob(METRICS)}
    if not with_metrics:
        raise ReportInputError(f"DIR {str(directory)!r} holds no {METRICS} (searched recursively)")
    unfinished = {p.parent.parent for p in root.rglob(".hydra/config.yaml")} - with_metrics
    return sorted(with_metrics | unfinished, key=_natural_key)


def _natural_key(path: Path) -> list[Any]:
    """Sort multirun jobs 0, 1, 2, ..., 10 rather than 0, 1, 10, 2."""
    return [(0, int(part)) if part.isdigit() else (1, part) for part in path.parts]
