"""Finding and reading run folders: metrics.json, .hydra/config.yaml, .hydra/overrides.yaml.

A run folder is any folder holding a ``metrics.json``; single runs and Hydra multirun folders
(``multirun/DATE/TIME/0/``, ``1/``, ...) are searched recursively. A folder with ``.hydra/`` but no
``metrics.json`` is a run that ended before writing its metrics: it is kept as status "missing".

``controller_view`` is how every reader sees the controller blocks, whichever layout a run folder
was written in (``admittance_bench.metrics.layout``): ``read_run`` applies it.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from admittance_bench.config.parts import CONTACT_STACKS
from admittance_bench.errors import AdmittanceBenchError
from admittance_bench.metrics.layout import ROLES

METRICS = "metrics.json"


class ReportInputError(AdmittanceBenchError):
    """A folder given to the report does not exist or holds no run: the message names it."""


@dataclass
class Run:
    """One run folder as the report sees it."""

    path: Path
    metrics: dict[str, Any]  # controller_view of metrics.json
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


# the experiments whose top-level loop blocks are the MuJoCo loop's (copies of their task's)
MUJOCO_LOOPS = CONTACT_STACKS
# in the MuJoCo loops, metrics keys renamed since: old -> new. The full loop's cost_ratio is its
# gains replayed on model (4), not on the loop's environment, which cost_ratio means elsewhere
RENAMED_IN_MUJOCO = {"cost_ratio": "model_replay_cost_ratio"}
# loop block -> the config keys of its (baseline, proposed) controllers
LOOPS = {"tracking": ("baseline_inner", "inner"), "admittance": ("baseline_outer", "outer")}


def controller_view(
    metrics: Mapping[str, Any], config: Mapping[str, Any] | None = None
) -> dict[str, Any]:
    """``metrics`` with every loop block keyed by controller label, whatever its layout.

    A loop block (``tracking``, ``admittance``, top level or inside a task block such as
    ``full_stack``, ``press3d``) becomes ``{label: block}``, each block carrying ``role``
    (``baseline``, ``proposed``, or None when a layout-1 run does not say) and ``controller``.
    The label is the controller's name, or ``name (role)`` where both stacks use one controller;
    a task's own block (``task``) is labelled ``<outer label>+<inner label>``.

    - Layout 2 (``metrics_version`` 2): blocks keyed by role, naming their controllers.
    - Layout 1 (no ``metrics_version``): blocks keyed by controller name. The roles come from the
      run's config (``metrics["config"]``, else ``config``: ``baseline_outer`` / ``outer``, ...);
      without a config they are None. Where both stacks used one controller, layout 1 kept the
      proposed stack's block only: it is read as the proposed one.

    In the MuJoCo loops (``full_stack``, ``press3d``, ``wipe``), a layout-1 ``cost_ratio`` (the
    gains replayed on model (4)) is read as ``model_replay_cost_ratio``, its name since.

    The view of a view is itself, so readers may apply it to what they are given.
    """
    recorded = metrics.get("config")
    cfg = recorded if isinstance(recorded, Mapping) else config
    out = dict(metrics)
    in_mujoco = metrics.get("experiment") in MUJOCO_LOOPS  # its top level copies the task's
    for name, block in metrics.items():
        if name in LOOPS:
            out[name] = _loop_view(name, block, cfg, in_mujoco)[0]
        elif isinstance(block, Mapping) and any(loop in block for loop in LOOPS):
            task = dict(block)
            labels: dict[str, dict[str, str]] = {}
            for loop in LOOPS:
                if loop in block:
                    task[loop], labels[loop] = _loop_view(loop, block[loop], cfg, True)
            if isinstance(block.get("task"), Mapping):
                task["task"] = _task_view(block["task"], labels, cfg)
            out[name] = task
    return out


def _by_role(block: Mapping[str, Any]) -> bool:
    """Layout 2: keyed by role, each block naming its controller(s)."""
    return bool(block) and all(
        k in ROLES and isinstance(v, Mapping) and ("controller" in v or "outer" in v)
        for k, v in block.items()
    )


def _label(name: str, role: str | None, names: list[str]) -> str:
    return f"{name} ({role})" if role is not None and names.count(name) > 1 else name


def _config_names(cfg: Mapping[str, Any] | None, keys: tuple[str, ...]) -> list[str | None]:
    out: list[str | None] = []
    for key in keys:
        node = (cfg or {}).get(key)
        out.append(str(node["name"]) if isinstance(node, Mapping) and "name" in node else None)
    return out


def _renamed(values: Mapping[str, Any], in_mujoco: bool) -> dict[str, Any]:
    """A controller's block with the keys renamed since (``RENAMED_IN_MUJOCO``)."""
    out = dict(values)
    if in_mujoco:
        for old, new in RENAMED_IN_MUJOCO.items():
            if old in out and new not in out:
                out[new] = out.pop(old)
    return out


def _loop_view(
    loop: str, block: Any, cfg: Mapping[str, Any] | None, in_mujoco: bool = False
) -> tuple[Any, dict[str, str]]:
    """(``{label: block}``, ``{role: label}``) of one loop block."""
    if not isinstance(block, Mapping):
        return block, {}
    block = {k: _renamed(v, in_mujoco) if isinstance(v, Mapping) else v for k, v in block.items()}
    if _by_role(block):
        names = [str(v["controller"]) for v in block.values()]
        view, labels = {}, {}
        for role, values in block.items():
            label = _label(str(values["controller"]), role, names)
            view[label] = {**values, "role": role, "controller": str(values["controller"])}
            labels[role] = label
        return view, labels
    baseline, proposed = _config_names(cfg, LOOPS[loop])
    view, labels = {}, {}
    for name, values in block.items():
        if not isinstance(values, Mapping):
            view[name] = values
            continue
        role = "proposed" if name == proposed else "baseline" if name == baseline else None
        role = values.get("role", role)  # a view already
        view[name] = {**values, "role": role, "controller": str(values.get("controller", name))}
        if role is not None:
            labels[role] = name
    return view, labels


def _task_view(
    block: Mapping[str, Any], labels: Mapping[str, Mapping[str, str]], cfg: Mapping[str, Any] | None
) -> dict[str, Any]:
    """``{"<outer label>+<inner label>": block}`` of a task's own block."""
    if _by_role(block):
        view = {}
        for role, values in block.items():
            outer = labels.get("admittance", {}).get(role, str(values["outer"]))
            inner = labels.get("tracking", {}).get(role, str(values["inner"]))
            view[f"{outer}+{inner}"] = {**values, "role": role}
        return view
    pairs = {
        "baseline": _config_names(cfg, ("baseline_outer", "baseline_inner")),
        "proposed": _config_names(cfg, ("outer", "inner")),
    }
    view = {}
    for name, values in block.items():
        if not isinstance(values, Mapping):
            view[name] = values
            continue
        outer, _, inner = name.partition("+")
        roles = [r for r in ("proposed", "baseline") if pairs[r] == [outer, inner]]
        role = values.get("role", roles[0] if roles else None)
        view[name] = {**values, "role": role, "outer": values.get("outer", outer),
                      "inner": values.get("inner", inner)}  # fmt: skip
    return view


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
    config = config if isinstance(config, dict) else None
    return Run(
        path=folder,
        metrics=controller_view(metrics, config),
        config=config,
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
