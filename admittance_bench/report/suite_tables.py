"""The per-task tables and the suite table (leaderboard) as Markdown, CSV and LaTeX.

Per task: the inner-loop table (PRBFNN vs RBFNN and the baselines), the outer-loop table (the
critic and the other learners against LQR) and, for tasks with metrics of their own, the task
table (one row per stack); rows are (config, controller), cells mean ± std over seeds.

The suite table has one row per controller and, per task and config, its headline metrics
(``tasks.HEADLINE``): the inner loop's RMS tracking error [rad], the outer loop's RMS force [N]
and its cost (57) relative to LQR's in the same run, and the task's own errors (normal force,
path, lost contact). Every column is an error or a cost, so lower is better everywhere; the
best mean of a column is bold. A controller that does not run on a task shows "—".
"""

from __future__ import annotations

import csv
import io
import math

from admittance_bench.report import sweep
from admittance_bench.report.aggregate import Group, Summary
from admittance_bench.report.comparison import format_value
from admittance_bench.report.tables import latex_escape, latex_tabular, latex_value
from admittance_bench.report.tasks import TaskRow, board_columns, columns, task_names

TITLES = {
    "inner": "Inner loop: PRBFNN vs RBFNN and the baselines",
    "outer": "Outer loop: the critic and the other learners against LQR",
    "task": "The task's own metrics, per stack (outer + inner)",
}
_FIRST = {"inner": ["prbfnn", "rbfnn"], "outer": [], "task": []}
_LAST = {"inner": [], "outer": ["lqr"], "task": []}


def _sorted(rows: list[TaskRow], loop: str) -> list[TaskRow]:
    """Per set of conditions (in order of appearance): the proposed controllers first, the
    reference last."""
    places = list(dict.fromkeys(sweep.label(r.conditions) for r in rows))
    return sorted(
        rows, key=lambda r: (places.index(sweep.label(r.conditions)), _rank(r.controller, loop))
    )


def loop_tables(rows: list[TaskRow]) -> list[tuple[str, str, list[TaskRow], list[str]]]:
    """``(task, loop, rows, columns)`` of every table, tasks in order of appearance."""
    out = []
    for task in task_names(rows):
        for loop in ("inner", "outer", "task"):
            chosen = _sorted([r for r in rows if r.task == task and r.loop == loop], loop)
            cols = columns(chosen, loop)
            if chosen and cols:
                out.append((task, loop, chosen, cols))
    return out


def row_keys(chosen: list[TaskRow]) -> tuple[list[str], bool]:
    """The leading columns of a table: the conditions its rows ran under, and whether a group
    column is needed too (two rows that the conditions and names do not tell apart)."""
    keys = list(dict.fromkeys(k for r in chosen for k in r.conditions))
    places = [(sweep.label(r.conditions), r.name) for r in chosen]
    return keys, len(set(places)) < len(places)


def _lead(r: TaskRow, keys: list[str], with_group: bool) -> list[str]:
    groups = [" ".join(g.id for g in r.groups)] if with_group else []
    return groups + [r.conditions.get(k, "—") for k in keys] + [r.name]


def _cell(s: Summary | None) -> str:
    return "—" if s is None else format_value(s)


def _md_table(header: list[str], body: list[list[str]]) -> list[str]:
    def line(cells: list[str]) -> str:
        return "| " + " | ".join(cells) + " |"

    return [line(header), line(["---"] * len(header)), *(line(r) for r in body)]


def _rank(controller: str, loop: str) -> int:
    controller = controller.split(" (", 1)[0]  # a view's label: "lqr (baseline)"
    if controller in _FIRST[loop]:
        return _FIRST[loop].index(controller)
    return len(_FIRST[loop]) + (1 if controller in _LAST[loop] else 0)


def _board(rows: list[TaskRow]) -> tuple[list[str], list[str], dict[tuple[str, str], Summary]]:
    """Controllers (rows, as printed), column titles and the cells ``(controller, title) ->
    Summary``."""
    board = [r for r in rows if r.loop == "board"]
    cols = board_columns(rows)
    loops = {r.controller: r.loop for r in rows if r.loop in ("inner", "outer")}

    def rank(r: TaskRow) -> tuple[int, int]:  # inner, then outer, then stacks; LQR last
        if "+" in r.controller:
            return (2, _rank(r.controller.split("+")[0], "outer"))
        loop = loops.get(r.controller, "outer")
        return (0 if loop == "inner" else 1, _rank(r.controller, loop))

    controllers = list(dict.fromkeys(r.name for r in sorted(board, key=rank)))
    cells = {}
    for task, where, metric, title in cols:
        for r in board:
            if r.task == task and sweep.label(r.conditions) == where and metric in r.metrics:
                cells[(r.name, title)] = r.metrics[metric]
    return controllers, [c[3] for c in cols], cells


def _best(controllers: list[str], title: str, cells: dict[tuple[str, str], Summary]) -> set[str]:
    means = {c: cells[(c, title)].mean for c in controllers if (c, title) in cells}
    finite = [m for m in means.values() if math.isfinite(m)]
    return {c for c, m in means.items() if finite and m == min(finite)}


