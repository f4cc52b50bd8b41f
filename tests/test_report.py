"""admittance-bench-report on synthetic run folders: statistics, failed runs, files, bad input."""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from admittance_bench import episode
from admittance_bench.report import comparison_tables, paper_values
from admittance_bench.report.aggregate import Summary, flatten_metrics
from admittance_bench.report.cli import main

SEEDS = (0, 1, 2)
CONFIGS = {  # name -> (config without seed, overrides without seed)
    "gamma05": (
        {
            "experiment": "paper",
            "env": {"name": "paper"},
            "outer": {"name": "critic"},
            "inner": {"name": "prbfnn", "gamma": 0.5},
        },
        ["inner.gamma=0.5"],
    ),
    "gamma09": (
        {
            "experiment": "paper",
            "env": {"name": "paper"},
            "outer": {"name": "critic"},
            "inner": {"name": "prbfnn", "gamma": 0.9},
        },
        ["inner.gamma=0.9"],
    ),
}


def _metrics(config: str, seed: int, status: str = "ok") -> dict:
    """metrics.json with values that differ by config and seed."""
    base = {"gamma05": 0.01, "gamma09": 0.02}[config] * (1 + seed) ** 2
    block = {
        "max_abs_error_rad": base,
        "rms_error_rad": base / 3,
        "eval_start_s": 10.0,
        "approx_error_mean": -0.5 - base,
        "approx_error_max_abs": 0.8 + base,
        "approx_error_at_max_abs": -0.8 - base,
        "approx_error_time_at_max_abs_s": 14.0 + seed,
        "nodes_initial": 256,
        "nodes_final": 163 + seed,
        "nodes_added": 30 + seed,
        "nodes_pruned": 123,
        "controller_us_per_step": 5.0 + seed,
    }
    critic = {
        "gain_final": [-0.5 - base, 0.4 + seed],
        "gain_rel_error_mean": base,
        "gain_rel_error_final": base / 2,
        "gain_norm_rel_error_mean": base / 4,
        "force_rms_N": 1 + base,
        "force_peak_abs_N": 2 + base,
        "force_final_abs_N": base,
        "cost": 10 + seed,
    }
    lqr = {k: v for k, v in critic.items() if not k.startswith("gain_") or k == "gain_final"}
    return {
        "experiment": "paper",
        "status": status,
        "seed": seed,
        "reason": "" if status == "ok" else "NaN in joint velocity at t = 3.2 s",
        "tracking": {
            "rbfnn": block | {"nodes_final": 256, "nodes_added": 0, "nodes_pruned": 0},
            "prbfnn": block,
        },
        "admittance": {"lqr": lqr, "critic": critic},
    }


def _episode(seed: int) -> dict[str, np.ndarray]:
    t = np.linspace(0.0, 20.0, 401)
    k = np.arange(300.0)
    q_d = np.zeros((len(t), 7))
    q_d[:, 1] = np.sin(t / 10)
    ep: dict[str, np.ndarray] = {}
    for c, lag in (("rbfnn", 0.03), ("prbfnn", 0.01)):
        q = q_d.copy()
        q[:, 1] -= lag * np.sin(t)
        ep |= {
            f"tracking/{c}/time": t,
            f"tracking/{c}/q": q,
            f"tracking/{c}/q_d": q_d,
            f"tracking/{c}/joint_error": q_d[:, 1] - q[:, 1],
            f"tracking/{c}/F": np.cos(t),
            f"tracking/{c}/F_hat": np.cos(t) + lag * 20,
            f"tracking/{c}/weights": np.outer(1 - np.exp(-t), np.linspace(-1, 1, 5)),
            f"tracking/{c}/nodes": np.where(t < 5, 256, 163 if c == "prbfnn" else 256),
        }
    x_d = 0.1 * 0.98**k
    for c, scale in (("critic", 1.1), ("lqr", 1.0)):
        gain_lqr = np.stack([-0.6 - 0.1 * np.sin(0.05 * k), 0.5 + 0.0 * k], axis=1)
        ep |= {
            f"admittance/{c}/time": 0.01 * k,
            f"admittance/{c}/x_d": x_d,
            f"admittance/{c}/x_r": x_d * 0.9 * scale,
            f"admittance/{c}/x": x_d * 0.9,
            f"admittance/{c}/force": scale * np.exp(-k / 50),
            f"admittance/{c}/gain": scale * gain_lqr,
            f"admittance/{c}/gain_lqr": gain_lqr,
        }
    return ep


