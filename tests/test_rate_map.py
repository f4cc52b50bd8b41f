"""experiment=rate_map: each (learner, rate, seed) row is the single admittance run of that seed."""

import csv
import json
from pathlib import Path

import pytest

from admittance_bench.errors import ConfigError
from admittance_bench.report.runs import controller_view
from admittance_bench.run.app import run
from admittance_bench.run.compose import compose_config

SHORT = ["recorder=off", "experiment.record_timings=false"]
MAP = [
    "experiment=rate_map",
    "experiment.rate_map.duration_s=4.0",
    "experiment.rate_map.eval_start_s=1.0",
    "experiment.rate_map.rates=[1.0,0.2]",
    "experiment.rate_map.learners=[critic,critic_bank,identified,dare]",
    "experiment.rate_map.seeds=2",
]


@pytest.fixture(scope="module")
def rate_map_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("rate_map")
    run(compose_config([*MAP, *SHORT]), out)
    return out


def test_rate_map_writes_its_files_with_one_row_per_learner_rate_and_seed(rate_map_dir):
    rows = list(csv.DictReader((rate_map_dir / "rate_map.csv").open()))
    assert list(rows[0]) == [
        "learner", "rate", "seed", "gain_rel_error_mean", "gain_rel_error_dare_mean",
        "gain_norm_rel_error_mean", "cost_ratio", "samples_used",
    ]  # fmt: skip
    keys = {(r["learner"], float(r["rate"]), int(r["seed"])) for r in rows}
    assert len(rows) == len(keys) == 4 * 2 * 2
    assert (rate_map_dir / "rate_map.png").stat().st_size > 0
    table = (rate_map_dir / "rate_map.md").read_text()
    assert "| identified |" in table and "cost_ratio" in table
    for r in rows:
        if r["learner"] == "dare":  # the frozen DARE scored against itself
            assert float(r["gain_rel_error_dare_mean"]) == 0.0


@pytest.mark.parametrize("learner", ["critic", "critic_bank", "identified"])
@pytest.mark.parametrize(("rate", "seed"), [(1.0, 0), (0.2, 1)])
def test_a_rate_map_row_equals_the_admittance_run_of_its_seed(
    rate_map_dir, tmp_path, learner, rate, seed
):
    single = [
        "experiment=admittance", f"outer={learner}", f"env.rate={rate}", f"seed={seed}",
        "experiment.admittance.duration_s=4.0", "experiment.admittance.eval_start_s=1.0", *SHORT,
    ]  # fmt: skip
    run(compose_config(single), tmp_path)
    block = controller_view(json.loads((tmp_path / "metrics.json").read_text()))["admittance"][
        learner
    ]
    rows = json.loads((rate_map_dir / "metrics.json").read_text())["rate_map"]["rows"]
    (row,) = [r for r in rows if (r["learner"], r["rate"], r["seed"]) == (learner, rate, seed)]
    for key in ("gain_rel_error_mean", "gain_rel_error_dare_mean", "gain_norm_rel_error_mean"):
        assert row[key] == block[key], key  # bit for bit: the batch rows are single runs
    assert row["cost_ratio"] == block["cost_ratio"]


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("experiment.rate_map.learners=[critic,sarsa]", "experiment.rate_map.learners="),
        ("experiment.rate_map.rates=[1.0,-0.1]", "experiment.rate_map.rates="),
        ("experiment.rate_map.seeds=0", "experiment.rate_map.seeds=0 is invalid"),
    ],
)
def test_rate_map_rejects_bad_settings_naming_the_key(tmp_path, override, message):
    with pytest.raises(ConfigError, match=message):
        run(compose_config([*MAP, *SHORT, override]), tmp_path)
    assert not (tmp_path / "metrics.json").exists()


def test_rate_map_recording_holds_each_learners_scores_by_rate(rate_map_dir, tmp_path):
    from test_record import read

    from admittance_bench.record.rate_map import record_rate_map

    block = json.loads((rate_map_dir / "metrics.json").read_text())["rate_map"]
    table = (rate_map_dir / "rate_map.md").read_text()
    path = record_rate_map(tmp_path / "recording.rrd", block, table, rate_map_dir / "rate_map.png")
    rec = read(path)
    for learner in ("critic", "critic_bank", "identified", "dare"):
        cols = rec[(f"/rate_map/gain_rel_error_mean/{learner}", False)]
        values = [v[0] for v in cols["Scalars:scalars"]]
        by_rate = block["summary"][learner]
        assert values == [
            by_rate["1.0"]["gain_rel_error_mean"][0],
            by_rate["0.2"]["gain_rel_error_mean"][0],
        ]  # fastest first
        assert cols["rate_index"] == [0, 1]
    assert ("/rate_map/table", True) in rec and ("/rate_map/plot", True) in rec
