"""The report's tables: Markdown (report.md), CSV (report.csv, failed_runs.csv), LaTeX (report.tex).

Wide tables have one row per metric and one column per group (``G1``, ``G2``, ...; the groups
table names them), at most ``COLUMNS_PER_TABLE`` groups per table, one section per experiment.
"""

from __future__ import annotations

import csv
import io
import math
import re
from collections.abc import Iterable
from typing import Any

from admittance_bench.report import sweep
from admittance_bench.report.aggregate import Group, Summary, group_config
from admittance_bench.report.comparison import comparison_tables, format_value

COLUMNS_PER_TABLE = 4


def _chunks(groups: list[Group]) -> Iterable[list[Group]]:
    for i in range(0, len(groups), COLUMNS_PER_TABLE):
        yield groups[i : i + COLUMNS_PER_TABLE]


def _by_experiment(groups: list[Group]) -> dict[str, list[Group]]:
    sections: dict[str, list[Group]] = {}
    for g in groups:
        if g.ok_runs:
            sections.setdefault(g.experiment, []).append(g)
    return sections


def _metric_names(groups: list[Group], summaries: dict[str, dict[str, Summary]]) -> list[str]:
    names: dict[str, None] = {}
    for g in groups:
        names.update(dict.fromkeys(summaries[g.id]))
    return list(names)


def _seeds_text(group: Group) -> str:
    seeds = ", ".join("?" if s is None else str(s) for s in group.seeds()) or "—"
    return seeds + (" (the seed changes no metric)" if group.ignores_seed() else "")


def unflatten(summaries: dict[str, Summary]) -> dict[str, Any]:
    """Dotted names back to a nested dict (``a.b[1]`` -> ``{"a": {"b": [.., x]}}``)."""
    nested: dict[str, Any] = {}
    for name, value in summaries.items():
        *parents, leaf = name.split(".")
        node = nested
        for part in parents:
            node = node.setdefault(part, {})
        match = re.fullmatch(r"(.*)\[(\d+)\]", leaf)
        if match:
            items = node.setdefault(match[1], [])
            items.extend([None] * (int(match[2]) + 1 - len(items)))
            items[int(match[2])] = value
        else:
            node[leaf] = value
    return nested


def markdown(groups: list[Group], sources: list[str], tasks: str = "") -> str:
    """report.md: groups, the ``tasks`` sections (per-task tables and the suite table), mean ± std
    of every metric per experiment, failed runs, and the paper comparison."""
    summaries = {g.id: g.summaries() for g in groups}
    n_runs = sum(len(g.runs) for g in groups)
    n_failed = sum(len(g.failed_runs) for g in groups)
    out = [
        "# admittance-bench report",
        "",
        f"{n_runs} runs from {', '.join(sources)}: {n_runs - n_failed} ok in "
        f"{sum(1 for g in groups if g.ok_runs)} groups, {n_failed} not ok (listed apart, not "
        "averaged). Values are mean ± sample std (ddof = 1) over the seeds of a group.",
        "",
        "## Groups (same config except the seed)",
        "",
        "| group | config | ok runs | seeds | not ok |",
        "| --- | --- | --- | --- | --- |",
    ]
    out += [
        f"| {g.id} | `{g.label}` | {len(g.ok_runs)} | {_seeds_text(g)} | {len(g.failed_runs)} |"
        for g in groups
    ]
    if tasks:
        out += ["", tasks.rstrip()]
    for experiment, section in _by_experiment(groups).items():
        out += ["", f"## {experiment}: every metric"]
        for chunk in _chunks(section):
            names = _metric_names(chunk, summaries)
            out += [
                "",
                "| metric | " + " | ".join(g.id for g in chunk) + " |",
                "| --- |" + " --- |" * len(chunk),
            ]
            out += [
                "| "
                + name
                + " | "
                + " | ".join(
                    format_value(summaries[g.id].get(name)) if name in summaries[g.id] else "—"
                    for g in chunk
                )
                + " |"
                for name in names
            ]
    out += ["", "## Failed runs (status not ok)", ""]
    failed = [(g, r) for g in groups for r in g.failed_runs]
    if failed:
        out += [
            "| run folder | group | seed | status | reason |",
            "| --- | --- | --- | --- | --- |",
        ]
        out += [
            f"| {r.path} | {g.id} | {r.seed} | {r.status} | {r.reason.replace('|', '/')} |"
            for g, r in failed
        ]
    else:
        out.append("None.")
    out += ["", "## Beside the paper (group means)"]
    configs = {g.id: group_config(g) for g in groups}
    swept = sweep.varying_keys(list(configs.values()))
    for g in groups:
        nested = unflatten(summaries[g.id])
        label = sweep.label(sweep.describe(configs[g.id], [k for k in swept if k != "experiment"]))
        if g.ok_runs and ("tracking" in nested or "admittance" in nested):
            nested |= {"experiment": g.experiment, "seed": _seeds_text(g), "status": "ok"}
            out += [
                "",
                f"### {g.id}: `{g.label}`",
                "",
                comparison_tables(
                    nested, heading_level=4, config=g.ok_runs[0].config, run_label=label
                ).rstrip(),
            ]
    return "\n".join(out) + "\n"