def _ignores_seed(group: Group) -> str:
    if not group.ignores_seed():
        return ""
    return "; every metric is the same for each seed: this experiment does not use the seed"


def markdown(rows: list[TaskRow]) -> str:
    """The per-task tables and the suite table (Markdown sections, ``##`` level)."""
    if not rows:
        return ""
    out = ["## Tasks: the inner and outer loop of every task", ""]
    out.append("Mean ± sample std (ddof = 1) over the ok seeds of each group:")
    out.append("")
    pooled = {g.id: g for r in rows for g in r.groups}
    for group in sorted(pooled.values(), key=lambda g: int(g.id[1:]) if g.id[1:].isdigit() else 0):
        seeds = ", ".join(str(s) for s in group.seeds())
        out.append(f"- {group.id}: `{group.label}` (seeds {seeds}{_ignores_seed(group)})")
    current = None
    for task, loop, chosen, cols in loop_tables(rows):
        if task != current:
            out += ["", f"### {task}"]
            current = task
        keys, with_group = row_keys(chosen)
        body = [
            _lead(r, keys, with_group) + [_cell(r.metrics.get(c)) for c in cols] for r in chosen
        ]
        header = ["group"] * with_group + keys + ["controller", *cols]
        out += ["", f"{TITLES[loop]}:", "", *_md_table(header, body)]
    controllers, titles, cells = _board(rows)
    if controllers:
        out += ["", "## Suite table: tasks × controllers", ""]
        out.append(
            "Headline metrics per task, mean ± std over seeds; every column is an error or a cost "
            "(lower is better), the best mean of a column in bold, — where a controller does not "
            "run. `cost_as_run_vs_lqr` is the cost (57) as run (exploration included) over LQR's "
            "in the same run."
        )
        best = {t: _best(controllers, t, cells) for t in titles}
        body = []
        for c in controllers:
            line = [c]
            for t in titles:
                text = _cell(cells.get((c, t)))
                line.append(f"**{text}**" if c in best[t] else text)
            body.append(line)
        out += ["", *_md_table(["controller", *titles], body)]
    return "\n".join(out) + "\n"


def _csv_number(value: float) -> str:
    return "" if math.isnan(value) else repr(value)


def tasks_csv(rows: list[TaskRow]) -> str:
    """tasks.csv, long format: one line per (task, loop, config, controller, metric); the loop
    ``board`` holds the suite table's cells. ``group`` lists the groups a row pools (``config``
    is the first one's), ``conditions`` the swept keys it ran under (``env=slow``) and
    ``variant`` the controller's own (``outer.forgetting=0.9``)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(
        ["task", "loop", "group", "config", "controller", "metric", "n", "mean", "std", "seeds",
         "conditions", "variant"]
    )  # fmt: skip
    for r in rows:
        seeds = " ".join(str(s) for s in r.seeds)
        for metric, s in r.metrics.items():
            writer.writerow(
                [r.task, r.loop, " ".join(g.id for g in r.groups), r.config, r.controller,
                 metric, s.n, _csv_number(s.mean), _csv_number(s.std), seeds,
                 sweep.label(r.conditions), sweep.label(r.variant)]
            )  # fmt: skip
    return buf.getvalue()


def leaderboard_csv(rows: list[TaskRow]) -> str:
    """leaderboard.csv: the suite table as printed, one column per (task, config, metric), each
    cell ``mean`` with its ``std`` in the next column."""
    controllers, titles, cells = _board(rows)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["controller", *(f"{t} {part}" for t in titles for part in ("mean", "std"))])
    for c in controllers:
        line = [c]
        for t in titles:
            s = cells.get((c, t))
            line += ["", ""] if s is None else [_csv_number(s.mean), _csv_number(s.std)]
        writer.writerow(line)
    return buf.getvalue()


def latex(rows: list[TaskRow]) -> str:
    """The same tables as booktabs tabulars (appended to report.tex)."""
    out: list[str] = []
    for task, loop, chosen, cols in loop_tables(rows):
        out += ["", f"% {latex_escape(task)}: {latex_escape(TITLES[loop])}"]
        keys, with_group = row_keys(chosen)
        lead = ["group"] * with_group + keys + ["controller"]
        out += latex_tabular(
            [
                *(latex_escape(k) for k in lead),
                *(r"\texttt{" + latex_escape(c) + "}" for c in cols),
            ],
            [
                [latex_escape(x) for x in _lead(r, keys, with_group)]
                + [latex_value(r.metrics.get(c)) for c in cols]
                for r in chosen
            ],
            "l" * len(lead) + "r" * len(cols),
        )
    controllers, titles, cells = _board(rows)
    if controllers:
        out += ["", "% Suite table: tasks x controllers, lower is better, best mean in bold"]
        best = {t: _best(controllers, t, cells) for t in titles}
        body = []
        for c in controllers:
            line = [latex_escape(c)]
            for t in titles:
                text = latex_value(cells.get((c, t)))
                line.append(r"{\boldmath " + text + "}" if c in best[t] else text)
            body.append(line)
        header = ["controller", *(r"\texttt{" + latex_escape(t) + "}" for t in titles)]
        out += latex_tabular(header, body, "l" + "r" * len(titles))
    return "\n".join(out) + "\n"
