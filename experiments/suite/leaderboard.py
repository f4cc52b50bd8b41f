"""The suite table of ``admittance-bench-report`` in long form: one row per task, config and stack.

    admittance-bench-report --no-plots --out REPORT DIR [DIR ...]
    python experiments/suite/leaderboard.py REPORT/tasks.csv

The report's suite table has a column block per task and group (a group: the runs that differ
only in the seed), so a sweep over controllers spreads one environment over many blocks. This
prints the same cells (the report's rows of loop ``board``, mean ± sample std over seeds) as one
Markdown row per (task, config, stack), the config being the group's overrides without the
controllers and ``recorder``.

A stack found in several groups is read from the group where it is the run's second stack
(``outer`` + ``inner``). Run folders of metrics layout 2 keep one block per stack, so where both
stacks use one controller the report labels them by role (``lqr (baseline)+rbfnn``,
``lqr (proposed)+prbfnn``) and each stack has its own cells; they are printed under the stack's
name without the role (both roles are kept where the two stacks are the same controllers).
Layout 1 (before ``metrics_version`` 2) held one block per controller name, the proposed
stack's, so a stack that ran only as the baseline (``baseline_outer`` + ``baseline_inner``) and
shares a controller name with the second stack has that loop's cells from the second stack:
they are printed as "—" (the baseline's own values are not in such a ``metrics.json``).
"""

from __future__ import annotations

import csv
import math
import re
import sys
from collections import defaultdict

COLUMNS = {
    "rms_error_rad": "inner",
    "force_rms_N": "outer",
    "cost_as_run_vs_lqr": "outer",
    "normal_force_error_rms_N": "task",
    "path_error_rms_m": "task",
    "contact_loss_fraction": "task",
}
# the controllers of a run whose overrides do not name them (configs/config.yaml)
DEFAULTS = {"outer": "critic", "inner": "prbfnn",
            "outer@baseline_outer": "lqr", "inner@baseline_inner": "rbfnn"}  # fmt: skip
DROPPED = (*DEFAULTS, "recorder")
# the role a layout-2 label carries where both stacks use one controller: "lqr (baseline)"
ROLE = re.compile(r" \((baseline|proposed)\)")


def _parse(label: str) -> tuple[str, dict[str, str]]:
    """(config without controllers and recorder, {controller key: name})."""
    kept, names = [], dict(DEFAULTS)
    for item in label.split():
        key, _, value = item.partition("=")
        if key in DEFAULTS:
            names[key] = value
        elif key not in DROPPED:
            kept.append(item)
    return " ".join(kept), names


def _cell(mean: float, std: float) -> str:
    return f"{mean:.4g} ± {std:.2g}" if not math.isnan(std) else f"{mean:.4g}"


def main(path: str) -> None:
    # (task, config, stack) -> [(is_second_stack, shared_loops, group, {metric: cell})]
    found: dict[tuple[str, str, str], dict[str, dict]] = defaultdict(dict)
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            if row["loop"] != "board":
                continue
            config, names = _parse(row["config"])
            stack = row["controller"]
            roles = ROLE.findall(stack)
            if roles:  # layout 2, one controller in both stacks: each stack has its own block
                stack = stack if len(roles) == 2 else ROLE.sub("", stack)
            second = "proposed" in roles or stack == f"{names['outer']}+{names['inner']}"
            shared = set()
            if not second and not roles:
                if names["outer"] == names["outer@baseline_outer"]:
                    shared.add("outer")
                if names["inner"] == names["inner@baseline_inner"]:
                    shared.add("inner")
            entry = found[(row["task"], config, stack)].setdefault(
                row["group"], {"second": second, "shared": shared, "cells": {}}
            )
            std = float(row["std"]) if row["std"] else math.nan  # one seed: no sample std
            entry["cells"][row["metric"]] = _cell(float(row["mean"]), std)
    print("| task | config | stack | " + " | ".join(COLUMNS) + " |")
    print("| --- | --- | --- |" + " --- |" * len(COLUMNS))
    for (task, config, stack), groups in found.items():
        entries = list(groups.values())
        entry = next((e for e in entries if e["second"]), entries[0])
        cells = [
            "—" if COLUMNS[m] in entry["shared"] else entry["cells"].get(m, "—") for m in COLUMNS
        ]
        print(f"| {task} | {config} | {stack} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main(sys.argv[1])