def _number(value: float) -> str:
    return "" if math.isnan(value) else repr(value)


def csv_table(groups: list[Group]) -> str:
    """report.csv, long format: one row per (group, metric) of the ok runs."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["group", "config", "experiment", "metric", "n", "mean", "std", "seeds"])
    for g in groups:
        for name, s in g.summaries().items():
            writer.writerow(
                [
                    g.id,
                    g.label,
                    g.experiment,
                    name,
                    s.n,
                    _number(s.mean),
                    _number(s.std),
                    " ".join(str(x) for x in g.seeds()),
                ]
            )
    return buf.getvalue()


def failed_csv(groups: list[Group]) -> str:
    """failed_runs.csv: every run whose status is not ok, with its reason."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["run_dir", "group", "config", "experiment", "seed", "status", "reason"])
    for g in groups:
        for r in g.failed_runs:
            writer.writerow(
                [
                    str(r.path),
                    g.id,
                    g.label,
                    r.experiment,
                    "" if r.seed is None else r.seed,
                    r.status,
                    r.reason,
                ]
            )
    return buf.getvalue()


_LATEX_SPECIAL = {
    "\\": r"\textbackslash{}",
    "&": r"\&",
    "%": r"\%",
    "$": r"\$",
    "#": r"\#",
    "_": r"\_",
    "{": r"\{",
    "}": r"\}",
    "~": r"\textasciitilde{}",
    "^": r"\textasciicircum{}",
}


def latex_escape(text: str) -> str:
    return "".join(_LATEX_SPECIAL.get(ch, ch) for ch in text)


def _latex_number(text: str) -> str:
    """``1.2e-05`` -> ``1.2\\times 10^{-5}`` (math mode)."""
    match = re.fullmatch(r"(-?[0-9.]+)e([+-])0*([0-9]+)", text)
    if not match:
        return text
    exponent = ("-" if match[2] == "-" else "") + match[3]
    return f"{match[1]}\\times 10^{{{exponent}}}"


def latex_value(s: Summary | None) -> str:
    if s is None:
        return "--"
    mean = _latex_number(format_value(s.mean))
    if math.isnan(s.std):
        return f"${mean}$"
    if s.same_every_seed:
        return f"${mean}$ (same for every seed)"
    return f"${mean} \\pm {_latex_number(f'{s.std:.2g}')}$"


def latex_tabular(header: list[str], rows: list[list[str]], align: str) -> list[str]:
    return [
        f"\\begin{{tabular}}{{{align}}}",
        r"\toprule",
        " & ".join(header) + r" \\",
        r"\midrule",
        *(" & ".join(r) + r" \\" for r in rows),
        r"\bottomrule",
        r"\end{tabular}",
    ]


def latex(groups: list[Group]) -> str:
    """report.tex: booktabs tabulars (groups, one per experiment chunk, failed runs)."""
    summaries = {g.id: g.summaries() for g in groups}
    out = [
        "% admittance-bench report; needs \\usepackage{booktabs}",
        "",
        "% Groups (same config except the seed)",
    ]
    out += latex_tabular(
        ["group", "config", "ok runs", "seeds", "not ok"],
        [
            [
                g.id,
                r"\texttt{" + latex_escape(g.label) + "}",
                str(len(g.ok_runs)),
                latex_escape(_seeds_text(g)),
                str(len(g.failed_runs)),
            ]
            for g in groups
        ],
        "llrlr",
    )
    for experiment, section in _by_experiment(groups).items():
        for chunk in _chunks(section):
            names = _metric_names(chunk, summaries)
            out += ["", f"% {latex_escape(experiment)}: mean $\\pm$ sample std over seeds"]
            out += latex_tabular(
                ["metric", *(g.id for g in chunk)],
                [
                    [
                        r"\texttt{" + latex_escape(n) + "}",
                        *(latex_value(summaries[g.id].get(n)) for g in chunk),
                    ]
                    for n in names
                ],
                "l" + "r" * len(chunk),
            )
    failed = [(g, r) for g in groups for r in g.failed_runs]
    out += ["", "% Failed runs (status not ok), not averaged"]
    out += latex_tabular(
        ["run folder", "group", "seed", "status", "reason"],
        [
            [
                r"\texttt{" + latex_escape(str(r.path)) + "}",
                g.id,
                str(r.seed),
                latex_escape(r.status),
                latex_escape(r.reason),
            ]
            for g, r in failed
        ],
        "llrll",
    )
    return "\n".join(out) + "\n"