def _write_run(folder: Path, config: str, seed: int, status: str = "ok") -> Path:
    (folder / ".hydra").mkdir(parents=True)
    (folder / "metrics.json").write_text(json.dumps(_metrics(config, seed, status)))
    cfg, overrides = CONFIGS[config]
    (folder / ".hydra" / "config.yaml").write_text(yaml.safe_dump(cfg | {"seed": seed}))
    (folder / ".hydra" / "overrides.yaml").write_text(
        yaml.safe_dump([*overrides, f"seed={seed}", f"hydra.run.dir={folder}"])
    )
    if status == "ok":
        episode.save(_episode(seed), folder)
    return folder


@pytest.fixture
def multirun(tmp_path: Path) -> Path:
    """A Hydra-like multirun: 2 configs x 3 seeds (jobs 0..5) plus a diverged job 6."""
    root = tmp_path / "multirun" / "2026-12-14" / "02-00-00"
    job = 0
    for config in CONFIGS:
        for seed in SEEDS:
            _write_run(root / str(job), config, seed)
            job += 1
    _write_run(root / str(job), "gamma05", 7, status="diverged")
    (root / "multirun.yaml").write_text("hydra: {}\n")
    return tmp_path / "multirun"


def _csv_rows(out: Path) -> dict[tuple[str, str], dict[str, str]]:
    rows = csv.DictReader(io.StringIO((out / "report.csv").read_text()))
    return {(r["config"], r["metric"]): r for r in rows}


def test_report_gives_numpys_mean_and_std_over_seeds(multirun, tmp_path):
    out = tmp_path / "out"
    assert main([str(multirun), "--out", str(out), "--quiet", "--no-plots"]) == 0
    rows = _csv_rows(out)
    for config in CONFIGS:
        label = "paper " + CONFIGS[config][1][0]
        per_seed = [flatten_metrics(_metrics(config, s)) for s in SEEDS]
        for metric in (
            "tracking.prbfnn.max_abs_error_rad",
            "admittance.critic.gain_final[1]",
            "tracking.prbfnn.nodes_final",
            "admittance.lqr.cost",
        ):
            values = np.array([m[metric] for m in per_seed])
            row = rows[(label, metric)]
            assert int(row["n"]) == 3
            assert float(row["mean"]) == pytest.approx(np.mean(values), rel=1e-12)
            assert float(row["std"]) == pytest.approx(np.std(values, ddof=1), rel=1e-12)
            assert row["seeds"] == "0 1 2"
    # The Markdown shows the same numbers as mean ± std.
    values = [0.01 * (1 + s) ** 2 for s in SEEDS]
    expected = f"{np.mean(values):.4g} ± {np.std(values, ddof=1):.2g}"
    assert expected in (out / "report.md").read_text()


def test_diverged_run_is_listed_apart_and_not_averaged(multirun, tmp_path):
    out = tmp_path / "out"
    assert main([str(multirun), "--out", str(out), "--quiet", "--no-plots"]) == 0
    failed = list(csv.DictReader(io.StringIO((out / "failed_runs.csv").read_text())))
    assert [(r["status"], r["seed"], Path(r["run_dir"]).name) for r in failed] == [
        ("diverged", "7", "6")
    ]
    assert failed[0]["reason"] == "NaN in joint velocity at t = 3.2 s"
    assert failed[0]["config"] == "paper inner.gamma=0.5"  # same group as its ok seeds
    md = (out / "report.md").read_text()
    failed_section = md.split("## Failed runs (status not ok)")[1].split("##")[0]
    assert "diverged" in failed_section and "NaN in joint velocity" in failed_section
    rows = _csv_rows(out)
    assert rows[("paper inner.gamma=0.5", "tracking.prbfnn.max_abs_error_rad")]["seeds"] == "0 1 2"


def test_report_writes_tables_latex_and_plots(multirun, tmp_path):
    out = tmp_path / "out"
    assert main([str(multirun), "--out", str(out), "--quiet"]) == 0
    for name in ("report.md", "report.csv", "failed_runs.csv", "report.tex"):
        assert (out / name).stat().st_size > 0
    tex = (out / "report.tex").read_text()
    n_tabulars = tex.count(r"\begin{tabular}")
    assert n_tabulars >= 3
    for rule in (r"\toprule", r"\midrule", r"\bottomrule"):
        assert tex.count(rule) == n_tabulars
    assert r"$\pm" in tex and r"max\_abs\_error\_rad" in tex
    pngs = sorted(p.name for p in (out / "plots").rglob("*.png"))
    for family, fig in [
        ("tracking", "fig06_tracking"),
        ("tracking", "fig07_tracking_error"),
        ("tracking", "fig08-09_approximation"),
        ("tracking", "fig10_approximation_error"),
        ("tracking", "fig11-12_weights"),
        ("tracking", "nodes"),
        ("admittance", "fig13_cartesian"),
        ("admittance", "fig15_force"),
        ("admittance", "fig16_gain_norms"),
    ]:
        assert pngs.count(f"{family}_{fig}.png") == 2  # one per group
    assert not any("fig14" in name for name in pngs)  # no q_r series: skipped
    for png in (out / "plots").rglob("*.png"):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_single_run_folder_and_no_plots(tmp_path):
    run = _write_run(tmp_path / "outputs" / "run", "gamma09", 4)
    out = tmp_path / "out"
    assert main([str(run), "--out", str(out), "--quiet", "--no-plots"]) == 0
    row = _csv_rows(out)[("paper inner.gamma=0.9", "admittance.lqr.cost")]
    assert (row["n"], float(row["mean"]), row["std"]) == ("1", 14.0, "")
    assert not (out / "plots").exists()


