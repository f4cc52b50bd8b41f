"""admittance-bench-report's per-task tables and suite table: on synthetic run folders (the numbers
written are the ground truth) and on real short runs (their metrics.json)."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from admittance_bench.report.cli import main
from admittance_bench.report.runs import controller_view
from admittance_bench.report.tasks import task_blocks

SEEDS = (0, 1, 2)
# what ran together in full_stack: the config says it (metrics.json sorts its keys)
STACKS = {"baseline_outer": {"name": "lqr"}, "baseline_inner": {"name": "rbfnn"},
          "outer": {"name": "critic"}, "inner": {"name": "prbfnn"}}  # fmt: skip


def _inner(base: float, seed: int) -> dict:
    return {"max_abs_error_rad": 2 * base * (1 + seed), "rms_error_rad": base * (1 + seed) ** 2,
            "nodes_final": 100 + seed, "controller_us_per_step": 5.0}  # fmt: skip


def _outer(cost: float, force: float) -> dict:
    return {"force_rms_N": force, "force_peak_abs_N": 2 * force, "cost": cost,
            "gain_final": [0.1, 0.2], "diagnostics": {"mode": "x", "n": [1]}}  # fmt: skip


def _loops(seed: int, scale: float) -> dict:
    """admittance.{lqr, critic} and tracking.{rbfnn, prbfnn}, baseline stack first."""
    critic = _outer(cost=scale * (2.0 + seed), force=scale * (1.0 + seed))
    critic["gain_rel_error_mean"] = 0.1 * (1 + seed)
    return {
        "admittance": {"lqr": _outer(cost=1.0 + seed**2, force=3.0), "critic": critic},
        "tracking": {"rbfnn": _inner(0.02 * scale, seed), "prbfnn": _inner(0.01 * scale, seed)},
    }


def paper_metrics(seed: int) -> dict:
    """experiment=paper: top-level tracking and admittance, and the full_stack block."""
    return {"experiment": "paper", "status": "ok", "reason": "", "seed": seed,
            **_loops(seed, 1.0), "full_stack": _loops(seed, 3.0)}  # fmt: skip


def wipe_metrics(seed: int, status: str = "ok") -> dict:
    """experiment=wipe with a computed-torque baseline: its block and its top-level copies."""
    block = _loops(seed, 5.0)
    block["tracking"] = {"computed_torque": _inner(0.04, seed), "prbfnn": _inner(0.05, seed)}
    block["task"] = {
        "lqr+computed_torque": {"path_error_rms_m": 0.01 * (1 + seed), "contact_loss_fraction": 0.5,
                                "normal_force_error_rms_N": 4.0 + seed},
        "critic+prbfnn": {"path_error_rms_m": 0.002 * (1 + seed) ** 2,
                          "contact_loss_fraction": 0.1 * seed, "normal_force_error_rms_N": 2.0},
    }  # fmt: skip
    if status != "ok":
        block["task"]["critic+prbfnn"]["path_error_rms_m"] = 1e9
    copies = {"admittance": block["admittance"], "tracking": block["tracking"]}
    return {"experiment": "wipe", "status": status, "reason": "", "seed": seed, **copies,
            "wipe": block}  # fmt: skip


def _write(folder: Path, metrics: dict, config: dict, overrides: list[str]) -> None:
    (folder / ".hydra").mkdir(parents=True)
    (folder / "metrics.json").write_text(json.dumps(metrics))
    (folder / ".hydra" / "config.yaml").write_text(
        yaml.safe_dump(config | {"seed": metrics["seed"]})
    )
    (folder / ".hydra" / "overrides.yaml").write_text(
        yaml.safe_dump([*overrides, f"seed={metrics['seed']}"])
    )


@pytest.fixture
def runs(tmp_path: Path) -> Path:
    root = tmp_path / "multirun"
    for seed in SEEDS:
        _write(root / f"paper{seed}", paper_metrics(seed), {"experiment": "paper", **STACKS}, [])
        _write(
            root / f"wipe{seed}", wipe_metrics(seed), {"experiment": "wipe", "env": "slow"},
            ["experiment=wipe", "env=slow"],
        )  # fmt: skip
    _write(
        root / "wipe9", wipe_metrics(9, "diverged"), {"experiment": "wipe", "env": "slow"},
        ["experiment=wipe", "env=slow"],
    )  # fmt: skip
    return root


def _tasks(out: Path) -> dict[tuple[str, str, str, str], dict[str, str]]:
    rows = csv.DictReader(io.StringIO((out / "tasks.csv").read_text()))
    return {(r["task"], r["loop"], r["controller"], r["metric"]): r for r in rows}


def _check(row: dict[str, str], values: list[float]) -> None:
    assert int(row["n"]) == len(values)
    assert float(row["mean"]) == pytest.approx(np.mean(values), rel=1e-12)
    assert float(row["std"]) == pytest.approx(np.std(values, ddof=1), rel=1e-12)


def _sorted(d):
    """What metrics.json holds: every mapping's keys sorted."""
    return {k: _sorted(d[k]) for k in sorted(d)} if isinstance(d, dict) else d


