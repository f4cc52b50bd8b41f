"""The tasks in the run folders and their numbers: per task the inner-loop, outer-loop and task
rows, and the suite table (the leaderboard) across tasks × controllers, as mean ± std over seeds.
"""

# A task is a block of ``metrics.json`` that holds the loops' controller blocks:
#
# - ``tracking`` (Sec. IV-A, joint tracking in MuJoCo): the top-level ``tracking.<inner>`` of
#   ``experiment=tracking`` and ``paper``;
# - ``admittance`` (Sec. IV-B, the exact discrete environment): the top-level ``admittance.<outer>``
#   of ``experiment=admittance`` and ``paper``;
# - every top-level block with ``admittance.<outer>`` and ``tracking.<inner>`` blocks of its own
#   (``full_stack``, ``press3d``, ``wipe``): both loops in MuJoCo, two stacks (baseline outer +
#   baseline inner, then outer + inner) and the task's own metrics in ``task.<outer>+<inner>``.
#   An experiment that copies its task's blocks to the top level (``experiment=full_stack``) counts
#   them once. Which outer ran with which inner is read from the ``task.<outer>+<inner>`` names,
#   else from the run's config (``baseline_outer`` + ``baseline_inner``, ``outer`` + ``inner``).
#
# Derived per run, then averaged: ``cost_as_run_vs_lqr``, an outer controller's cost (57) of the
# episode as run (its exploration included) over the LQR's in the same run (1 for LQR itself;
# ``as_run_vs_lqr``).

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from admittance_bench.metrics.layout import ROLES
from admittance_bench.report import sweep
from admittance_bench.report.aggregate import (
    NOT_METRICS,
    Group,
    Summary,
    flatten_metrics,
    group_config,
)
from admittance_bench.report.aggregate import summarize as summarize_values
from admittance_bench.report.runs import controller_view

LOOPS = ("inner", "outer", "task")
SINGLE_LOOP = {"tracking": "inner", "admittance": "outer"}  # top-level blocks: (task, loop)
# columns of the per-task tables, in this order, where a row has them
INNER_COLUMNS = ("max_abs_error_rad", "rms_error_rad", "approx_error_mean", "approx_error_max_abs",
                 "nodes_final", "nodes_pruned", "controller_us_per_step")  # fmt: skip
OUTER_COLUMNS = ("gain_rel_error_mean", "gain_norm_rel_error_mean", "gain_rel_error_dare_mean",
                 "cost_ratio", "model_replay_cost_ratio", "force_rms_N", "force_peak_abs_N",
                 "force_final_abs_N", "cost", "cost_as_run_vs_lqr")  # fmt: skip
# the leaderboard's headline metrics per loop: every one an error or a cost, lower is better
HEADLINE = {
    "inner": ("rms_error_rad",),
    "outer": ("force_rms_N", "cost_as_run_vs_lqr"),
    "task": ("normal_force_error_rms_N", "path_error_rms_m", "contact_loss_fraction"),
}
NAMES = {"rbfnn": "RBFNN", "prbfnn": "PRBFNN", "lqr": "LQR", "critic": "critic",
         "pd": "PD + gravity", "computed_torque": "computed torque"}  # fmt: skip
REFERENCE = "lqr"  # the outer loop's reference


def display(controller: str) -> str:
    """``critic+prbfnn`` -> ``critic + PRBFNN``; single names through ``NAMES``."""
    return " + ".join(NAMES.get(part, part) for part in controller.split("+"))


def _controllers(block: Any) -> dict[str, dict[str, Any]]:
    """The controller blocks (dict values) of a loop block; anything else is not a controller."""
    if not isinstance(block, Mapping):
        return {}
    return {str(k): dict(v) for k, v in block.items() if isinstance(v, Mapping)}


def _name(config: Mapping[str, Any], key: str) -> str | None:
    node = config.get(key)
    return str(node["name"]) if isinstance(node, Mapping) and "name" in node else None


