"""``experiment=train_rl`` (needs the ``rl`` extra): a short SAC run writes the checkpoint and the
learning curve, its greedy scores are those ``outer=policy`` gets in experiment=admittance, the
same seed gives the same policy, bad options are one line and exit 2."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("skrl")
pytest.importorskip("jax")

from admittance_bench.report.runs import controller_view
from admittance_bench.run.admittance import run_admittance  # noqa: E402
from admittance_bench.run.app import run  # noqa: E402
from admittance_bench.run.compose import compose_config  # noqa: E402

BASE = ["experiment=train_rl", "rl.eval_seeds=[1000,1001]", "experiment.admittance.duration_s=12"]
SHORT = [*BASE, "recorder=off"]


def _cli(args: list[str], folder: Path) -> subprocess.CompletedProcess[str]:
    cmd = [sys.executable, "-m", "admittance_bench.cli", *args, f"hydra.run.dir={folder}"]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=900)


# 120 steps: uniform random actions for 50, then an update at every step; scored at 0, 60, 120
SAC = ["rl.algo=sac", "rl.total_steps=120", "rl.eval_every=60", "rl.learning_starts=50",
       "rl.batch_size=32"]  # fmt: skip


@pytest.fixture(scope="module")
def sac_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, subprocess.CompletedProcess]:
    """One short SAC training from the command line (seed 1, the recorder on), shared by the
    test of its files and the same-seed test."""
    run_dir = tmp_path_factory.mktemp("train_rl") / "sac"
    return run_dir, _cli([*BASE, *SAC, "seed=1"], run_dir)


def test_a_short_sac_run_writes_its_files_and_its_policy_runs_as_outer(
    sac_run: tuple[Path, subprocess.CompletedProcess],
) -> None:
    run_dir, done = sac_run
    assert done.returncode == 0, done.stderr
    assert "train_rl: sac step 120/120" in done.stderr  # progress on the terminal
    for name in ("policy.npz", "policy.json", "learning_curve.csv", "learning_curve.png",
                 "recording.rrd"):  # fmt: skip
        assert (run_dir / name).is_file(), name
    metrics = json.loads((run_dir / "metrics.json").read_text())
    block = metrics["train_rl"]
    assert block["samples_used"] == 120 and block["algo"] == "sac"
    rows = list(csv.DictReader((run_dir / "learning_curve.csv").open()))
    assert [int(r["step"]) for r in rows] == [0, 0, 60, 60, 120, 120]
    _assert_the_recording_is_the_curve(run_dir / "recording.rrd", rows)
    # the held-out score of seed 1000 is the cost ratio outer=policy gets there (the LQR row's
    # cost is the oracle's: it explores not)
    cfg = compose_config(["experiment=admittance", "outer=policy", f"outer.checkpoint={run_dir}",
                          "seed=1000", "recorder=off",
                          "experiment.admittance.duration_s=12"])  # fmt: skip
    adm = controller_view(run_admittance(cfg, lambda _: None)[0])["admittance"]
    final = [r for r in rows if int(r["step"]) == 120 and int(r["seed"]) == 1000][0]
    assert float(final["cost_ratio"]) == pytest.approx(
        adm["policy"]["cost"] / adm["lqr"]["cost"], rel=1e-9
    )
    assert float(final["gain_rel_error_mean"]) == pytest.approx(
        adm["policy"]["gain_rel_error_mean"], rel=1e-9
    )


def _assert_the_recording_is_the_curve(path: Path, rows: list[dict[str, str]]) -> None:
    """The .rrd holds learning_curve.csv: per held-out seed and score its values on the
    env_steps timeline, their mean, the oracle's 1, the summary and the figure."""
    from test_record import read

    rec = read(path)
    for score, entity in (("cost_ratio", "cost_ratio"), ("gain_rel_error_mean", "gain_rel_error")):
        per_seed = []
        for seed in ("1000", "1001"):
            cols = rec[(f"/train_rl/{entity}/seed_{seed}", False)]
            assert cols["env_steps"] == [0, 60, 120]
            values = [v[0] for v in cols["Scalars:scalars"]]
            assert values == [float(r[score]) for r in rows if r["seed"] == seed]
            per_seed.append(values)
        mean = [v[0] for v in rec[(f"/train_rl/{entity}/mean", False)]["Scalars:scalars"]]
        np.testing.assert_allclose(mean, np.mean(per_seed, axis=0), rtol=1e-15)
    lqr = rec[("/train_rl/cost_ratio/lqr", False)]["Scalars:scalars"]
    assert [v[0] for v in lqr] == [1.0, 1.0, 1.0]
    assert ("/train_rl/table", True) in rec and ("/train_rl/plot", True) in rec