def test_a_job_without_metrics_is_listed_as_missing(multirun, tmp_path):
    crashed = next(multirun.glob("*/*")) / "7" / ".hydra"
    crashed.mkdir(parents=True)
    (crashed / "config.yaml").write_text(yaml.safe_dump(CONFIGS["gamma09"][0] | {"seed": 9}))
    out = tmp_path / "out"
    assert main([str(multirun), "--out", str(out), "--quiet", "--no-plots"]) == 0
    failed = list(csv.DictReader(io.StringIO((out / "failed_runs.csv").read_text())))
    assert ("missing", "9") in [(r["status"], r["seed"]) for r in failed]


@pytest.mark.parametrize("kind", ["absent", "empty"])
def test_bad_dir_exits_2_with_one_line_naming_it(tmp_path, capsys, kind):
    bad = tmp_path / kind
    if kind == "empty":
        (bad / "sub").mkdir(parents=True)
    assert main([str(bad), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(bad) in err and "Traceback" not in err
    expected = "does not exist" if kind == "absent" else "holds no metrics.json"
    assert err.startswith("admittance-bench-report: error: DIR") and expected in err


def test_progress_is_shown_for_many_runs(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("admittance_bench.report.cli.PROGRESS_EVERY", 2)
    for seed in range(5):
        (tmp_path / "runs" / str(seed)).mkdir(parents=True)
        (tmp_path / "runs" / str(seed) / "metrics.json").write_text(
            json.dumps(
                {"experiment": "admittance", "status": "ok", "seed": seed, "cost": float(seed)}
            )
        )
    assert main([str(tmp_path / "runs"), "--out", str(tmp_path / "out"), "--no-plots"]) == 0
    err = capsys.readouterr().err
    assert "read 2/5 runs" in err and "read 4/5 runs" in err
    assert "5 runs (5 ok, 0 not ok) in 1 groups" in err


def test_comparison_tables_put_ours_beside_the_paper():
    metrics = _metrics("gamma05", 0)
    text = comparison_tables(metrics)
    tracking, admittance = text.split("### Sec. IV-B")
    row = next(line for line in tracking.splitlines() if line.startswith("| tracking error bound"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    # quantity, figure, RBFNN paper, RBFNN ours, PRBFNN paper, PRBFNN ours
    assert cells[2:] == ["≤ 0.037 rad", "0.01", "≤ 0.016 rad", "0.01"]
    nodes = next(line for line in tracking.splitlines() if line.startswith("| NN nodes, final"))
    assert [c.strip() for c in nodes.strip("|").split("|")][2:] == ["256", "256", "163", "163"]
    mean = next(line for line in tracking.splitlines() if "approximation error F − F̂, mean" in line)
    assert "> 1.7" in mean and "≈ −0.5" in mean
    assert "[10 s, end]" in tracking
    gain = next(line for line in admittance.splitlines() if "gain error" in line)
    assert [c.strip() for c in gain.strip("|").split("|")][2:] == [
        "not reported",
        "0.01",
        "— (reference)",
    ]
    assert all(claim in admittance for claim in paper_values.ADMITTANCE_CLAIMS.values())


def test_comparison_headings_name_the_controllers_compared():
    default = comparison_tables(_metrics("gamma05", 0))
    assert "### Sec. IV-A: inner loop in MuJoCo, PRBFNN vs conventional RBFNN, joint s1" in default
    assert "### Sec. IV-B: outer loop on model (4), critic learning vs LQR\n" in default
    custom = comparison_tables(
        {
            "tracking": {"prbfnn": {"max_abs_error_rad": 0.2}, "pd": {"max_abs_error_rad": 0.1}},
            "admittance": {"custom": {"cost": 1.0}, "lqr": {"cost": 2.0}},
        }
    )
    assert "inner loop in MuJoCo, PRBFNN vs pd, joint s1" in custom
    assert "### Sec. IV-B: outer loop on model (4), custom vs LQR\n" in custom
    assert "critic learning" not in custom


def test_comparison_tables_show_status_and_summaries():
    metrics = {
        "experiment": "tracking",
        "seed": 3,
        "status": "diverged",
        "reason": "NaN in q",
        "tracking": {"prbfnn": {"max_abs_error_rad": Summary(0.02, 0.005, 3)}},
    }
    text = comparison_tables(metrics)
    assert text.splitlines()[0] == "experiment=tracking  seed=3  status=diverged  reason: NaN in q"
    assert "| 0.02 ± 0.005 |" in text and "Sec. IV-B" not in text


def test_paper_values_match_the_papers_bookkeeping():
    p = paper_values.TRACKING["prbfnn"]
    assert p["nodes_initial"].value - p["nodes_pruned"].value + p["nodes_added"].value == (
        p["nodes_final"].value
    )
    assert all(v.source for c in paper_values.TRACKING.values() for v in c.values())
    assert not math.isnan(paper_values.APPROX_ERROR_PEAK_TIME_S.value)


def test_plots_skip_absent_series_and_draw_joint_space_when_present(tmp_path):
    from admittance_bench.report.plots import plot_episode

    t = np.linspace(0.0, 2.0, 50)
    q_r = np.zeros((50, 7))
    q_r[:, 3] = 0.1 * t
    episode = {
        "full_stack/critic/time": t,
        "full_stack/critic/q_r": q_r,
        "full_stack/critic/x_r": 0.1 * t,
        "full_stack/critic/force": np.exp(-t),
        "robot/time": t,
        "robot/xpos": np.zeros((50, 3, 3)),
    }
    written = sorted(p.name for p in plot_episode(episode, tmp_path))
    assert written == [
        "full_stack_fig13_cartesian.png",
        "full_stack_fig14_joint_space.png",
        "full_stack_fig15_force.png",
    ]


def test_tested_joint_is_the_column_that_moves():
    from admittance_bench.report.plots import tested_joint

    q_d = np.full((100, 7), 0.3)
    q_d[:, 1] += np.sin(np.linspace(0, 3, 100) / 10)
    assert tested_joint(q_d) == 1


def test_overlapping_dirs_count_each_run_once(multirun, tmp_path):
    out = tmp_path / "out"
    job = next(multirun.glob("*/*/0"))
    assert main([str(multirun), str(job), "--out", str(out), "--quiet", "--no-plots"]) == 0
    row = _csv_rows(out)[("paper inner.gamma=0.5", "admittance.lqr.cost")]
    assert row["n"] == "3" and row["seeds"] == "0 1 2"


def test_null_metric_counts_as_nan_not_as_a_dropped_seed(tmp_path):
    for seed, cost in ((0, 1.0), (1, None)):
        run = tmp_path / "runs" / str(seed)
        run.mkdir(parents=True)
        (run / "metrics.json").write_text(
            json.dumps(
                {
                    "experiment": "admittance",
                    "status": "ok",
                    "seed": seed,
                    "admittance": {"lqr": {"cost": cost, "gain_final": [1.0, 2.0]}},
                }
            )
        )
    out = tmp_path / "out"
    assert main([str(tmp_path / "runs"), "--out", str(out), "--quiet", "--no-plots"]) == 0
    rows = _csv_rows(out)
    assert rows[("admittance", "admittance.lqr.cost")]["n"] == "2"
    assert rows[("admittance", "admittance.lqr.cost")]["mean"] == ""  # NaN
    assert float(rows[("admittance", "admittance.lqr.gain_final[1]")]["mean"]) == 2.0
    assert float(rows[("admittance", "admittance.lqr.gain_final[1]")]["std"]) == 0.0


def test_seven_joint_series_get_one_legend_entry_per_controller():
    """A seven-joint task's joint_error (T, 7): seven lines per controller, one legend entry."""
    from admittance_bench.report.plots import FIGURES

    t = np.linspace(0.0, 1.0, 50)
    ctrls = {c: {"time": t, "joint_error": np.outer(t, np.arange(7.0)) * k}
             for k, c in ((1.0, "lqr+computed_torque"), (2.0, "critic+prbfnn"))}  # fmt: skip
    fig = FIGURES["fig07_tracking_error"](ctrls)
    (ax,) = fig.axes
    assert len(ax.get_lines()) == 14
    assert [t.get_text() for t in ax.get_legend().get_texts()] == list(ctrls)