def _stacks(
    own: Mapping[str, Any],
    config: Any,
    outer: Mapping[str, Any] | None = None,
    inner: Mapping[str, Any] | None = None,
) -> list[tuple[str, str]]:
    """The (outer, inner) pairs that ran: named by the task's own ``outer+inner`` blocks, else by
    the blocks' roles (the view's ``role``), else by the config's ``baseline_outer`` +
    ``baseline_inner`` and ``outer`` + ``inner``."""
    pairs = [tuple(k.split("+", 1)) for k in own if "+" in k]
    if pairs:
        return [(o, i) for o, i in pairs]
    by_role: dict[str, dict[str, str]] = {}
    for loop, blocks in (("outer", outer or {}), ("inner", inner or {})):
        for label, block in blocks.items():
            if isinstance(block, Mapping) and block.get("role") is not None:
                by_role.setdefault(str(block["role"]), {})[loop] = label
    paired = [
        (by_role[r]["outer"], by_role[r]["inner"]) for r in ROLES if len(by_role.get(r, {})) == 2
    ]
    if paired:
        return paired
    if not isinstance(config, Mapping):
        return []
    out = []
    for o, i in (("baseline_outer", "baseline_inner"), ("outer", "inner")):
        outer_name, inner_name = _name(config, o), _name(config, i)
        if outer_name is not None and inner_name is not None:
            out.append((outer_name, inner_name))
    return out


def task_blocks(
    metrics: Mapping[str, Any], config: Mapping[str, Any] | None = None
) -> dict[str, dict[str, dict[str, dict[str, Any]]]]:
    """``{task: {loop: {controller: block}}}`` of one run's metrics (loops ``inner``, ``outer``,
    ``task``; a stack task also gets ``stack``: ``{"outer+inner": {"outer": o, "inner": i}}``).

    The stacks are those of the task's ``task.<outer>+<inner>`` blocks, else of the ``config``
    recorded in ``metrics``, else of ``config`` (the run folder's); without any a task has its
    inner and outer rows but no stack in the suite table (metrics.json sorts its keys, so their
    order does not say which ran together)."""
    out: dict[str, dict[str, dict[str, dict[str, Any]]]] = {}
    metrics = controller_view(metrics, config)
    recorded = metrics.get("config")
    for name, loop in SINGLE_LOOP.items():
        controllers = _controllers(metrics.get(name))
        if controllers:
            out[name] = {loop: controllers}
    for name, block in metrics.items():
        if name in NOT_METRICS or name in SINGLE_LOOP or name == "config":
            continue
        if not isinstance(block, Mapping):
            continue
        inner, outer = _controllers(block.get("tracking")), _controllers(block.get("admittance"))
        if not inner and not outer:
            continue
        own = _controllers(block.get("task"))
        stacks = {
            f"{o}+{i}": {"outer": o, "inner": i}
            for o, i in _stacks(
                own, recorded if isinstance(recorded, Mapping) else config, outer, inner
            )
            if o in outer and i in inner
        }
        tasks = {stack: own[stack] for stack in stacks if stack in own}
        out[str(name)] = {"inner": inner, "outer": outer, "task": tasks, "stack": stacks}
    experiment = metrics.get("experiment")
    if experiment in out and experiment not in SINGLE_LOOP:  # the top level is the task's copy
        for name in SINGLE_LOOP:
            out.pop(name, None)
    return out


def _numbers(block: Mapping[str, Any]) -> dict[str, float]:
    return {k: v for k, v in flatten_metrics(dict(block)).items() if "." not in k and "[" not in k}


def lqr_reference(outer: Mapping[str, Any]) -> str | None:
    """The label of the LQR block the others are compared with: the baseline's if it is LQR,
    else the one LQR block, else None."""
    lqr = [
        label for label, b in outer.items()
        if isinstance(b, Mapping) and b.get("controller", label) == REFERENCE
    ]  # fmt: skip
    baseline = [label for label in lqr if outer[label].get("role") == "baseline"]
    chosen = baseline or lqr
    return chosen[0] if chosen else None


