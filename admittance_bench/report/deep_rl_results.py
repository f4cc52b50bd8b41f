"""The deep RL table's results file: SAC and PPO beside the online learners and LQR.

    python -m admittance_bench.report.deep_rl_results TARGET.csv \\
        --train SWEEP [SWEEP ...] --rate-map RUN [--full-stack RUN] [--short CSV] [--curves DIR]

writes a long-format CSV (``learner, seed, status, quantity, value``) that a README table marker
``rows=learner cols=quantity value=value`` (``report.readme_tables``) turns into one row per
learner and one column per quantity, each cell the mean ± std over the seeds:

- ``--train``: the ``experiment=train_rl`` runs under each sweep folder, one learner per
  (``rl.algo``, ``rl.observe``, ``env.rate``): ``gain error vs (27) [%]`` (the policy's Jacobian,
  ``train_rl.gain_rel_error_mean``), ``greedy cost ratio`` (``train_rl.cost_ratio``, the mean over
  the held-out seeds), ``samples used`` (env steps) and ``training wall time [s]``;
- ``--rate-map``: the ``experiment=rate_map`` run's rows (the online learners, which learn within
  the one episode they are scored on): gain error, cost ratio and samples used;
- ``--full-stack``: an ``experiment=full_stack`` run with ``outer=policy``: the policy's gain
  error against (27) in the full loop and ``full-loop cost (57) / LQR's`` (its cost as run over
  the LQR stack's in the same run).

``--short CSV`` writes the same rows with the cost ratios and the samples only (the top
README's version). ``--curves DIR`` writes the learning curves of the train_rl runs, one figure
per (algo, rate): ``DIR/{algo}_rate{rate}.png``, the greedy cost ratio (mean over the held-out
seeds) against the environment steps, one line per training seed and observation.

LQR (27) is the reference, by definition: gain error 0, cost ratio 1, no samples (it reads the
model). Each source's command is recorded as a ``# command:`` line.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import sys
from pathlib import Path
from typing import Any

from admittance_bench.errors import AdmittanceBenchError
from admittance_bench.report import readme_tables as rt
from admittance_bench.report.learning_curve import cost_ratio_axes
from admittance_bench.report.runs import controller_view, find_run_folders

PROG = "python -m admittance_bench.report.deep_rl_results"
COLUMNS = ("learner", "seed", "status", "quantity", "value")
GAIN, RATIO, SAMPLES, WALL = (
    "gain error vs (27) [%]", "greedy cost ratio", "samples used", "training wall time [s]",
)  # fmt: skip
FULL_LOOP = "full-loop cost (57) / LQR's"
SHORT = (RATIO, SAMPLES, FULL_LOOP)  # the short version's quantities


def _metrics(run: Path) -> dict[str, Any]:
    try:
        data = json.loads((run / "metrics.json").read_text("utf-8"))
    except (OSError, ValueError):
        return {"status": "missing"}
    return data if isinstance(data, dict) else {"status": "missing"}


def _rate(value: Any) -> str:
    return f"{float(value):g}"


def train_rows(sweep: Path) -> list[dict[str, Any]]:
    """The rows of the train_rl runs under ``sweep``, grouped by (algo, observe, rate)."""
    runs = []
    for run in find_run_folders(sweep):
        m = _metrics(run)
        cfg = m.get("config", {})
        if "rl" not in cfg:
            continue
        runs.append((str(cfg["rl"]["algo"]), str(cfg["rl"]["observe"]),
                     _rate(cfg["env"]["rate"]), m))  # fmt: skip
    out = []
    for algo, observe, rate, m in runs:
        n = sum(1 for a, o, r, _ in runs if (a, o, r) == (algo, observe, rate))
        name = f"{algo} ({n} seeds), observe={observe}, env.rate={rate}"
        row = {"learner": name, "seed": m.get("seed", ""), "status": m.get("status", "")}
        b = m.get("train_rl", {})
        if m.get("status") != "ok" or not b:
            out.append({**row, "status": m.get("status", "missing"), "quantity": GAIN,
                        "value": ""})  # fmt: skip
            continue
        for quantity, value in (
            (GAIN, 100.0 * b["gain_rel_error_mean"]), (RATIO, b["cost_ratio"]),
            (SAMPLES, b["samples_used"]), (WALL, b["train_time_s"]),
        ):  # fmt: skip
            if value is not None:
                out.append({**row, "quantity": quantity, "value": value})
    return out


def rate_map_rows(run: Path) -> list[dict[str, Any]]:
    """The rows of a rate map run's ``rate_map.csv`` (its learners, at its rates)."""
    try:
        text = (run / "rate_map.csv").read_text("utf-8")
    except OSError as err:
        raise rt.ResultsError(f"{run}: no rate_map.csv ({err.strerror})") from None
    rows = list(csv.DictReader(io.StringIO(text)))
    out = []
    for r in rows:
        n = sum(1 for q in rows if (q["learner"], q["rate"]) == (r["learner"], r["rate"]))
        name = f"{r['learner']} ({n} seeds), observe=none, env.rate={_rate(r['rate'])}"
        base = {"learner": name, "seed": r["seed"], "status": "ok"}
        out.append({**base, "quantity": GAIN, "value": 100.0 * float(r["gain_rel_error_mean"])})
        out.append({**base, "quantity": RATIO, "value": float(r["cost_ratio"])})
        if r.get("samples_used", "") != "":
            out.append({**base, "quantity": SAMPLES, "value": int(r["samples_used"])})
    return out


