"""The deep RL table's results file from run folders: one learner per (algo, observe, rate),
its seeds' numbers as the runs wrote them, each source's command recorded."""

from __future__ import annotations

import json
from pathlib import Path

import yaml

from admittance_bench.report import deep_rl_results as drl
from admittance_bench.report import readme_tables as rt


def _run(folder: Path, overrides: list[str], metrics: dict) -> None:  # type: ignore[type-arg]
    (folder / ".hydra").mkdir(parents=True)
    (folder / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump(overrides))
    (folder / ".hydra" / "config.yaml").write_text("{}\n")
    (folder / "metrics.json").write_text(json.dumps(metrics))


def test_the_results_file_has_a_row_per_learner_and_seed_and_the_commands(tmp_path: Path) -> None:
    sweep = tmp_path / "sweep"
    sweep.mkdir()
    task = ["experiment=train_rl", "rl.algo=sac", "seed=0,1"]
    (sweep / "multirun.yaml").write_text(yaml.safe_dump({"hydra": {"overrides": {"task": task}}}))
    for seed, (err, ratio) in enumerate([(0.5, 1.2), (0.7, 1.4)]):
        block = {"gain_rel_error_mean": err, "cost_ratio": ratio, "samples_used": 300,
                 "train_time_s": 10.0 + seed}  # fmt: skip
        cfg = {"rl": {"algo": "sac", "observe": "phase"}, "env": {"rate": 0.1}}
        _run(sweep / str(seed), ["experiment=train_rl", f"seed={seed}"],
             {"status": "ok", "seed": seed, "config": cfg, "train_rl": block})  # fmt: skip
    rate_map = tmp_path / "map"
    _run(rate_map, ["experiment=rate_map"], {"status": "ok"})
    (rate_map / "rate_map.csv").write_text(
        "learner,rate,seed,gain_rel_error_mean,cost_ratio,samples_used\n"
        "critic,1.0,0,0.25,1.5,2000\ncritic,1.0,1,0.35,1.3,2000\n"
    )
    target = tmp_path / "out" / "results.csv"
    drl.write(target, [sweep], rate_map, None)
    results = rt.read_results(tmp_path, "out/results.csv")
    assert results.commands == [
        "admittance-bench -m experiment=train_rl rl.algo=sac seed=0,1",
        "admittance-bench experiment=rate_map",
    ]
    cells: dict[tuple[str, str], list[float]] = {}
    for r in results.rows:
        cells.setdefault((r["learner"], r["quantity"]), []).append(float(r["value"]))
    sac = "sac (2 seeds), observe=phase, env.rate=0.1"
    critic = "critic (2 seeds), observe=none, env.rate=1"
    assert cells[(sac, drl.GAIN)] == [50.0, 70.0]
    assert cells[(sac, drl.RATIO)] == [1.2, 1.4]
    assert cells[(sac, drl.WALL)] == [10.0, 11.0]
    assert cells[(critic, drl.GAIN)] == [25.0, 35.0]
    assert cells[(critic, drl.SAMPLES)] == [2000.0, 2000.0]
    assert cells[("LQR (27), the reference", drl.RATIO)] == [1.0]
    # rate 1 before 0.1; the reference first
    names = list(dict.fromkeys(r["learner"] for r in results.rows))
    assert names == ["LQR (27), the reference", critic, sac]


def test_the_curves_figure_has_one_file_per_algorithm_and_rate(tmp_path: Path) -> None:
    sweep = tmp_path / "sweep"
    for seed, rate in enumerate([1.0, 1.0, 0.1]):
        curve = [{"step": s, "cost_ratio": 2.0 / (1 + s / 100)} for s in (0, 100, 200)]
        block = {"algo": "sac", "observe": "none", "curve": curve}
        cfg = {"rl": {"algo": "sac", "observe": "none"}, "env": {"rate": rate}}
        _run(sweep / str(seed), ["experiment=train_rl", f"seed={seed}"],
             {"status": "ok", "seed": seed, "config": cfg, "train_rl": block})  # fmt: skip
    written = drl.plot_curves([sweep], tmp_path / "curves")
    assert sorted(p.name for p in written) == ["sac_rate0.1.png", "sac_rate1.png"]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in written)