def as_run_vs_lqr(outer: Mapping[str, Any]) -> dict[str, float]:
    """``cost_as_run_vs_lqr`` of every controller block: its cost (57) as run (exploration
    included) over the reference LQR's (``lqr_reference``) in the same run."""
    ref_label = lqr_reference(outer)
    ref = outer[ref_label].get("cost") if ref_label is not None else None
    if not isinstance(ref, int | float) or not math.isfinite(ref) or ref <= 0:
        return {}
    return {
        label: b["cost"] / ref
        for label, b in outer.items()
        if isinstance(b, Mapping) and isinstance(b.get("cost"), int | float)
    }


def _with_cost_vs_lqr(outer: dict[str, dict[str, Any]]) -> dict[str, dict[str, float]]:
    rows = {c: _numbers(b) for c, b in outer.items()}
    for label, ratio in as_run_vs_lqr(outer).items():
        rows[label]["cost_as_run_vs_lqr"] = ratio
    return rows


def run_rows(
    metrics: Mapping[str, Any], config: Mapping[str, Any] | None = None
) -> dict[tuple[str, str, str], dict[str, float]]:
    """One run's numbers: ``(task, loop, controller) -> {metric: value}``, where the loop is
    ``inner``, ``outer``, ``task`` or ``board`` (the leaderboard's headline metrics of a
    controller: a stack's from its inner, outer and task blocks)."""
    rows: dict[tuple[str, str, str], dict[str, float]] = {}
    for task, loops in task_blocks(metrics, config).items():
        numbers = {
            "inner": {c: _numbers(b) for c, b in loops.get("inner", {}).items()},
            "outer": _with_cost_vs_lqr(loops.get("outer", {})),
            "task": {c: _numbers(b) for c, b in loops.get("task", {}).items()},
        }
        for loop in LOOPS:
            for controller, values in numbers[loop].items():
                rows[(task, loop, controller)] = values
        stacks = loops.get("stack")
        if stacks is None:  # one loop: each controller is a row of the leaderboard
            for loop in LOOPS:
                for controller, values in numbers[loop].items():
                    rows[(task, "board", controller)] = _headline({loop: values})
            continue
        for stack, parts in stacks.items():
            rows[(task, "board", stack)] = _headline(
                {
                    "inner": numbers["inner"][parts["inner"]],
                    "outer": numbers["outer"][parts["outer"]],
                    "task": numbers["task"].get(stack, {}),
                }
            )
    return rows


_NODE = {("baseline", "outer"): "baseline_outer", ("proposed", "outer"): "outer",
         ("baseline", "inner"): "baseline_inner", ("proposed", "inner"): "inner"}  # fmt: skip


def run_nodes(
    metrics: Mapping[str, Any], config: Mapping[str, Any] | None = None
) -> dict[tuple[str, str, str], set[str]]:
    """The config nodes (``outer``, ``baseline_inner``, ...) of each row of :func:`run_rows`,
    from the blocks' roles; a row whose blocks say no role is absent."""
    out: dict[tuple[str, str, str], set[str]] = {}
    for task, loops in task_blocks(metrics, config).items():
        found: dict[tuple[str, str], set[str]] = {}
        for loop in ("inner", "outer"):
            for controller, block in loops.get(loop, {}).items():
                role = str(block.get("role"))
                if (role, loop) in _NODE:
                    found[(loop, controller)] = {_NODE[(role, loop)]}
        for key, nodes in found.items():
            out[(task, *key)] = nodes
            if "stack" not in loops:
                out[(task, "board", key[1])] = nodes
        for stack, parts in loops.get("stack", {}).items():
            nodes = found.get(("outer", parts["outer"]), set()) | found.get(
                ("inner", parts["inner"]), set()
            )
            if nodes:
                out[(task, "task", stack)] = out[(task, "board", stack)] = nodes
    return out


def _headline(by_loop: Mapping[str, Mapping[str, float]]) -> dict[str, float]:
    return {
        key: values[key]
        for loop, values in by_loop.items()
        for key in HEADLINE[loop]
        if key in values
    }


