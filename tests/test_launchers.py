"""Hydra launchers (configs/hydra/launcher/): schemas, and 3-run multiruns end to end + the report.

The end-to-end tests run the real command line in a subprocess, as a user does:
``admittance-bench -m experiment=admittance seed=0,1,2 ... hydra/launcher=L hydra.sweep.dir=TMP``
and then ``admittance-bench-report TMP --out TMP/report``.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from admittance_bench.assets import config_dir
from admittance_bench.config.schema import register_schemas
from admittance_bench.report.aggregate import group_runs
from admittance_bench.report.cli import read_runs

joblib_conf = pytest.importorskip("hydra_plugins.hydra_joblib_launcher.config")
submitit_conf = pytest.importorskip("hydra_plugins.hydra_submitit_launcher.config")

SCHEMAS = {
    "joblib": joblib_conf.JobLibLauncherConf,
    "submitit_local": submitit_conf.LocalQueueConf,
    "submitit_slurm": submitit_conf.SlurmQueueConf,
}

# a 3-seed sweep of a 2 s admittance experiment: a few seconds per run
SWEEP = [
    "experiment=admittance",
    "seed=0,1,2",
    "recorder=off",
    "experiment.admittance.duration_s=2",
    "experiment.admittance.eval_start_s=1",
]


def _command(name: str) -> list[str]:
    """The console script installed beside this interpreter (the venv's ``bin/``)."""
    script = Path(sys.executable).parent / name
    found = str(script) if script.is_file() else shutil.which(name)
    if found is None:
        pytest.skip(f"{name} is not installed")
    return [found]


def _launcher_file(name: str) -> Path:
    return config_dir() / "hydra" / "launcher" / f"{name}.yaml"


def test_launcher_options_are_the_three_documented() -> None:
    found = sorted(p.stem for p in (config_dir() / "hydra" / "launcher").glob("*.yaml"))
    assert found == sorted(SCHEMAS)


@pytest.mark.parametrize("name", sorted(SCHEMAS))
def test_launcher_file_has_exactly_the_plugin_schema_keys(name: str) -> None:
    # the file replaces the plugin's node (same name): it must be complete and without typos
    ours = OmegaConf.load(_launcher_file(name))
    schema = OmegaConf.structured(SCHEMAS[name])
    assert set(ours.keys()) == set(schema.keys())
    assert ours._target_ == schema._target_
    merged = OmegaConf.merge(schema, ours)  # raises on a value of the wrong type
    assert merged.keys() == schema.keys()


# our files have the plugin nodes' names, so Hydra validates them against the plugin's schema (and
# says that this matching is deprecated)
@pytest.mark.filterwarnings("ignore:(?s).*validated against ConfigStore schema:UserWarning")
@pytest.mark.parametrize(
    ("name", "expected"),
    [
        ("joblib", {"n_jobs": 2, "prefer": "processes"}),
        ("submitit_local", {"cpus_per_task": 1, "timeout_min": 60, "mem_gb": 2}),
        ("submitit_slurm", {"cpus_per_task": 1, "timeout_min": 60, "mem_gb": 2,
                            "partition": None, "account": None, "max_num_timeout": 0}),
    ],
)  # fmt: skip
def test_launcher_composes_with_the_app(name: str, expected: dict[str, object]) -> None:
    register_schemas()
    with initialize_config_dir(str(config_dir()), version_base="1.3"):
        cfg = compose("config", overrides=[f"hydra/launcher={name}"], return_hydra_config=True)
    launcher = cfg.hydra.launcher
    assert launcher._target_ == SCHEMAS[name]._target_
    for key, value in expected.items():
        assert launcher[key] == value, key


def _sweep_and_report(tmp_path: Path, launcher: str) -> None:
    sweep = tmp_path / "sweep"
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    done = subprocess.run(
        [*_command("admittance-bench"), "-m", *SWEEP, f"hydra/launcher={launcher}",
         f"hydra.sweep.dir={sweep}"],
        capture_output=True, text=True, timeout=300, env=env, cwd=tmp_path,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    runs = sorted(p for p in sweep.iterdir() if p.is_dir() and p.name.isdigit())
    assert [p.name for p in runs] == ["0", "1", "2"]
    seeds = []
    for folder in runs:
        metrics = json.loads((folder / "metrics.json").read_text())
        assert metrics["status"] == "ok", (folder, metrics["reason"])
        assert metrics["experiment"] == "admittance"
        seeds.append(metrics["seed"])
    assert sorted(seeds) == [0, 1, 2]

    # the report groups the three seeds of one config into one group
    groups = group_runs(read_runs([sweep], progress=False))
    assert len(groups) == 1
    assert sorted(groups[0].seeds()) == [0, 1, 2]
    assert len(groups[0].ok_runs) == 3

    out = sweep / "report"
    report = subprocess.run(
        [*_command("admittance-bench-report"), str(sweep), "--out", str(out), "--no-plots"],
        capture_output=True, text=True, timeout=120, env=env,
    )  # fmt: skip
    assert report.returncode == 0, report.stderr[-2000:]
    text = (out / "report.md").read_text()
    assert "3 ok in 1 groups" in text
    assert "| G1 |" in text and "| 3 | 0, 1, 2 | 0 |" in text


def test_submitit_local_multirun_finishes_and_the_report_aggregates_it(tmp_path: Path) -> None:
    _sweep_and_report(tmp_path, "submitit_local")
    # submitit's own job folders: one per run
    jobs = [p for p in (tmp_path / "sweep" / ".submitit").iterdir() if p.name != "%j"]
    assert len(jobs) == 3


def test_joblib_multirun_finishes_and_the_report_aggregates_it(tmp_path: Path) -> None:
    _sweep_and_report(tmp_path, "joblib")
