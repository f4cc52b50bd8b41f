"""The report compares what a sweep varied: rows and columns by the swept config keys, a
controller the sweep did not touch once, seed-invariant numbers said so, plots over every seed,
run headers naming the swept keys. Synthetic run folders: the numbers written are the truth."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from admittance_bench.report import sweep
from admittance_bench.report.aggregate import summarize
from admittance_bench.report.cli import main
from admittance_bench.report.comparison import comparison_tables, format_value

SEEDS = (0, 1, 2)
BASE = {"experiment": {"name": "admittance"}, "env": {"name": "paper", "rate": 1.0},
        "sensor": {"name": "ideal"}, "baseline_outer": {"name": "lqr", "mode": "recursion"},
        "admittance": {"S": 1.0, "R": 1.0}}  # fmt: skip


def _config(outer: str, **changes: dict) -> dict:
    params = {"critic": {"forgetting": 0.99}, "identified": {"order": 2}}.get(outer, {})
    return {**BASE, "outer": {"name": outer, **params}, **changes}


def _lqr(seed: int, env: str = "paper") -> dict:
    scale = 2.0 if env == "slow" else 1.0
    return {"cost": scale * (10.0 + seed), "force_rms_N": 0.25 + 0.01 * seed, "cost_ratio": 1.0}


def _learner(outer: str, seed: int) -> dict:
    k = {"critic": 3.0, "identified": 1.1, "critic_bank": 2.0}[outer]
    return {"cost": k * (10.0 + seed) + seed, "force_rms_N": k * (1 + seed),
            "gain_rel_error_mean": 0.1 * k + 0.01 * seed, "cost_ratio": k}  # fmt: skip


def _write(folder: Path, metrics: dict, config: dict, overrides: list[str]) -> None:
    (folder / ".hydra").mkdir(parents=True)
    seed = metrics["seed"]
    (folder / "metrics.json").write_text(json.dumps(metrics))
    (folder / ".hydra" / "config.yaml").write_text(yaml.safe_dump(config | {"seed": seed}))
    (folder / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump([*overrides, f"seed={seed}"]))


def _admittance(seed: int, outer: str, env: str = "paper") -> dict:
    return {"experiment": "admittance", "status": "ok", "reason": "", "seed": seed,
            "admittance": {outer: _learner(outer, seed), "lqr": _lqr(seed, env)}}  # fmt: skip


@pytest.fixture
def learners(tmp_path: Path) -> Path:
    """-m experiment=admittance outer=critic,identified,critic_bank seed=0,1,2, as written."""
    root = tmp_path / "learners"
    for j, outer in enumerate(("critic", "identified", "critic_bank")):
        for seed in SEEDS:
            _write(root / f"{3 * j + seed}", _admittance(seed, outer), _config(outer),
                   ["experiment=admittance", f"outer={outer}"])  # fmt: skip
    return root


def _tasks(out: Path) -> list[dict[str, str]]:
    return list(csv.DictReader(io.StringIO((out / "tasks.csv").read_text())))


def _table(text: str, title: str) -> list[list[str]]:
    """The Markdown table after the line ``title``: header and body rows, cells stripped."""
    lines = text.split(title, 1)[1].strip().splitlines()
    rows = []
    for line in lines:
        if not line.startswith("|"):
            if rows:
                break
            continue
        rows.append([c.strip() for c in line.strip("|").split("|")])
    return [rows[0], *rows[2:]]


def test_varying_keys_name_a_node_by_its_name_and_its_fields_within_one_name() -> None:
    configs = [sweep.flat_config(c) for c in (
        _config("critic"), _config("identified"), _config("critic_bank"),
        _config("critic", env={"name": "paper", "rate": 2.0}),
        {**_config("critic"), "outer": {"name": "critic", "forgetting": 0.9}},
    )]  # fmt: skip
    # outer.order exists for identified only and outer.forgetting differs among critics only
    assert sweep.varying_keys(configs) == ["env.rate", "outer", "outer.forgetting"]
    assert sweep.varying_keys(configs[:3]) == ["outer"]
    assert sweep.varying_keys([configs[0], configs[0]]) == []
    by_env = [sweep.flat_config(_config("critic", env={"name": n})) for n in ("paper", "slow")]
    assert sweep.varying_keys(by_env) == ["env"]  # the presets' fields differ with the name
    assert sweep.controller_nodes(configs[0], "outer", "lqr") == {"baseline_outer"}
    assert sweep.overrides_config(["inner@baseline_inner=rbfnn", "seed=1", "hydra.x=y"]) == {
        "baseline_inner": "rbfnn"
    }


def test_learners_sweep_one_row_per_learner_lqr_once_dense_suite(learners, tmp_path) -> None:
    out = tmp_path / "out"
    assert main([str(learners), "--out", str(out), "--quiet", "--no-plots"]) == 0
    text = (out / "report.md").read_text()
    outer = _table(text, "Outer loop: the critic and the other learners against LQR:")
    assert outer[0][0] == "controller"  # no group column: the controller is the swept key
    assert [r[0] for r in outer[1:]] == ["critic", "identified", "critic_bank", "LQR"]
    col = outer[0].index("force_rms_N")
    for row, name in zip(outer[1:4], ("critic", "identified", "critic_bank"), strict=True):
        assert row[col] == format_value(
            summarize([_learner(name, s)["force_rms_N"] for s in SEEDS])
        )
    # LQR: its three seeds once (not nine copies), the numbers as written
    lqr = [r for r in _tasks(out) if r["controller"] == "lqr" and r["loop"] == "outer"]
    cost = next(r for r in lqr if r["metric"] == "cost")
    assert (cost["n"], cost["seeds"], cost["group"]) == ("3", "0 1 2", "G1 G2 G3")
    assert float(cost["mean"]) == pytest.approx(np.mean([10.0 + s for s in SEEDS]))
    assert float(cost["std"]) == pytest.approx(np.std([10.0 + s for s in SEEDS], ddof=1))
    # the suite table: 4 controllers x 2 headline columns, every cell filled
    suite = _table(text, "## Suite table: tasks × controllers")
    assert suite[0] == ["controller", "admittance: force_rms_N", "admittance: cost_as_run_vs_lqr"]
    assert len(suite) == 5 and all(c != "—" for r in suite[1:] for c in r)
    board = list(csv.DictReader(io.StringIO((out / "leaderboard.csv").read_text())))
    assert [r["controller"] for r in board] == ["critic", "identified", "critic_bank", "LQR"]
    ratio = [_learner("identified", s)["cost"] / _lqr(s)["cost"] for s in SEEDS]
    assert float(board[1]["admittance: cost_as_run_vs_lqr mean"]) == pytest.approx(np.mean(ratio))


def test_a_controller_whose_numbers_depend_on_another_swept_key_keeps_a_row_per_value(
    learners, tmp_path
) -> None:
    """LQR's numbers differ between two groups (as an inner loop's do when the outer loop it ran
    under is swept): not pooled, each row named by the key that tells them apart."""
    folder = learners / "2"  # critic, seed 2: its LQR cost changed, and critic_bank's below
    metrics = json.loads((folder / "metrics.json").read_text())
    metrics["admittance"]["lqr"]["cost"] += 1.0
    (folder / "metrics.json").write_text(json.dumps(metrics))
    folder = learners / "8"
    metrics = json.loads((folder / "metrics.json").read_text())
    metrics["admittance"]["lqr"]["cost"] += 1.0
    (folder / "metrics.json").write_text(json.dumps(metrics))
    out = tmp_path / "out"
    assert main([str(learners), "--out", str(out), "--quiet", "--no-plots"]) == 0
    outer = _table((out / "report.md").read_text(), "Outer loop:")
    names = [r[0] for r in outer[1:]]
    assert names[:3] == ["critic", "identified", "critic_bank"]
    assert sorted(names[3:]) == ["LQR (outer=critic)", "LQR (outer=critic_bank)",
                                 "LQR (outer=identified)"]  # fmt: skip
    costs = {r["variant"]: r for r in _tasks(out)
             if (r["loop"], r["controller"], r["metric"]) == ("outer", "lqr", "cost")}  # fmt: skip
    assert set(costs) == {"outer=critic", "outer=identified", "outer=critic_bank"}
    bank = costs["outer=critic_bank"]
    assert (bank["group"], bank["config"]) == ("G3", "outer=critic_bank")
    assert float(bank["mean"]) == pytest.approx(np.mean([10.0, 11.0, 13.0]))  # seed 2: +1


def test_an_environment_sweep_gets_a_column_and_suite_blocks_by_env(tmp_path) -> None:
    root = tmp_path / "envs"
    for env in ("paper", "slow"):
        for seed in SEEDS:
            config = _config("critic", env={"name": env, "rate": 1.0})
            _write(root / f"{env}{seed}", _admittance(seed, "critic", env), config,
                   ["experiment=admittance", f"env={env}"])  # fmt: skip
    out = tmp_path / "out"
    assert main([str(root), "--out", str(out), "--quiet", "--no-plots"]) == 0
    text = (out / "report.md").read_text()
    outer = _table(text, "Outer loop:")
    assert outer[0][:2] == ["env", "controller"]
    assert [r[:2] for r in outer[1:]] == [["paper", "critic"], ["paper", "LQR"],
                                          ["slow", "critic"], ["slow", "LQR"]]  # fmt: skip
    suite = _table(text, "## Suite table: tasks × controllers")
    assert suite[0][1:] == ["admittance (env=paper): force_rms_N",
                            "admittance (env=paper): cost_as_run_vs_lqr",
                            "admittance (env=slow): force_rms_N",
                            "admittance (env=slow): cost_as_run_vs_lqr"]  # fmt: skip
    slow = [r for r in _tasks(out) if r["conditions"] == "env=slow" and r["controller"] == "lqr"]
    cost = next(r for r in slow if r["metric"] == "cost" and r["loop"] == "outer")
    assert float(cost["mean"]) == pytest.approx(np.mean([2 * (10.0 + s) for s in SEEDS]))


def test_numbers_the_seed_does_not_change_are_said_so(tmp_path) -> None:
    root = tmp_path / "same"
    for seed in SEEDS:  # every metric the same for each seed, as experiment=tracking writes
        metrics = _admittance(0, "critic") | {"seed": seed}
        _write(root / str(seed), metrics, _config("critic"), ["experiment=admittance"])
    out = tmp_path / "out"
    assert main([str(root), "--out", str(out), "--quiet", "--no-plots"]) == 0
    text = (out / "report.md").read_text()
    assert "± 0 " not in text and "± 0 |" not in text
    assert "this experiment does not use the seed" in text
    assert "3 (same for every seed)" in text  # critic's cost_ratio
    assert format_value(summarize([0.1 + 0.2, 0.1 + 0.2, 0.1 + 0.2])) == (
        "0.3 (same for every seed)"
    )  # exactly equal values: no std from rounding
    assert summarize([0.3, 0.30000000000000004]).std > 0  # unequal: a std, however small
    assert format_value(summarize([1.0])) == "1"  # one seed: nothing to say


def test_plots_draw_the_mean_over_seeds_and_shade_their_range() -> None:
    from matplotlib.collections import PolyCollection

    from admittance_bench.report.plots import FIGURES, _spread, families

    t = np.linspace(0.0, 1.0, 50)
    episodes = [
        {"admittance/lqr/time": t, "admittance/lqr/force_N": np.sin(t) + k,
         "admittance/critic/time": t, "admittance/critic/force_N": np.cos(t) * k}
        for k in (0.0, 1.0, 5.0)
    ]  # fmt: skip
    make = FIGURES["fig15_force"]
    figs = [make(families(e)["admittance"]) for e in episodes]
    assert all(f is not None for f in figs)
    first = figs[0]
    assert first is not None
    note = _spread(first, [f for f in figs[1:] if f is not None], 2)
    assert note == "mean over 3 seeds, shaded: min to max"
    ax = first.axes[0]
    lines = {ln.get_label(): np.asarray(ln.get_ydata(), dtype=float) for ln in ax.lines}
    np.testing.assert_allclose(lines["lqr"], np.sin(t) + 2.0)
    np.testing.assert_allclose(lines["critic"], np.cos(t) * 2.0)
    bands = [c for c in ax.collections if isinstance(c, PolyCollection)]
    assert len(bands) == 2  # one per line that varies over the seeds
    extents = sorted((float(ys.min()), float(ys.max()))
                     for ys in (b.get_paths()[0].vertices[:, 1] for b in bands))  # fmt: skip
    # critic: cos(t) k from k = 0 to 5; lqr: sin(t) + k from k = 0 to 5
    np.testing.assert_allclose(extents, [(0.0, 5.0), (0.0, np.sin(1.0) + 5.0)], atol=1e-12)
    short = {k: v[:10] for k, v in episodes[1].items()}
    other = make(families(short)["admittance"])
    again = make(families(episodes[0])["admittance"])
    assert other is not None and again is not None
    assert "first seed only" in _spread(again, [other], 1)


def test_run_headers_name_the_swept_keys(tmp_path) -> None:
    jobs = [["experiment=admittance", f"env={e}", f"seed={s}", "recorder=off"]
            for e in ("paper", "slow") for s in (0, 1)]  # fmt: skip
    keys = sweep.swept_keys(jobs)
    assert keys == {"env"}  # not the seed (the header names it), nor what every job shares
    assert sweep.job_label(jobs[2], keys) == "env=slow"
    assert sweep.job_label(jobs[2]) == "env=slow recorder=off"  # the header names the rest
    header = comparison_tables(_admittance(1, "critic"), run_label="env=slow").splitlines()[0]
    assert header.split() == ["experiment=admittance", "env=slow", "seed=1", "status=ok"]


def test_a_real_sweep_prints_headers_that_tell_its_runs_apart(tmp_path) -> None:
    """Through the batched launcher (the default): each table.md names the env it ran."""
    import subprocess
    import sys

    short = ["experiment.admittance.duration_s=2.0", "experiment.admittance.eval_start_s=1.0"]
    cmd = [sys.executable, "-m", "admittance_bench.cli", "-m", "experiment=admittance",
           "env=paper,slow", "seed=0", "recorder=off", *short,
           f"hydra.sweep.dir={tmp_path / 'sweep'}"]  # fmt: skip
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    headers = sorted(
        (tmp_path / "sweep" / str(j) / "table.md").read_text().splitlines()[0] for j in (0, 1)
    )
    assert [h.split()[:3] for h in headers] == [
        ["experiment=admittance", "env=paper", "seed=0"],
        ["experiment=admittance", "env=slow", "seed=0"],
    ]


def test_a_sweep_run_job_by_job_names_its_swept_keys_too(tmp_path) -> None:
    """hydra/launcher=basic: each job reads the sweep's keys from its multirun.yaml."""
    import subprocess
    import sys

    short = ["experiment.admittance.duration_s=2.0", "experiment.admittance.eval_start_s=1.0"]
    cmd = [sys.executable, "-m", "admittance_bench.cli", "-m", "hydra/launcher=basic",
           "experiment=admittance", "env=paper,slow", "seed=0", "recorder=off", *short,
           f"hydra.sweep.dir={tmp_path / 'sweep'}"]  # fmt: skip
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    headers = [h for h in done.stdout.splitlines() if h.startswith("experiment=")]
    assert [h.split() for h in headers] == [
        ["experiment=admittance", "env=paper", "seed=0", "status=ok"],
        ["experiment=admittance", "env=slow", "seed=0", "status=ok"],
    ]