@dataclass
class TaskRow:
    """mean ± std over the ok seeds of one controller on one task, under one set of conditions.

    A row pools the groups that ran the same controller under the same conditions and wrote the
    same numbers for the seeds they share (the LQR reference of a sweep over learners: once)."""

    task: str
    loop: str  # inner, outer, task or board
    controller: str
    group: Group  # the first of ``groups``
    metrics: dict[str, Summary] = field(default_factory=dict)
    groups: list[Group] = field(default_factory=list)
    seeds: list[int | None] = field(default_factory=list)
    conditions: dict[str, str] = field(default_factory=dict)  # e.g. {"env": "slow"}
    variant: dict[str, str] = field(default_factory=dict)  # e.g. {"outer.forgetting": "0.9"}

    def __post_init__(self) -> None:
        if not self.groups:
            self.groups = [self.group]
        if not self.seeds:
            self.seeds = self.group.seeds()

    @property
    def name(self) -> str:
        """The controller as printed, with the config keys that tell its variants apart."""
        extra = sweep.label(self.variant)
        return f"{display(self.controller)} ({extra})" if extra else display(self.controller)

    @property
    def config(self) -> str:
        """The config of its (first) group beyond the experiment (``env=slow``), or the
        experiment's name; ``conditions`` and ``variant`` place the row in a sweep."""
        label = self.group.label
        rest = label[len(self.group.experiment) :].strip() if label.startswith(
            self.group.experiment
        ) else label  # fmt: skip
        return rest or self.group.experiment


_Seeds = dict[int | None, dict[str, float]]  # seed -> {metric: value} of one run


def _same(a: Mapping[str, float], b: Mapping[str, float]) -> bool:
    return a.keys() == b.keys() and all(
        a[k] == b[k] or (math.isnan(a[k]) and math.isnan(b[k])) for k in a
    )


def _consistent(entries: list[tuple[Group, _Seeds]]) -> bool:
    """Whether each entry after the first shares a seed with those before it, and every seed
    that several entries share has the same numbers in each."""
    seen: _Seeds = {}
    for i, (_, by_seed) in enumerate(entries):
        if i and not seen.keys() & by_seed.keys():
            return False
        for seed, numbers in by_seed.items():
            if seed in seen and (seed is None or not _same(seen[seed], numbers)):
                return False
            seen.setdefault(seed, numbers)
    return True


def task_rows(groups: list[Group]) -> list[TaskRow]:
    """Every (task, loop, controller) of the groups with ok runs, in order of appearance.

    Per task, the config keys that differ between its groups (``sweep.varying_keys``) place each
    row: the keys of the controller's own config nodes name its variant, the keys outside every
    controller's nodes (``env``, ``sensor``, ...) are its conditions. The rows of groups that
    agree on both are one row when their numbers agree seed by seed (a controller the sweep did
    not touch); otherwise one row per group, its variant also naming the other swept keys."""
    per_group: dict[tuple[str, str, str], list[tuple[Group, _Seeds]]] = {}
    nodes: dict[tuple[str, str, str, str], set[str]] = {}  # (group, task, loop, controller)
    for group in groups:
        for run in group.ok_runs:
            for key, numbers in run_rows(run.metrics, run.config).items():
                entries = per_group.setdefault(key, [])
                if not entries or entries[-1][0] is not group:
                    entries.append((group, {}))
                entries[-1][1][run.seed] = numbers
            for key, found in run_nodes(run.metrics, run.config).items():
                nodes.setdefault((group.id, *key), found)
    configs = {g.id: group_config(g) for g in groups}
    varying: dict[str, list[str]] = {}
    for task, _, _ in per_group:
        if task not in varying:
            ids = {g.id for (t, _, _), es in per_group.items() if t == task for g, _ in es}
            varying[task] = sweep.varying_keys([configs[g.id] for g in groups if g.id in ids])
    out: list[TaskRow] = []
    for (task, loop, controller), entries in per_group.items():
        known = {g.id: nodes.get((g.id, task, loop, controller)) for g, _ in entries}
        out += _placed(task, loop, controller, entries, configs, varying[task], known)
    return out