def test_task_blocks_find_each_task_once() -> None:
    assert list(task_blocks(paper_metrics(0))) == ["tracking", "admittance", "full_stack"]
    wipe = task_blocks(_sorted(wipe_metrics(0)))
    assert list(wipe) == ["wipe"]  # the top-level blocks are its copy
    # the stacks are the task blocks' names, not the (sorted) order of the loops' blocks
    assert wipe["wipe"]["stack"] == {
        "critic+prbfnn": {"outer": "critic", "inner": "prbfnn"},
        "lqr+computed_torque": {"outer": "lqr", "inner": "computed_torque"},
    }
    paper = _sorted(paper_metrics(0))
    assert task_blocks(paper)["full_stack"]["stack"] == {}  # no names, no config: no stacks
    flipped = {"baseline_outer": {"name": "critic"}, "baseline_inner": {"name": "rbfnn"},
               "outer": {"name": "lqr"}, "inner": {"name": "prbfnn"}}  # fmt: skip
    assert list(task_blocks(paper, STACKS)["full_stack"]["stack"]) == ["lqr+rbfnn", "critic+prbfnn"]
    assert list(task_blocks(paper, flipped)["full_stack"]["stack"]) == [
        "critic+rbfnn",
        "lqr+prbfnn",
    ]
    recorded = paper | {"config": STACKS}  # the config metrics.json records comes first
    assert list(task_blocks(recorded, flipped)["full_stack"]["stack"]) == [
        "lqr+rbfnn",
        "critic+prbfnn",
    ]
    tracking_only = {"experiment": "tracking", "tracking": paper_metrics(0)["tracking"]}
    assert list(task_blocks(tracking_only)) == ["tracking"]
    config = {"experiment": "admittance", "config": {"admittance": {"S": 1.0}}}
    assert task_blocks(config) == {}  # the recorded config is not a task