def full_stack_rows(run: Path) -> list[dict[str, Any]]:
    """The policy's row of an ``experiment=full_stack outer=policy`` run."""
    m = _metrics(run)
    if m.get("status") != "ok":
        raise rt.ResultsError(f"{run}: status {m.get('status')!r}, not ok")
    block = controller_view(m).get("full_stack", {}).get("admittance", {})
    pol, lqr = block.get("policy"), block.get("lqr")
    if not isinstance(pol, dict) or not isinstance(lqr, dict):
        raise rt.ResultsError(f"{run}: no outer=policy and lqr rows in its full_stack block")
    d = pol.get("diagnostics", {})
    name = (f"{d.get('algo')} seed {d.get('seed')} (observe={d.get('observe')}, env.rate="
            f"{_rate(d.get('rate'))}), full loop (MuJoCo)")  # fmt: skip
    base = {"learner": name, "seed": m.get("seed", ""), "status": "ok"}
    return [
        {**base, "quantity": GAIN, "value": 100.0 * pol["gain_rel_error_mean"]},
        {**base, "quantity": SAMPLES, "value": d.get("total_steps")},
        {**base, "quantity": FULL_LOOP, "value": pol["cost"] / lqr["cost"]},
    ]


def lqr_rows() -> list[dict[str, Any]]:
    base = {"learner": "LQR (27), the reference", "seed": "", "status": "ok"}
    return [{**base, "quantity": q, "value": v} for q, v in ((GAIN, 0), (RATIO, 1), (SAMPLES, 0))]


def _order(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Rate 1 before 0.1, deep RL before the online learners, the full loop last."""

    def key(r: dict[str, Any]) -> tuple[int, float, int]:
        name = str(r["learner"])
        if name.startswith("LQR"):
            return (0, 0.0, 0)
        if "full loop" in name:
            return (2, 0.0, 0)
        rate = float(name.rsplit("env.rate=", 1)[1])
        return (1, -rate, 0 if name.startswith(("sac", "ppo")) else 1)

    return sorted(rows, key=key)  # stable: the order within a learner is kept


def write(
    target: Path, train: list[Path], rate_map: Path, full_stack: Path | None,
    short: Path | None = None,
) -> None:  # fmt: skip
    """``target`` from the sources; with ``short`` also the short version there (the greedy
    cost ratios and the samples used only)."""
    rows = lqr_rows() + [r for s in train for r in train_rows(s)] + rate_map_rows(rate_map)
    commands = [rt.sweep_command(s) for s in train] + [rt.run_command(rate_map)]
    if full_stack is not None:
        rows += full_stack_rows(full_stack)
        commands.append(rt.run_command(full_stack))
    head = "".join(f"{rt.COMMAND} {c}\n" for c in commands)
    outputs = [(target, _order(rows))]
    if short is not None:
        outputs.append((short, [r for r in _order(rows) if r["quantity"] in SHORT]))
    for path, chosen in outputs:
        buf = io.StringIO()
        writer = csv.DictWriter(buf, COLUMNS, lineterminator="\n")
        writer.writeheader()
        writer.writerows(chosen)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(head + buf.getvalue(), encoding="utf-8")


def plot_curves(sweeps: list[Path], out_dir: Path) -> list[Path]:
    """One learning-curve figure per (algo, rate) of the train_rl runs under ``sweeps``."""
    import numpy as np

    from admittance_bench.report._plotting import plt

    curves: dict[tuple[str, str], list[tuple[str, int, list[int], list[float]]]] = {}
    for sweep in sweeps:
        for run in find_run_folders(sweep):
            m = _metrics(run)
            if m.get("status") != "ok" or "train_rl" not in m:
                continue
            b, rate = m["train_rl"], _rate(m["config"]["env"]["rate"])
            steps = sorted({int(r["step"]) for r in b["curve"]})
            mean = [float(np.mean([r["cost_ratio"] for r in b["curve"] if r["step"] == s]))
                    for s in steps]  # fmt: skip
            curves.setdefault((b["algo"], rate), []).append(
                (b["observe"], int(m["seed"]), steps, mean)
            )
    written = []
    out_dir.mkdir(parents=True, exist_ok=True)
    for (algo, rate), lines in sorted(curves.items()):
        fig, ax = plt.subplots(figsize=(6.0, 4.0))
        colours = {"none": "C0", "phase": "C1", "transitions": "C2"}
        shown: set[str] = set()
        for observe, _seed, steps, mean in sorted(lines):
            label = None if observe in shown else f"observe={observe} (each line a seed)"
            shown.add(observe)
            ax.plot(steps, mean, marker="o", ms=3, color=colours.get(observe, "C3"), lw=1.0,
                    label=label)  # fmt: skip
        cost_ratio_axes(ax, f"{algo}, env.rate={rate} (mean over the held-out seeds)")
        fig.tight_layout()
        path = out_dir / f"{algo}_rate{rate}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n")[0])
    parser.add_argument("target", help="the CSV to write")
    parser.add_argument("--train", nargs="+", required=True, metavar="SWEEP")
    parser.add_argument("--rate-map", required=True, metavar="RUN")
    parser.add_argument("--full-stack", metavar="RUN")
    parser.add_argument("--short", metavar="CSV", help="also the short version (ratio, samples)")
    parser.add_argument("--curves", metavar="DIR", help="write the learning curves' figures")
    args = parser.parse_args(argv)
    try:
        full = Path(args.full_stack) if args.full_stack else None
        short = Path(args.short) if args.short else None
        write(Path(args.target), [Path(s) for s in args.train], Path(args.rate_map), full, short)
        if args.curves:
            for path in plot_curves([Path(s) for s in args.train], Path(args.curves)):
                print(f"{path}: written")
    except AdmittanceBenchError as err:
        print(f"{PROG}: error: {err}", file=sys.stderr)
        return 2
    print(f"{args.target}: written")
    return 0


if __name__ == "__main__":
    sys.exit(main())
