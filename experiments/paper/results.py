"""The results files of experiments/paper/README.md's generated tables, from run folders.

    admittance-bench recorder=off experiment.record_timings=false hydra.run.dir=RUN
    python experiments/paper/results.py RUN
    admittance-bench -m experiment=admittance env=constant,slow seed=0,1,2 recorder=off \
        experiment.record_timings=false hydra.sweep.dir=SWEEP
    python experiments/paper/results.py --envs SWEEP
    python -m admittance_bench.report.readme_tables

writes, from ``RUN/metrics.json`` (``experiment=paper``, either metrics layout), one long CSV per
table into experiments/paper/results/: ``sec4a.csv`` (Sec. IV-A), ``sec4b.csv`` (Sec. IV-B on
model (4)) and ``full_loop.csv`` (Fig. 1 in MuJoCo), one row per (quantity, controller) with
columns ``seed``, ``status``, ``quantity``, ``controller``, ``value``; each file starts with the
``# command:`` line of the run (from ``RUN/.hydra/overrides.yaml``). The quantities are the rows
of the printed tables, titled as printed, without the timing rows (``controller_us_per_step``:
machine-dependent) and the non-numeric ones (``model_replay``, stated in the README); the final
gain ι is two rows, ι_x and ι_d.

It also writes ``claims_sec4a.csv`` and ``claims_sec4b.csv``: the verdict of each of the paper's
claims on this run (``report.claims``: the number it rests on, the threshold, the verdict), as the
run prints them, for the README's ``layout=wide`` tables.

``--envs SWEEP`` writes ``sec4b_envs.csv`` from a multirun of ``experiment=admittance`` over
``env``: the Sec. IV-B rows of every run, its ``controller`` column ``critic, env=constant`` (the
controller and the run's environment), the command from the sweep's ``multirun.yaml``.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
from pathlib import Path
from typing import Any

from admittance_bench.report import comparison
from admittance_bench.report.claims import ADMITTANCE_CLAIMS, TRACKING_CLAIMS, Claim
from admittance_bench.report.readme_tables import COMMAND, run_command, sweep_command
from admittance_bench.report.runs import controller_view, find_run_folders
from admittance_bench.report.tasks import as_run_vs_lqr, display

OUT = Path(__file__).resolve().parent / "results"
TIMING = "controller_us_per_step"
NAMES = {"rbfnn": "RBFNN", "prbfnn": "PRBFNN", "critic": "critic", "lqr": "LQR"}


def _values(key: str, title: str, value: Any) -> list[tuple[str, float]]:
    """(quantity, number) rows of one metric: a list (the gain ι) is one row per entry."""
    if isinstance(value, list):
        entries = zip(("ι_x", "ι_d"), value, strict=True)
        return [(f"{title}: {name}", float(v)) for name, v in entries]
    if isinstance(value, bool) or not isinstance(value, int | float):
        return []
    return [(title, float(value))]


def _part(block: dict[str, Any], rows: list[tuple[str, str, str]], order: list[str]) -> list:
    """(quantity, controller, value) of a top-level loop block, its rows in printed order."""
    labels = [c for c in order if c in block] + [c for c in block if c not in order]
    ratios = as_run_vs_lqr(block)
    out = []
    for key, title, _ in rows:
        if key == TIMING:
            continue
        for label in labels:
            value = ratios.get(label) if key == "cost_as_run_vs_lqr" else block[label].get(key)
            out += [(q, NAMES.get(label, label), v) for q, v in _values(key, title, value)]
    return out


def _stacks(block: dict[str, Any]) -> list:
    """(quantity, stack, value) of a MuJoCo loop's block, the proposed stack first."""
    outer = {k: v for k, v in block["admittance"].items() if isinstance(v, dict)}
    inner = {k: v for k, v in block["tracking"].items() if isinstance(v, dict)}
    stacks = []
    for role in ("proposed", "baseline"):
        o = [k for k, v in outer.items() if v.get("role") == role]
        i = [k for k, v in inner.items() if v.get("role") == role]
        stacks += [(a, b) for a, b in zip(o, i, strict=False)]
    ratios = as_run_vs_lqr(outer)
    task = block.get("task") or {}
    out = []
    for loop, key, title in comparison._STACK_ROWS:
        if key == TIMING:
            continue
        for o, i in stacks:
            if loop == "task":
                value = task.get(f"{o}+{i}", {}).get(key)
            elif key == "cost_as_run_vs_lqr":
                value = ratios.get(o)
            else:
                value = (outer[o] if loop == "outer" else inner[i]).get(key)
            out += [(q, display(f"{o}+{i}"), v) for q, v in _values(key, title, value)]
    return out


