"""Batched runs (mujoco.batch) against the single-run code they mirror: bit-identical results.

The ground truth is the single-run implementation itself (``run_tracking``, ``run_full_stack``,
``Clik``, ``Simulation``, a critic per run): each run of a batch must give exactly what it gives
alone, metrics and series, with runs that differ in seed and in controller parameters.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pytest

from admittance_bench.assets import scene_path
from admittance_bench.control.clik import Clik
from admittance_bench.control.clik_batch import BatchClik
from admittance_bench.control.outer.critic import CriticController
from admittance_bench.control.outer.identified import IdentifiedController
from admittance_bench.control.outer.seeding import run_seeds
from admittance_bench.env.sim import Simulation, load_model
from admittance_bench.robot import RIGHT_ARM
from admittance_bench.run.batched import batch_key, plan, run_batched
from admittance_bench.run.batched_groups import OuterGroup, group_rows
from admittance_bench.run.batched_sim import BatchedSimulation
from admittance_bench.run.batched_stack import full_stack_blocks
from admittance_bench.run.batched_tracking import tracking_blocks
from admittance_bench.run.compose import compose_config
from admittance_bench.run.full_stack import run_full_stack
from admittance_bench.run.io import _jsonable
from admittance_bench.run.tracking import run_tracking


def quiet(_: str) -> None:
    pass


def same_json(a: object, b: object) -> bool:
    return json.dumps(_jsonable(a), sort_keys=True) == json.dumps(_jsonable(b), sort_keys=True)


def assert_same_series(single: dict, batched: dict) -> None:
    assert sorted(single) == sorted(batched)
    for key, value in single.items():
        assert np.array_equal(np.asarray(value), np.asarray(batched[key]), equal_nan=True), key


SHORT_STACK = [
    "experiment=full_stack", "recorder=off", "experiment.record_timings=false",
    "experiment.full_stack.settle_s=0.2", "experiment.full_stack.duration_s=0.6",
    "experiment.full_stack.eval_start_s=0.3",
]  # fmt: skip
SHORT_TRACKING = [
    "experiment=tracking", "recorder=off", "experiment.record_timings=false",
    "experiment.tracking.duration_s=0.6", "experiment.tracking.eval_start_s=0.3",
]  # fmt: skip


def test_batch_clik_equals_clik_bit_for_bit() -> None:
    model = load_model(scene_path("scene_contact.xml"))
    joints = ["right_s0", "right_s1", "right_e1"]
    rng = np.random.default_rng(3)
    home = model.key("home").qpos
    adr = [model.joint(name).qposadr[0] for name in joints]
    for method in ("transpose", "dls"):
        single, batched = (cls(model, joints, method=method, gain=5.0) for cls in (Clik, BatchClik))
        q0 = home[adr] + 0.1 * rng.standard_normal((3, 3))
        single.reset(q0, hold=home)
        batched.reset(q0, hold=home)
        target = single.forward_kinematics(q0)[0] + 0.05 * rng.standard_normal((3, 3))
        for _ in range(20):
            dx = 0.01 * rng.standard_normal((3, 3)) if method == "dls" else None
            for a, b in zip(
                single.step(target, 1e-3, dx), batched.step(target, 1e-3, dx), strict=True
            ):
                assert np.array_equal(a, b)
        assert np.array_equal(single.jacobian(single.q_r), batched.jacobian(batched.q_r))
        for a, b in zip(single.forward_kinematics(q0), batched.forward_kinematics(q0), strict=True):
            assert np.array_equal(a, b)


def test_full_stack_runs_in_a_batch_equal_their_single_runs() -> None:
    cfgs = [
        compose_config(SHORT_STACK + extra)
        for extra in (["seed=0"], ["seed=1"], ["seed=2", "inner.gamma=0.3", "outer.noise_std=0.5"])
    ]
    batched = full_stack_blocks(cfgs, quiet)
    for cfg, result in zip(cfgs, batched, strict=True):
        block, episode = run_full_stack(cfg, quiet)
        assert not isinstance(result, str), result
        assert same_json(block, result[0])
        assert_same_series(episode, result[1])
    # the seeds matter: the critic's exploration differs, so do its metrics
    critic = [r[0]["admittance"]["critic"] for r in batched if not isinstance(r, str)]
    assert len(critic) == 3 and not same_json(critic[0], critic[1])


def test_full_stack_branches_solve_reading_and_dls_clik_equal_single_runs() -> None:
    extra = ["experiment.full_stack.reference=solve", "clik=dls",
             "experiment.full_stack.reference_lowpass_s=0.02",
             "experiment.full_stack.rate_limit_m_s=0.5"]  # fmt: skip
    cfgs = [compose_config(SHORT_STACK + extra + [f"seed={s}"]) for s in (3, 4)]
    for cfg, result in zip(cfgs, full_stack_blocks(cfgs, quiet), strict=True):
        block, episode = run_full_stack(cfg, quiet)
        assert not isinstance(result, str), result
        assert same_json(block, result[0])
        assert_same_series(episode, result[1])


def test_tracking_runs_in_a_batch_equal_their_single_runs() -> None:
    cfgs = [
        compose_config(SHORT_TRACKING + extra)
        for extra in (["seed=0"], ["seed=4", "inner.prune_window_s=0.2"],
                      ["seed=5", "baseline_inner.learning_rate=0.5"])
    ]  # fmt: skip
    batched = tracking_blocks(cfgs, quiet)
    for cfg, result in zip(cfgs, batched, strict=True):
        block, episode = run_tracking(cfg, quiet)
        assert not isinstance(result, str), result
        assert same_json(block, result[0])
        assert_same_series(episode, result[1])
    pruned = [
        int(r[0]["tracking"]["prbfnn"]["nodes_pruned"]) for r in batched if not isinstance(r, str)
    ]
    assert pruned[1] > 0 == pruned[0]  # the short prune window of run 1 did act


@pytest.mark.parametrize(
    ("cls", "params", "mode"),
    [
        (CriticController, {"warmup": 4}, "critic"),
        # covariance resets (41) in some rows (16-21 of 60 samples here)
        (CriticController, {"warmup": 4, "max_covariance": 200.0, "forgetting": 0.7}, "critic"),
        (CriticController, {"warmup": 4, "target_window": 3, "backups": 2}, "critic"),
        (IdentifiedController, {}, "per_run"),
    ],
)
def test_outer_group_learns_only_in_masked_rows_as_single_runs_do(
    cls: type, params: dict, mode: str
) -> None:
    n, steps = 4, 60
    rng = np.random.default_rng(0)
    seeds = [7, 8, 9, 10]
    group = OuterGroup(lambda: cls(**params), n)
    assert group.mode == mode
    group.reset(seeds)
    singles = [cls(**params) for _ in seeds]
    for ctrl, seed in zip(singles, seeds, strict=True):
        ctrl.reset(1, [run_seeds(seed, 1)[0]])
    chi = rng.standard_normal((n, 2))
    for k in range(steps):
        f = group.act(chi, k)
        for i, ctrl in enumerate(singles):
            assert np.array_equal(ctrl.act(chi[i : i + 1], k), f[i : i + 1])
        chi_next = 0.9 * chi + 0.1 * f + 0.01 * rng.standard_normal((n, 2))
        mask = rng.random(n) < 0.6
        group.update(chi, f, chi_next, k, mask)
        for i in np.flatnonzero(mask).tolist():
            singles[i].update(chi[i : i + 1], f[i : i + 1], chi_next[i : i + 1], k)
        gains = group.admittance_gain(k + 1)
        for i, ctrl in enumerate(singles):
            assert np.array_equal(ctrl.admittance_gain(k + 1), gains[i : i + 1])
        chi = chi_next
    for i, ctrl in enumerate(singles):
        assert same_json(ctrl.diagnostics(), group.diagnostics(i))
    if "max_covariance" in params:
        assert all(group.diagnostics(i)["covariance_resets"][0] > 0 for i in range(n))
    assert len({json.dumps(group.diagnostics(i)["gain_final"]) for i in range(n)}) == n


def test_a_diverging_run_stops_with_the_single_runs_message_and_the_others_go_on() -> None:
    model = load_model(scene_path("scene.xml"))
    batch = BatchedSimulation(model, 3, RIGHT_ARM)
    batch.qvel_limit = 5.0
    batch.reset("zero")
    singles = [Simulation(model, RIGHT_ARM) for _ in range(3)]
    for sim in singles:
        sim.qvel_limit = 5.0
        sim.reset("zero")
    tau = np.zeros((3, 7))
    tau[1, 1] = 400.0  # row 1's shoulder is kicked beyond the speed limit
    message = ""
    for _ in range(60):  # the others stay below the limit (≈ 2.5 rad/s after 60 ms)
        before = batch.alive.copy()
        batch.step(tau)
        for b, sim in enumerate(singles):
            if before[b]:
                try:
                    sim.step(tau[b])
                except Exception as err:  # DivergenceError
                    message = str(err)
    assert batch.alive.tolist() == [True, False, True]
    assert batch.reasons[1] == message and "speed" in message
    for b in (0, 2):
        assert np.array_equal(batch.qpos[b], singles[b].data.qpos)
        assert np.array_equal(batch.hand_position()[b], singles[b].hand_position())
        assert np.array_equal(batch.hand_jacobian()[b], singles[b].hand_jacobian())
    assert batch.time_rows[1] < batch.time_rows[0]  # not stepped after it diverged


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


def test_run_batched_writes_what_app_run_writes(tmp_path: Path) -> None:
    from admittance_bench.run.app import run

    cfgs = [compose_config(SHORT_STACK + [f"seed={s}"]) for s in (0, 1)]
    batched = run_batched(cfgs, [tmp_path / "b0", tmp_path / "b1"], progress=quiet)
    for i, cfg in enumerate(cfgs):
        single = run(cfg, tmp_path / f"s{i}")
        assert batched[i]["status"] == "ok"
        assert same_json(single, batched[i])
        for name in ("metrics.json", "table.md"):
            assert (tmp_path / f"s{i}" / name).read_text() == (
                tmp_path / f"b{i}" / name
            ).read_text()
        with (
            np.load(tmp_path / f"s{i}" / "trajectories.npz") as a,
            np.load(tmp_path / f"b{i}" / "trajectories.npz") as b,
        ):
            assert sorted(a.files) == sorted(b.files)
            assert all(np.array_equal(a[k], b[k], equal_nan=True) for k in a.files)
    assert mujoco.__version__  # the batch is mujoco's own (mujoco.batch)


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
            assert "batched full_stack: 4 runs in one batch" in done.stderr
        if name == "two_processes":  # two batches of two, in two worker processes
            assert done.stderr.count("batched full_stack: 2 runs in one batch") == 2
            assert "in 2 batches on 2 processes" in done.stdout + done.stderr
    for job in ("0", "1", "2", "3"):
        basic = (tmp_path / "basic" / job / "metrics.json").read_text()
        assert json.loads(basic)["status"] == "ok"
        for name in ("batched", "two_processes"):
            assert (tmp_path / name / job / "metrics.json").read_text() == basic


def test_a_run_that_diverges_in_a_batch_writes_what_it_writes_alone(tmp_path: Path) -> None:
    from admittance_bench.run.app import run

    base = [*SHORT_TRACKING, "scene.max_joint_speed_rad_s=3"]
    cfgs = [compose_config([*base, "seed=0"]),
            compose_config([*base, "seed=1", "inner.kv=[200,300,200,200,180,150,80]"])]  # fmt: skip
    batched = run_batched(cfgs, [tmp_path / "b0", tmp_path / "b1"], progress=quiet)
    assert [m["status"] for m in batched] == ["ok", "diverged"]
    assert "beyond the limit 3 rad/s" in batched[1]["reason"]
    for i, cfg in enumerate(cfgs):
        run(cfg, tmp_path / f"s{i}")
        for name in ("metrics.json", "table.md"):  # stopped_at, the finished baseline episode
            assert (tmp_path / f"s{i}" / name).read_text() == (
                tmp_path / f"b{i}" / name
            ).read_text()
        with (
            np.load(tmp_path / f"s{i}" / "trajectories.npz") as a,
            np.load(tmp_path / f"b{i}" / "trajectories.npz") as b,
        ):  # the series until the divergence
            assert sorted(a.files) == sorted(b.files)
            assert all(np.array_equal(a[k], b[k], equal_nan=True) for k in a.files)


def test_full_stack_runs_that_diverge_in_a_batch_write_what_they_write_alone(
    tmp_path: Path,
) -> None:
    from admittance_bench.run.app import run

    # the wrist outruns the limit just after the surface is placed (sample 0 of the interaction)
    base = [*SHORT_STACK, "recorder=rerun", "scene.max_joint_speed_rad_s=4.5"]
    stiff = "inner.kv=[2000,3000,2000,2000,1800,1500,800]"
    cfgs = [compose_config([*base, "seed=0"]), compose_config([*base, "seed=1", stiff])]
    batched = run_batched(cfgs, [tmp_path / "b0", tmp_path / "b1"], progress=quiet)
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
            assert sorted(a.files) == sorted(b.files) and "robot/xpos" in a.files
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

    from admittance_bench.run.batched_launcher import KeptConfigs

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