def test_the_learning_curve_views_state_their_units_and_have_few_lines() -> None:
    """Every plot of the train_rl recording names its unit and the x axis's (env_steps), holds
    at most MAX_LINES lines, each named in the title (legend hidden)."""
    import rerun.blueprint as rrb
    from test_record_blueprint import views

    from admittance_bench.record.panels import MAX_LINES
    from admittance_bench.record.train_rl import curve_lines, train_rl_blueprint

    curve = [{"step": t, "seed": s, "cost_ratio": 1.0 + t + s, "gain_rel_error_mean": 0.5}
             for t in (0, 10, 20) for s in range(5)]  # fmt: skip
    steps, lines = curve_lines({"curve": curve})
    assert steps.tolist() == [0, 10, 20] and len(lines["cost_ratio"]) == 5 + 2
    np.testing.assert_allclose(lines["cost_ratio"]["mean"], [3.0, 13.0, 23.0])
    layout = train_rl_blueprint(lines)
    plots = [v for v in views(layout.root_container) if isinstance(v, rrb.TimeSeriesView)]
    shown = []
    for v in plots:
        assert "[1]" in v.name and "env_steps [steps]" in v.name, v.name
        assert len(v.contents) <= MAX_LINES
        assert v.properties["PlotLegend"].visible.as_arrow_array().to_pylist() == [False]
        assert all(e.rsplit("/", 1)[1] in v.name for e in v.contents)
        shown += v.contents
    assert len(shown) == 7 + 6  # every line once (the gain error has no oracle line)


def _policy(folder: Path) -> dict[str, np.ndarray]:
    with np.load(folder / "policy.npz") as data:
        return {k: data[k] for k in data.files}


def _changed_in_training(folder: Path, last_step: int) -> None:
    """Both held-out scores at the last step differ from those at step 0."""
    curve = json.loads((folder / "metrics.json").read_text())["train_rl"]["curve"]
    first = [r["cost_ratio"] for r in curve if r["step"] == 0]
    last = [r["cost_ratio"] for r in curve if r["step"] == last_step]
    assert len(first) == len(last) == 2
    assert first != last


def test_sac_the_same_seed_gives_the_same_policy_in_another_process(
    tmp_path: Path, sac_run: tuple[Path, subprocess.CompletedProcess]
) -> None:
    """The command line's run of seed 1 (its own process, programs compiled there) against this
    process's run of seed 1 after one of seed 2 (as in a multirun sweep; programs from JAX's
    cache): the same policy; seed 2's differs. The recorder does not touch the training."""
    cli_dir, done = sac_run
    assert done.returncode == 0, done.stderr
    for seed, name in ((2, "c"), (1, "b")):
        run(compose_config([*SHORT, *SAC, f"seed={seed}"]), tmp_path / name)
    a, b, c = _policy(cli_dir), _policy(tmp_path / "b"), _policy(tmp_path / "c")
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert not all(np.array_equal(a[k], c[k]) for k in a)
    _changed_in_training(cli_dir, 120)


# PPO updates the policy at step 50 and 100
PPO = ["rl.algo=ppo", "rl.total_steps=100", "rl.rollouts=50", "rl.mini_batches=2",
       "rl.learning_epochs=2", "rl.eval_every=100", "rl.observe=phase"]  # fmt: skip


def test_ppo_the_same_seed_gives_the_same_policy(tmp_path: Path) -> None:
    """In one process, the second run of seed 4 after a run of seed 5 (as in a multirun sweep),
    with the phase observation."""
    for seed, name in ((4, "a"), (5, "c"), (4, "b")):
        run(compose_config([*SHORT, *PPO, f"seed={seed}"]), tmp_path / name)
    a, b, c = (_policy(tmp_path / name) for name in "abc")
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert not all(np.array_equal(a[k], c[k]) for k in a)
    _changed_in_training(tmp_path / "a", 100)


BAD_OPTIONS = [
    (["rl.algo=dqn"], "rl.algo='dqn' is invalid"),
    (["rl.observe=velocity"], "observe='velocity' is invalid"),
    (["env=constant", "rl.observe=phase"], "observe='phase' is invalid"),
    (["rl.total_steps=0"], "rl.total_steps=0 is invalid"),
    (["rl.task=torque"], "rl.task='torque' is invalid"),
]