def _placed(
    task: str, loop: str, controller: str, entries: list[tuple[Group, _Seeds]],
    configs: Mapping[str, Mapping[str, str]], keys: list[str],
    known: Mapping[str, set[str] | None],
) -> list[TaskRow]:  # fmt: skip
    """The rows of one (task, loop, controller) over the groups that have it; ``known``: per
    group, the controller's config nodes by its blocks' roles (None: by its name)."""
    by_place: dict[str, list[tuple[Group, _Seeds, dict[str, str], dict[str, str]]]] = {}
    for group, by_seed in entries:
        config = configs[group.id]
        nodes = known.get(group.id) or sweep.controller_nodes(config, loop, controller)
        own = [k for k in keys if k.split(".", 1)[0] in nodes and k not in nodes]
        conditions = [k for k in keys if k.split(".", 1)[0] not in sweep.CONTROLLER_NODES]
        variant, where = sweep.describe(config, own), sweep.describe(config, conditions)
        place = sweep.label(where) + "|" + sweep.label(variant)
        by_place.setdefault(place, []).append((group, by_seed, where, variant))
    rows = []
    for members in by_place.values():
        pairs = [(g, s) for g, s, _, _ in members]
        if _consistent(pairs):
            parts = [members]
        else:  # the controller's numbers depend on another swept key: one row per group
            parts = [[m] for m in members]
        for part in parts:
            merged: _Seeds = {}
            for _, by_seed, _, _ in part:
                for seed, numbers in by_seed.items():
                    merged.setdefault(seed, numbers)
            group, _, where, variant = part[0]
            if len(parts) > 1:
                config = configs[group.id]
                others = [k for k in keys if k not in where and k not in variant]
                variant = {**variant, **sweep.describe(config, others)}
            values: dict[str, list[float]] = {}
            for numbers in merged.values():
                for metric, value in numbers.items():
                    values.setdefault(metric, []).append(value)
            rows.append(
                TaskRow(
                    task,
                    loop,
                    controller,
                    group,
                    {m: summarize_values(v) for m, v in values.items()},
                    groups=[g for g, _, _, _ in part],
                    seeds=list(merged),
                    conditions=where,
                    variant=variant,
                )  # fmt: skip
            )
    return rows


def columns(rows: list[TaskRow], loop: str) -> list[str]:
    """The metrics a table of ``loop`` shows: the preferred ones first, where a row has them."""
    present: dict[str, None] = {}
    for row in rows:
        present.update(dict.fromkeys(row.metrics))
    preferred = {"inner": INNER_COLUMNS, "outer": OUTER_COLUMNS}.get(loop)
    if preferred is None:  # the task's own metrics: all of them
        return list(present)
    return [c for c in preferred if c in present]


def task_names(rows: list[TaskRow]) -> list[str]:
    return list(dict.fromkeys(r.task for r in rows))


def board_columns(rows: list[TaskRow]) -> list[tuple[str, str, str, str]]:
    """The leaderboard's columns ``(task, conditions, metric, title)``: per task and set of
    conditions (``env=slow``), its headline metrics; the title names the task, and the
    conditions where the task ran under several."""
    instances: dict[str, list[str]] = {}
    keys: dict[tuple[str, str], set[str]] = {}
    for r in rows:
        if r.loop != "board":
            continue
        where = sweep.label(r.conditions)
        conditions = instances.setdefault(r.task, [])
        if where not in conditions:
            conditions.append(where)
        keys.setdefault((r.task, where), set()).update(r.metrics)
    out = []
    for task, conditions in instances.items():
        for where in conditions:
            title = f"{task} ({where})" if where else task
            ordered = [m for m in _headline_order() if m in keys[(task, where)]]
            out += [(task, where, m, f"{title}: {m}") for m in ordered]
    return out


def _headline_order() -> list[str]:
    return [m for loop in LOOPS for m in HEADLINE[loop]]