def test_task_tables_are_mean_and_std_of_the_numbers_written(runs: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert main([str(runs), "--out", str(out), "--quiet", "--no-plots"]) == 0
    rows = _tasks(out)
    # inner loop: the values written, over the three seeds (the diverged wipe run left out)
    _check(
        rows[("tracking", "inner", "prbfnn", "rms_error_rad")], [0.01 * (1 + s) ** 2 for s in SEEDS]
    )
    _check(
        rows[("full_stack", "inner", "rbfnn", "max_abs_error_rad")], [0.12 * (1 + s) for s in SEEDS]
    )
    _check(
        rows[("wipe", "inner", "computed_torque", "rms_error_rad")],
        [0.04 * (1 + s) ** 2 for s in SEEDS],
    )
    # outer loop: cost over LQR's per run, then averaged (not the ratio of the means)
    ratios = [3.0 * (2.0 + s) / (1.0 + s**2) for s in SEEDS]
    _check(rows[("full_stack", "outer", "critic", "cost_as_run_vs_lqr")], ratios)
    assert np.mean(ratios) != pytest.approx(
        3.0 * np.mean([2.0 + s for s in SEEDS]) / np.mean([1.0 + s**2 for s in SEEDS])
    )
    _check(rows[("admittance", "outer", "lqr", "cost_as_run_vs_lqr")], [1.0, 1.0, 1.0])
    _check(rows[("admittance", "outer", "critic", "force_rms_N")], [1.0 + s for s in SEEDS])
    assert ("admittance", "outer", "critic", "gain_final") not in rows  # lists: not a column
    # the task's own metrics, per stack
    _check(
        rows[("wipe", "task", "critic+prbfnn", "path_error_rms_m")],
        [0.002 * (1 + s) ** 2 for s in SEEDS],
    )
    assert rows[("wipe", "task", "critic+prbfnn", "path_error_rms_m")]["config"] == "env=slow"
    tasks_of_wipe = {task for (task, *_), r in rows.items() if r["group"] == "G2"}
    assert tasks_of_wipe == {"wipe"}  # its top-level copies are not tasks of their own


def test_suite_table_cells_and_best(runs: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "out"
    assert main([str(runs), "--out", str(out), "--quiet", "--no-plots"]) == 0
    board = {
        r["controller"]: r
        for r in csv.DictReader(io.StringIO((out / "leaderboard.csv").read_text()))
    }
    assert list(board) == ["PRBFNN", "RBFNN", "critic", "LQR", "critic + PRBFNN", "LQR + RBFNN",
                           "LQR + computed torque"]  # fmt: skip
    # a stack's cells come from its inner, outer and task blocks
    stack = board["critic + PRBFNN"]
    assert float(stack["wipe: rms_error_rad mean"]) == pytest.approx(
        np.mean([0.05 * (1 + s) ** 2 for s in SEEDS])
    )
    assert float(stack["wipe: force_rms_N mean"]) == pytest.approx(
        np.mean([5.0 * (1 + s) for s in SEEDS])
    )
    assert float(stack["wipe: path_error_rms_m std"]) == pytest.approx(
        np.std([0.002 * (1 + s) ** 2 for s in SEEDS], ddof=1)
    )
    assert float(stack["full_stack: rms_error_rad mean"]) == pytest.approx(
        np.mean([0.03 * (1 + s) ** 2 for s in SEEDS])
    )
    assert stack["tracking: rms_error_rad mean"] == ""  # a stack does not run the tracking task
    assert float(board["PRBFNN"]["tracking: rms_error_rad mean"]) == pytest.approx(
        np.mean([0.01 * (1 + s) ** 2 for s in SEEDS])
    )
    assert board["PRBFNN"]["wipe: rms_error_rad mean"] == ""
    header = list(csv.reader(io.StringIO((out / "leaderboard.csv").read_text())))[0]
    assert (
        "wipe: contact_loss_fraction mean" in header and "tracking: force_rms_N mean" not in header
    )
    # printed, in report.md and report.tex: the best (lowest) mean of a column is bold
    printed = capsys.readouterr().out
    assert printed in (out / "report.md").read_text()
    table = printed.split("## Suite table: tasks × controllers")[1]
    line = next(r for r in table.splitlines() if r.startswith("| critic + PRBFNN |"))
    cells = line.strip("| ").split(" | ")
    titles = (
        next(r for r in table.splitlines() if r.startswith("| controller |"))
        .strip("| ")
        .split(" | ")
    )
    column = dict(zip(titles, cells, strict=True))
    assert column["wipe: path_error_rms_m"].startswith(
        "**"
    )  # 0.0093 < LQR + computed torque's 0.02
    # 2 for every seed: said so, not "± 0"; below 4 + s
    assert column["wipe: normal_force_error_rms_N"] == "**2 (same for every seed)**"
    assert column["full_stack: force_rms_N"] == "6 ± 3"  # 3 (1 + s): not below LQR's 3 N
    lqr = next(r for r in table.splitlines() if r.startswith("| LQR + RBFNN |"))
    assert "| **3 (same for every seed)** |" in lqr
    for task in ("### tracking", "### admittance", "### full_stack", "### wipe"):
        assert task in printed
    assert r"{\boldmath $" in (out / "report.tex").read_text()


SHORT = [
    "recorder=off", "experiment.record_timings=false",
    "experiment.tracking.duration_s=1.0", "experiment.tracking.eval_start_s=0.5",
    "experiment.admittance.duration_s=3.0", "experiment.admittance.eval_start_s=1.0",
    "experiment.full_stack.duration_s=0.6", "experiment.full_stack.eval_start_s=0.3",
    "experiment.full_stack.settle_s=0.2",
]  # fmt: skip


def test_real_short_paper_runs(tmp_path: Path, capsys) -> None:
    """Two seeds of experiment=paper, run for real: every table cell is numpy's mean and std of
    what the two metrics.json hold, and the suite table has the paper's controllers."""
    from admittance_bench.run.app import run_all
    from admittance_bench.run.compose import compose_config

    dirs = [tmp_path / "runs" / str(s) for s in (0, 1)]
    cfgs = [compose_config(["experiment=paper", *SHORT, f"seed={s}"]) for s in (0, 1)]
    run_all(cfgs, dirs, say=lambda _: None)
    written = [controller_view(json.loads((d / "metrics.json").read_text())) for d in dirs]
    assert [m["status"] for m in written] == ["ok", "ok"]
    capsys.readouterr()
    out = tmp_path / "out"
    assert main([str(tmp_path / "runs"), "--out", str(out), "--quiet", "--no-plots"]) == 0
    rows = _tasks(out)
    for task, block, loop in [
        ("tracking", lambda m: m["tracking"], "inner"),
        ("admittance", lambda m: m["admittance"], "outer"),
        ("full_stack", lambda m: m["full_stack"]["tracking"], "inner"),
        ("full_stack", lambda m: m["full_stack"]["admittance"], "outer"),
    ]:
        for controller in block(written[0]):
            for metric, value in block(written[0])[controller].items():
                if isinstance(value, int | float):
                    values = [block(m)[controller][metric] for m in written]
                    _check(rows[(task, loop, controller, metric)], values)
    for task, block in [("admittance", "admittance"), ("full_stack", "full_stack")]:
        ratio = [(m[block] if task == "admittance" else m[block]["admittance"]) for m in written]
        _check(
            rows[(task, "outer", "critic", "cost_as_run_vs_lqr")],
            [a["critic"]["cost"] / a["lqr"]["cost"] for a in ratio],
        )
    board = list(csv.DictReader(io.StringIO((out / "leaderboard.csv").read_text())))
    assert [r["controller"] for r in board] == [
        "PRBFNN", "RBFNN", "critic", "LQR", "critic + PRBFNN", "LQR + RBFNN"
    ]  # fmt: skip
    assert "## Suite table: tasks × controllers" in capsys.readouterr().out


def test_real_short_press3d_run_pairs_each_stack(tmp_path: Path) -> None:
    """A real press3d run whose stacks sort apart (lqr + computed_torque, critic + pd): the suite
    table pairs each outer with the inner it ran with, and its cells are the run's numbers."""
    from admittance_bench.run.app import run
    from admittance_bench.run.compose import compose_config

    at = "experiment.press3d."
    overrides = ["experiment=press3d", "recorder=off", "experiment.record_timings=false",
                 at + "settle_s=0.2", at + "duration_s=1.2", at + "eval_start_s=0.6",
                 "inner=pd", "inner@baseline_inner=computed_torque"]  # fmt: skip
    run(compose_config(overrides), tmp_path / "run")
    m = controller_view(json.loads((tmp_path / "run" / "metrics.json").read_text()))["press3d"]
    out = tmp_path / "out"
    assert main([str(tmp_path / "run"), "--out", str(out), "--quiet", "--no-plots"]) == 0
    rows = csv.DictReader(io.StringIO((out / "leaderboard.csv").read_text()))
    board = {r["controller"]: r for r in rows}
    assert set(board) == {"critic + PD + gravity", "LQR + computed torque"}  # no top-level copies
    for name, outer, inner in [("critic + PD + gravity", "critic", "pd"),
                               ("LQR + computed torque", "lqr", "computed_torque")]:  # fmt: skip
        row, stack = board[name], f"{outer}+{inner}"
        assert float(row["press3d: rms_error_rad mean"]) == m["tracking"][inner]["rms_error_rad"]
        assert float(row["press3d: force_rms_N mean"]) == m["admittance"][outer]["force_rms_N"]
        assert float(row["press3d: path_error_rms_m mean"]) == m["task"][stack]["path_error_rms_m"]
        ratio = m["admittance"][outer]["cost"] / m["admittance"]["lqr"]["cost"]
        assert float(row["press3d: cost_as_run_vs_lqr mean"]) == pytest.approx(ratio, rel=1e-15)