def _assert_one_line(code: int, stderr: str, key: str) -> None:
    assert code == 2, stderr
    lines = [ln for ln in stderr.splitlines() if "is invalid" in ln]
    assert len(lines) == 1 and key in lines[0] and "Traceback" not in stderr, stderr


def test_a_bad_option_is_one_line_and_exit_2_from_the_command(tmp_path: Path) -> None:
    args, key = BAD_OPTIONS[0]
    done = _cli([*SHORT, *args], tmp_path / "bad")
    _assert_one_line(done.returncode, done.stderr, key)
    assert not (tmp_path / "bad" / "metrics.json").exists()


@pytest.mark.parametrize(("args", "key"), BAD_OPTIONS)
def test_bad_options_are_one_line_and_exit_2(
    tmp_path: Path, in_process_cli, args: list[str], key: str
) -> None:
    """The command's own path in this process (the one above runs it as a process)."""
    code, err = in_process_cli(*SHORT, *args, f"hydra.run.dir={tmp_path / 'bad'}")
    _assert_one_line(code, err, key)
    assert not (tmp_path / "bad" / "metrics.json").exists()


def test_the_contact_evaluator_against_the_full_loop_and_a_linear_policy() -> None:
    """rl.task=contact (here with a short settling and the exact-model inner loop, which the
    environment takes from the run's config): the oracle's cost is the cost (57) of the app's
    full loop with outer=lqr on the same seed, and a linear policy a = x - x_d has the gain
    (force_limit_N / force_scale) [1, -1] at every sample, scored against (27) as gain_errors
    scores it."""
    from test_suite_admittance import _full_loop

    from admittance_bench.metrics.admittance import gain_errors, quadratic_cost
    from admittance_bench.rl.checkpoint import MlpPolicy
    from admittance_bench.rl.contact_env import ContactEvaluator

    cfg = compose_config(["experiment=train_rl", "recorder=off", "rl.task=contact",
                          "rl.episode_samples=300", "rl.eval_seeds=[7]", "inner=computed_torque",
                          "experiment.full_stack.settle_s=0.1"])  # fmt: skip
    evaluate = ContactEvaluator(cfg)
    policy = MlpPolicy((np.array([[1.0, -1.0, 0.0, 0.0, 0.0]]),), (np.zeros(1),), {})
    (row,) = evaluate(policy)
    task = evaluate.env.dm_env.task
    assert task.k == 300 and task.seed == np.random.RandomState(7).randint(0, 2**31 - 1)
    full = _full_loop(task, ["outer=lqr"])
    oracle = quadratic_cost(full["x"], full["x_d"], full["force_N"] / task.loop.scale, 1.0, 1.0)
    assert evaluate.oracle[7] == pytest.approx(oracle, rel=1e-12)
    mine = task.episode_metrics()["cost"]
    assert row["cost_ratio"] == pytest.approx(mine / oracle, rel=1e-12)
    iota = np.tile(task.force_limit_N / task.loop.scale * np.array([1.0, -1.0]), (300, 1))
    time = np.arange(300) * task.period
    expected = gain_errors(time, iota, task.loop.gain_lqr[:300], task.eval_start_s)
    assert row["gain_rel_error_mean"] == pytest.approx(expected["gain_rel_error_mean"], rel=1e-12)


def test_a_contact_checkpoint_is_refused_by_outer_policy_in_one_line(tmp_path: Path) -> None:
    """A policy of rl.task=contact reads (x, x_d, force, x_r, time); outer=policy feeds chi."""
    from admittance_bench.errors import ConfigError
    from admittance_bench.rl import checkpoint as ckpt

    meta = {"observe": "none", "history": 2, "action_scale": 4.0, "task": "contact"}
    ckpt.save(tmp_path, ckpt.MlpPolicy((np.zeros((1, 2)),), (np.zeros(1),), meta))
    with pytest.raises(ConfigError, match=r"trained with rl.task='contact'") as err:
        ckpt.load(tmp_path)
    assert "\n" not in str(err.value)
    ckpt.save(
        tmp_path,
        ckpt.MlpPolicy((np.zeros((1, 2)),), (np.zeros(1),), {**meta, "task": "admittance"}),
    )
    assert ckpt.load(tmp_path).meta["task"] == "admittance"
