"""The inner-loop, outer-loop and task tables of press3d / wipe runs, mean ± std over seeds.

    python experiments/press3d/tables.py [--tables inner,outer,task] DIR [DIR ...]

reads every ``metrics.json`` under the folders (single runs or multiruns of ``experiment=press3d``
or ``experiment=wipe``) and prints Markdown tables: per inner controller ``tracking.<inner>``,
per outer controller ``admittance.<outer>`` and per stack ``task.<outer>+<inner>``, each row the
mean ± sample std (ddof = 1, as ``admittance-bench-report``) over the seeds that hold it. Values
are keyed by seed: a controller and seed found in several runs count once (the last run in path
order). Where both stacks of a run use one controller, its rows are ``name (baseline)`` and
``name (proposed)`` (``controller_view``; a run folder written before the blocks were keyed by
role holds the proposed stack's block only).
"""

from __future__ import annotations

import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

from admittance_bench.report.runs import controller_view

INNER = ("max_abs_error_rad", "rms_error_rad", "approx_error_rms", "nodes_final")
OUTER = ("force_rms_N", "force_peak_abs_N", "cost", "gain_rel_error_mean")
TASK = ("normal_force_error_rms_N", "path_error_rms_m", "contact_loss_fraction",
        "force_peak_abs_N", "force_mean_N")  # fmt: skip


def _collect(dirs: list[str]) -> tuple[dict, list[str]]:
    """{task: {section: {name: {key: {seed: value}}}}} and the runs that were not ok."""
    out: dict = defaultdict(lambda: defaultdict(lambda: defaultdict(lambda: defaultdict(dict))))
    bad = []
    for d in dirs:
        for path in sorted(Path(d).rglob("metrics.json")):
            m = controller_view(json.loads(path.read_text()))
            task = m.get("experiment")
            if m.get("status") != "ok":
                bad.append(f"{path.parent}: {m.get('status')} ({m.get('reason')})")
                continue
            block = m.get(task, {})
            for section in ("tracking", "admittance", "task"):
                for name, values in block.get(section, {}).items():
                    for key, v in values.items():
                        if isinstance(v, int | float) and not isinstance(v, bool):
                            out[task][section][name][key][int(m["seed"])] = float(v)
    return out, bad


def _cell(values: dict[int, float]) -> str:
    if not values:
        return "—"
    a = np.array(list(values.values()))
    std = a.std(ddof=1) if a.size > 1 else float("nan")  # sample std, as the report
    return f"{a.mean():.4g} ± {std:.2g}"


def _table(rows: dict, keys: tuple[str, ...], title: str) -> str:
    lines = [f"| {title} | seeds | " + " | ".join(keys) + " |",
             "| --- | --- |" + " --- |" * len(keys)]  # fmt: skip
    for name, block in sorted(rows.items()):
        seeds = max((len(block[k]) for k in keys if k in block), default=0)
        lines.append(f"| {name} | {seeds} | " + " | ".join(_cell(block.get(k, {})) for k in keys)
                     + " |")  # fmt: skip
    return "\n".join(lines)


SECTIONS = {"inner": ("tracking", INNER), "outer": ("admittance", OUTER), "task": ("task", TASK)}


def main(args: list[str]) -> None:
    tables = list(SECTIONS)
    if args[:1] == ["--tables"]:
        tables, args = args[1].split(","), args[2:]
    data, bad = _collect(args)
    for task, sections in data.items():
        print(f"## {task}\n")
        for name in tables:
            section, keys = SECTIONS[name]
            print(_table(sections[section], keys, "stack" if name == "task" else name) + "\n")
    for line in bad:
        print(f"- not ok: {line}")


if __name__ == "__main__":
    main(sys.argv[1:])
