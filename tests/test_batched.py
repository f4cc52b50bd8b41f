"""One loop body over B rows against B single runs (B = 1, an MjData): bit-identical results.

The ground truth is the run alone: each row of a batch (``mujoco.batch``, one vectorized
controller per group of equal configs) must give exactly what its run gives at B = 1, metrics and
series, with runs that differ in seed and in controller parameters, and with rows that diverge.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from admittance_bench.assets import scene_path
from admittance_bench.env.physics import BatchPhysics, DataPhysics
from admittance_bench.env.sim import load_model
from admittance_bench.robot import RIGHT_ARM
from admittance_bench.run.app import run, run_all
from admittance_bench.run.compose import compose_config
from admittance_bench.run.full_stack import full_stack
from admittance_bench.run.io import _jsonable
from admittance_bench.run.outcome import Stopped
from admittance_bench.run.plan import batch_key, plan
from admittance_bench.run.rows import group_rows
from admittance_bench.run.tracking import tracking


def quiet(_: str) -> None:
    pass


def same_json(a: object, b: object) -> bool:
    return json.dumps(_jsonable(a), sort_keys=True) == json.dumps(_jsonable(b), sort_keys=True)


def assert_same_series(single: dict, batched: dict) -> None:
    assert sorted(single) == sorted(batched)
    for key, value in single.items():
        assert np.array_equal(np.asarray(value), np.asarray(batched[key]), equal_nan=True), key


def assert_same_outcome(single: Any, batched: Any) -> None:
    """Two outcomes of a part: equal results, or equal stops (message, location, partial)."""
    if isinstance(single, Stopped):
        assert isinstance(batched, Stopped) and type(single.error) is type(batched.error)
        assert single.reason == batched.reason
        assert single.location == batched.location
        assert same_json(single.metrics, batched.metrics)
        assert_same_series(single.series, batched.series)
        return
    assert not isinstance(batched, Stopped), batched
    assert same_json(single[0], batched[0])
    assert_same_series(single[1], batched[1])


SHORT_STACK = [
    "experiment=full_stack", "recorder=off", "experiment.record_timings=false",
    "experiment.full_stack.settle_s=0.2", "experiment.full_stack.duration_s=0.6",
    "experiment.full_stack.eval_start_s=0.3",
]  # fmt: skip
SHORT_TRACKING = [
    "experiment=tracking", "recorder=off", "experiment.record_timings=false",
    "experiment.tracking.duration_s=0.6", "experiment.tracking.eval_start_s=0.3",
]  # fmt: skip


def test_one_batch_row_equals_the_mjdata_backend_bit_for_bit_and_a_diverged_row_stops() -> None:
    model = load_model(scene_path("scene.xml"))
    batch = BatchPhysics(model, 3, RIGHT_ARM)
    singles = [DataPhysics(model, RIGHT_ARM) for _ in range(3)]
    for sim in (batch, *singles):
        sim.qvel_limit = 5.0
        sim.reset("zero")
    rng = np.random.default_rng(1)
    tau = 2.0 * rng.standard_normal((3, 7))
    tau[1, 1] = 400.0  # row 1's shoulder is kicked beyond the speed limit
    ctrl = np.zeros((3, model.nu))
    fields = ("qpos", "qvel", "site_xpos", "sensordata", "qfrc_bias", "xpos", "xquat")
    for _ in range(60):  # the others stay below the limit (about 2.5 rad/s after 60 ms)
        batch.step(tau, ctrl)
        for b, sim in enumerate(singles):
            sim.step(tau[b : b + 1], ctrl[b : b + 1])
    assert batch.alive.tolist() == [True, False, True]
    assert [s.alive[0] for s in singles] == [True, False, True]
    assert batch.reasons[1] == singles[1].reasons[0] and "speed" in batch.reasons[1]
    for b in range(3):  # the diverged row too: both stopped at the same step
        for name in fields:
            assert np.array_equal(getattr(batch, name)[b], getattr(singles[b], name)[0]), name
        assert np.array_equal(batch.hand_jacobian()[b], singles[b].hand_jacobian()[0])
        assert np.array_equal(batch.time[b : b + 1], singles[b].time)
    assert batch.time[1] < batch.time[0]  # not stepped after it diverged


def test_full_stack_rows_equal_their_single_runs_including_diverging_rows() -> None:
    ok = [["seed=0"], ["seed=1"], ["seed=2", "inner.gamma=0.3", "outer.noise_std=0.5"]]
    # the wrist outruns the limit just after the surface is placed, at different speeds
    limit, stiff = "scene.max_joint_speed_rad_s=4.5", "inner.kv=[2000,3000,2000,2000,1800,1500,800]"
    diverging = [["seed=0", limit], ["seed=1", limit, stiff]]
    for extras in (ok, diverging):
        cfgs = [compose_config(SHORT_STACK + extra) for extra in extras]
        batched = full_stack(cfgs, quiet)
        for cfg, result in zip(cfgs, batched, strict=True):
            (single,) = full_stack([cfg], quiet)
            assert_same_outcome(single, result)
        assert all(isinstance(r, Stopped) for r in batched) == (extras is diverging)
    # the seeds matter: the critic's exploration differs, so do its metrics
    critic = [r[0]["admittance"]["proposed"] for r in full_stack(
        [compose_config(SHORT_STACK + extra) for extra in ok[:2]], quiet)]  # fmt: skip
    assert not same_json(critic[0], critic[1])


def test_full_stack_branches_solve_reading_and_dls_clik_equal_single_runs() -> None:
    extra = ["experiment.full_stack.reference=solve", "clik=dls",
             "experiment.full_stack.reference_lowpass_s=0.02",
             "experiment.full_stack.rate_limit_m_s=0.5"]  # fmt: skip
    cfgs = [compose_config(SHORT_STACK + extra + [f"seed={s}"]) for s in (3, 4)]
    for cfg, result in zip(cfgs, full_stack(cfgs, quiet), strict=True):
        (single,) = full_stack([cfg], quiet)
        assert not isinstance(result, Stopped), result
        assert_same_outcome(single, result)


def test_tracking_rows_equal_their_single_runs_including_a_diverging_row() -> None:
    cfgs = [
        compose_config(SHORT_TRACKING + ["scene.max_joint_speed_rad_s=3"] + extra)
        for extra in (["seed=0"], ["seed=4", "inner.prune_window_s=0.2"],
                      ["seed=5", "baseline_inner.learning_rate=0.5"],
                      ["seed=1", "inner.kv=[200,300,200,200,180,150,80]"])
    ]  # fmt: skip
    batched = tracking(cfgs, quiet)
    for cfg, result in zip(cfgs, batched, strict=True):
        (single,) = tracking([cfg], quiet)
        assert_same_outcome(single, result)
    assert [isinstance(r, Stopped) for r in batched] == [False, False, False, True]
    assert "beyond the limit 3 rad/s" in batched[3].reason
    pruned = [int(r[0]["tracking"]["proposed"]["nodes_pruned"]) for r in batched[:2]]
    assert pruned[1] > 0 == pruned[0]  # the short prune window of run 1 did act


def test_plan_batches_runs_that_differ_in_seed_and_controller_parameters_only() -> None:
    cfgs = [
        compose_config(SHORT_STACK + extra)
        for extra in (["seed=0"], ["seed=1", "inner.gamma=0.2"], ["env=constant"],
                      ["seed=3", "outer.forgetting=0.9"], ["experiment.full_stack.duration_s=0.4"])
    ]  # fmt: skip
    assert plan(cfgs) == [[0, 1, 3], [2], [4]]
    assert batch_key(cfgs[0]) == batch_key(cfgs[1]) != batch_key(cfgs[2])
    bench = compose_config(["experiment=benchmark"])
    assert plan([bench, bench]) == [[0], [1]]  # a benchmark measures one run at a time
    assert [rows.tolist() for _, rows in group_rows(["a", "b", "a"])] == [[0, 2], [1]]


def assert_same_files(a: Path, b: Path) -> None:
    for name in ("metrics.json", "table.md"):
        assert (a / name).read_text() == (b / name).read_text()
    with np.load(a / "trajectories.npz") as x, np.load(b / "trajectories.npz") as y:
        assert sorted(x.files) == sorted(y.files)
        assert all(np.array_equal(x[k], y[k], equal_nan=True) for k in x.files)


def test_run_all_writes_what_run_writes(tmp_path: Path) -> None:
    cfgs = [compose_config(SHORT_STACK + [f"seed={s}"]) for s in (0, 1)]
    batched = run_all(cfgs, [tmp_path / "b0", tmp_path / "b1"], say=quiet)
    for i, cfg in enumerate(cfgs):
        single = run(cfg, tmp_path / f"s{i}")
        assert batched[i]["status"] == "ok"
        assert same_json(single, batched[i])
        assert_same_files(tmp_path / f"s{i}", tmp_path / f"b{i}")


def test_batched_launcher_writes_each_job_what_the_basic_launcher_writes(tmp_path: Path) -> None:
    import shutil
    import subprocess
    import sys

    script = Path(sys.executable).parent / "admittance-bench"
    command = str(script) if script.is_file() else shutil.which("admittance-bench")
    assert command, "the admittance-bench script is installed"
    sweep = ["-m", *SHORT_STACK, "seed=0,1,2,3"]
    launchers = {
        "batched": ["hydra/launcher=batched"],
        "two_processes": ["hydra/launcher=batched", "hydra.launcher.n_jobs=2"],
        "basic": ["hydra/launcher=basic"],
    }
    for name, choice in launchers.items():
        done = subprocess.run(
            [command, *sweep, *choice, f"hydra.sweep.dir={tmp_path / name}"],
            capture_output=True, text=True, check=False,
        )  # fmt: skip
        assert done.returncode == 0, done.stderr[-2000:]
        if name == "batched":
            assert "full_stack: full_stack (4 runs) ..." in done.stderr
        if name == "two_processes":  # two batches of two, in two worker processes
            assert done.stderr.count("full_stack: full_stack (2 runs) ...") == 2
            assert "in 2 batches on 2 processes" in done.stdout + done.stderr
    for job in ("0", "1", "2", "3"):
        basic = (tmp_path / "basic" / job / "metrics.json").read_text()
        assert json.loads(basic)["status"] == "ok"
        for name in ("batched", "two_processes"):
            assert (tmp_path / name / job / "metrics.json").read_text() == basic


def test_a_run_that_diverges_in_a_batch_writes_what_it_writes_alone(tmp_path: Path) -> None:
    base = [*SHORT_TRACKING, "scene.max_joint_speed_rad_s=3"]
    cfgs = [compose_config([*base, "seed=0"]),
            compose_config([*base, "seed=1", "inner.kv=[200,300,200,200,180,150,80]"])]  # fmt: skip
    batched = run_all(cfgs, [tmp_path / "b0", tmp_path / "b1"], say=quiet)
    assert [m["status"] for m in batched] == ["ok", "diverged"]
    assert "beyond the limit 3 rad/s" in batched[1]["reason"]
    for i, cfg in enumerate(cfgs):
        run(cfg, tmp_path / f"s{i}")  # stopped_at, the finished baseline episode, the series
        assert_same_files(tmp_path / f"s{i}", tmp_path / f"b{i}")


def test_full_stack_runs_that_diverge_in_a_batch_write_what_they_write_alone(
    tmp_path: Path,
) -> None:
    # the wrist outruns the limit just after the surface is placed (sample 0 of the interaction)
    base = [*SHORT_STACK, "recorder=rerun", "scene.max_joint_speed_rad_s=4.5"]
    stiff = "inner.kv=[2000,3000,2000,2000,1800,1500,800]"
    cfgs = [compose_config([*base, "seed=0"]), compose_config([*base, "seed=1", stiff])]
    batched = run_all(cfgs, [tmp_path / "b0", tmp_path / "b1"], say=quiet)
    assert [m["status"] for m in batched] == ["diverged", "diverged"]
    for i, cfg in enumerate(cfgs):
        run(cfg, tmp_path / f"s{i}")
        single = (tmp_path / f"s{i}" / "metrics.json").read_text()
        assert single == (tmp_path / f"b{i}" / "metrics.json").read_text()
        assert json.loads(single)["stopped_at"]["part"] == "full_stack"
        with (
            np.load(tmp_path / f"s{i}" / "trajectories.npz") as a,
            np.load(tmp_path / f"b{i}" / "trajectories.npz") as b,
        ):  # the body poses until the divergence
            assert sorted(a.files) == sorted(b.files)
            assert any(k.endswith("/robot/xpos") for k in a.files)  # each stack's own robot
            assert all(np.array_equal(a[k], b[k], equal_nan=True) for k in a.files)


class _Loader:
    """What KeptConfigs wraps of Hydra's config loader: ``load_sweep_config``, counted."""

    def __init__(self) -> None:
        self.calls: list[list[str]] = []

    def load_sweep_config(self, master_config: Any, sweep_overrides: list[str]) -> Any:
        self.calls.append(list(sweep_overrides))
        return {"composed": list(sweep_overrides), "master": master_config}


