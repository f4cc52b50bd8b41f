"""A trained policy (outer=policy) has its rows in the report: the outer-loop table and the
suite table, with the numbers of its run (here a linear policy, no RL library needed)."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np

from admittance_bench.report.cli import write_report
from admittance_bench.report.runs import controller_view
from admittance_bench.rl.checkpoint import MlpPolicy, save
from admittance_bench.run.app import run
from admittance_bench.run.compose import compose_config


def test_a_policy_run_has_its_outer_and_suite_rows(tmp_path: Path) -> None:
    ckpt = tmp_path / "ckpt"
    ckpt.mkdir()
    meta = {"observe": "none", "history": 1, "action_scale": 4.0, "output": "tanh"}
    W = (np.array([[0.3, -0.2], [-0.1, 0.4]]), np.array([[-0.5, 0.6]]))
    save(ckpt, MlpPolicy(W, (np.zeros(2), np.zeros(1)), meta))
    folder = tmp_path / "runs" / "policy"
    cfg = compose_config(["experiment=admittance", "outer=policy", f"outer.checkpoint={ckpt}",
                          "recorder=off", "experiment.admittance.duration_s=4",
                          "experiment.admittance.eval_start_s=1"])  # fmt: skip
    run(cfg, folder)
    mine = controller_view(json.loads((folder / "metrics.json").read_text()))["admittance"]
    result = write_report([tmp_path / "runs"], tmp_path / "report", plots=False, progress=False)
    outer = {r.controller: r for r in result.rows if r.loop == "outer"}
    assert set(outer) == {"policy", "lqr"}
    for key in ("gain_rel_error_mean", "cost_ratio", "force_rms_N", "cost"):
        assert outer["policy"].metrics[key].mean == mine["policy"][key], key
    vs_lqr = mine["policy"]["cost"] / mine["lqr"]["cost"]
    assert outer["policy"].metrics["cost_as_run_vs_lqr"].mean == vs_lqr
    board = list(csv.DictReader(io.StringIO(
        (tmp_path / "report" / "leaderboard.csv").read_text())))  # fmt: skip
    row = next(r for r in board if r["controller"].startswith("policy"))
    cost = [v for k, v in row.items() if k.endswith("cost_as_run_vs_lqr mean")]
    assert cost and float(cost[0]) == vs_lqr
    report_md = (tmp_path / "report" / "report.md").read_text()
    assert "| policy |" in report_md