def _csv(rows: list[tuple[Any, ...]]) -> str:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["seed", "status", "quantity", "controller", "value"])
    writer.writerows(rows)
    return buf.getvalue()


def write(name: str, command: str, rows: list[tuple[Any, ...]]) -> Path:
    """``results/NAME.csv``: the ``# command:`` line, then the rows."""
    OUT.mkdir(exist_ok=True)
    path = OUT / f"{name}.csv"
    path.write_text(f"{COMMAND} {command}\n{_csv(rows)}", encoding="utf-8")
    return path


def claims_csv(command: str, claims: tuple[Claim, ...], blocks: dict[str, Any]) -> str:
    """The verdict rows of the printed claims table, as a ``layout=wide`` results file."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["paper", "claim", "ours", "threshold", "verdict"])
    for row in comparison.claims_rows(claims, blocks):
        writer.writerow(row)
    return f"{COMMAND} {command}\n{buf.getvalue()}"


def _metrics(run: Path) -> dict[str, Any]:
    return controller_view(json.loads((run / "metrics.json").read_text(encoding="utf-8")))


def _sec4b(metrics: dict[str, Any]) -> list:
    return _part(metrics["admittance"], comparison._ADMITTANCE_ROWS, ["critic", "lqr"])


def paper_run(run: Path) -> None:
    metrics = _metrics(run)
    command = run_command(run)
    parts = {
        "sec4a": _part(metrics["tracking"], comparison._TRACKING_ROWS, ["rbfnn", "prbfnn"]),
        "sec4b": _sec4b(metrics),
        "full_loop": _stacks(metrics["full_stack"]),
    }
    for name, rows in parts.items():
        seeded = [(metrics["seed"], metrics["status"], q, c, repr(v)) for q, c, v in rows]
        print(f"{write(name, command, seeded)}: {len(rows)} rows, written by {command}")
    blocks = {"claims_sec4a": (TRACKING_CLAIMS, metrics["tracking"]),
              "claims_sec4b": (ADMITTANCE_CLAIMS, metrics["admittance"])}  # fmt: skip
    for name, (claims, block) in blocks.items():
        path = OUT / f"{name}.csv"
        path.write_text(claims_csv(command, claims, comparison.by_name(block)), encoding="utf-8")
        print(f"{path}: {len(claims)} claims, written by {command}")


def env_sweep(sweep: Path) -> None:
    rows = []
    for run in find_run_folders(sweep):
        metrics = _metrics(run)
        env = metrics["config"]["env"]["name"]
        for quantity, controller, value in _sec4b(metrics):
            column = f"{controller}, env={env}"
            rows.append((metrics["seed"], metrics["status"], quantity, column, repr(value)))
    command = sweep_command(sweep)
    print(f"{write('sec4b_envs', command, rows)}: {len(rows)} rows, written by {command}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("run", nargs="?", type=Path, help="a run folder of the default command")
    parser.add_argument("--envs", type=Path, help="a multirun folder of experiment=admittance")
    args = parser.parse_args()
    if args.run:
        paper_run(args.run)
    if args.envs:
        env_sweep(args.envs)


if __name__ == "__main__":
    main()