def test_the_launcher_takes_the_configs_the_sweeper_composed() -> None:
    import pickle

    from admittance_bench.launch.batched_launcher import KeptConfigs

    loader = _Loader()
    kept = KeptConfigs(loader, limit=2)
    for seed in range(3):  # what the basic sweeper does to validate a batch
        loader.load_sweep_config(master_config="m", sweep_overrides=[f"seed={seed}"])
    assert len(loader.calls) == 3
    first = kept.pop(["seed=0"])
    assert first == {"composed": ["seed=0"], "master": "m"} and kept.pop(["seed=0"]) is None
    assert kept.pop(["seed=2"]) is None  # beyond the limit: composed again when launched
    assert kept.compose("m", ["seed=2"]) == {"composed": ["seed=2"], "master": "m"}
    assert len(loader.calls) == 4
    copy = pickle.loads(pickle.dumps(kept))  # what a worker process gets
    assert copy.configs == {} and kept.pop(["seed=1"]) is not None
    assert copy.compose("m", ["seed=9"]) == {"composed": ["seed=9"], "master": "m"}


def test_batched_launcher_exits_1_when_runs_diverge_and_writes_them(tmp_path: Path) -> None:
    import shutil
    import subprocess
    import sys

    script = Path(sys.executable).parent / "admittance-bench"
    command = str(script) if script.is_file() else shutil.which("admittance-bench")
    assert command, "the admittance-bench script is installed"
    sweep = ["-m", *SHORT_STACK, "scene.max_joint_speed_rad_s=4.5", "seed=0,1"]
    done = subprocess.run(
        [command, *sweep, "hydra/launcher=batched", f"hydra.sweep.dir={tmp_path}"],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert done.returncode == 1, done.stderr[-2000:]
    assert "2 of 2 runs not ok (diverged)" in done.stderr
    for job in ("0", "1"):
        metrics = json.loads((tmp_path / job / "metrics.json").read_text())
        assert metrics["status"] == "diverged" and (tmp_path / job / ".hydra").is_dir()
