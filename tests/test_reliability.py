"""Reliability as a user meets it: bad input, unstable runs, interruption, resumption, determinism.

Driven through the command line (in a subprocess where the process matters: tracebacks, signals,
exit codes; in-process through ``cli.main`` or ``run`` where only the outcome does), with the
files of the run folder inspected afterwards.
"""

from __future__ import annotations

import datetime
import functools
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from hydra.errors import HydraException
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from omegaconf.errors import OmegaConfBaseException
from rerun.chunk import RrdReader

from admittance_bench import cli
from admittance_bench.errors import ConfigError
from admittance_bench.run.app import run
from admittance_bench.run.compose import compose_config

REPO = Path(__file__).resolve().parents[1]

# every experiment in about a second
QUICK = [
    "recorder=off",
    "experiment.record_timings=false",
    "experiment.tracking.duration_s=0.3",
    "experiment.tracking.eval_start_s=0.1",
    "experiment.admittance.duration_s=3.0",
    "experiment.admittance.eval_start_s=1.0",
]
# the admittance experiment's critic run against a gain that makes x_{k+1} = 61 x_k
UNSTABLE_GAIN = "outer.gain=[-1000.0,1000.0]"
# files a run may leave beside Hydra's .hydra/ (no job log: hydra/job_logging is none)
RUN_FILES = {"metrics.json", "table.md", "trajectories.npz", "recording.rrd"}


def cli_process(*args: str, cwd: Path, **kwargs) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "admittance_bench.cli", *args],
        cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs,
    )  # fmt: skip


def cli_run(*args: str, cwd: Path, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "admittance_bench.cli", *args],
        cwd=cwd, capture_output=True, text=True, timeout=timeout,
    )  # fmt: skip


def leftovers(run_dir: Path) -> set[str]:
    """What is in a run folder besides Hydra's record."""
    if not run_dir.exists():
        return set()
    return {p.name for p in run_dir.iterdir()} - {".hydra"}


def assert_one_line_error(code: int, stderr: str, *needles: str) -> None:
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert code == 2, stderr
    assert len(lines) == 1, stderr
    assert lines[0].startswith("admittance-bench: error: "), stderr
    assert "Traceback" not in stderr and "HYDRA_FULL_ERROR" not in stderr
    for needle in needles:
        assert needle in lines[0], lines[0]


# --- bad input ---------------------------------------------------------------------------------

BAD_INPUT = [
    # (overrides, what the line must name)
    (["outer.forgetting=1.5"], ["outer.forgetting=1.5", "0 < beta <= 1"]),
    (["outer.forgetting=0"], ["outer.forgetting=0", "0 < beta <= 1"]),
    (["admittance.R=0"], ["admittance.R=0", "R > 0"]),
    (["admittance.S=-1"], ["admittance.S=-1", "S >= 0"]),
    (["inner.gamma=1.0"], ["inner.gamma=1.0", "0 < gamma < 1"]),
    (["inner.prune_threshold=-0.1"], ["inner.prune_threshold=-0.1", "pi > 0"]),
    (["env.period_s=0"], ["env.period_s=0", "period > 0"]),
    (["env.period_s=0.0105"], ["env.period_s=0.0105", "whole multiple of scene.timestep_s"]),
    (["env.period_s=1e-300"], ["env.period_s=1e-300", "whole multiple of scene.timestep_s"]),
    (["scene.timestep_s=1e-320"], ["env.period_s=0.01", "scene.timestep_s=1e-320"]),
    (["seed=1.5"], ["seed=1.5", "integer >= 0"]),
    (["outer.forgetting=abc"], ["outer.forgetting=abc", "float"]),
    (["inner.nodes_initial=2.5"], ["inner.nodes_initial=2.5", "integer"]),
    (["outer.forgtting=0.9"], ["outer.forgtting=0.9", "no key 'forgtting' in outer"]),
    (["outer=nope"], ["outer=nope", "'critic'", "'lqr'"]),
    (["experiment=nope"], ["experiment=nope", "'tracking'"]),
    (["rerun=maybe"], ["rerun='maybe'", "true or false"]),
    (["experiment=full_stack", "scene.file=nope.xml"], ["scene.file='nope.xml'", "scene.xml"]),
    (["experiment=full_stack", "scene.keyframe=nope"], ["scene.keyframe='nope'", "home"]),
    (["experiment=full_stack", "scene.file=scene.xml"], ["scene.file='scene.xml'", "plugin"]),
    (["experiment=full_stack", "env=constant", "env.damping=-1"], ["env.damping=-1", ">= 0"]),
    (["env=constant", "env.stiffness=-2"], ["env.stiffness=-2", ">= 0"]),
    (["outer=fixed", "outer.gain=[1.0,2.0,3.0]"], ["outer='fixed'", "FixedController"]),
    (["inner.kp=abc"], ["inner='prbfnn'", "PrbfnnController"]),
    (["seed=0,1"], ["seed=0,1", "--multirun"]),
    (["outer.forgetting=["], ["outer.forgetting=[", "key=value"]),
    (["experiment.tracking.joint=left_s1"], ["experiment.tracking.joint='left_s1'", "right_s1"]),
    (["-m", "seed=0,1", "outer.forgetting=0.9,1.5"], ["outer.forgetting=1.5", "beta"]),
]


@pytest.mark.parametrize(
    ("overrides", "needles"), BAD_INPUT, ids=[" ".join(o) for o, _ in BAD_INPUT]
)
def test_bad_input_is_one_line_and_leaves_no_run_folder(
    overrides: list[str], needles: list[str], tmp_path: Path, in_process_cli
) -> None:
    code, err = in_process_cli(
        *overrides, f"hydra.run.dir={tmp_path / 'run'}", f"hydra.sweep.dir={tmp_path / 'sweep'}"
    )
    assert_one_line_error(code, err, *needles)
    assert not (tmp_path / "run").exists() and not (tmp_path / "sweep").exists()


def test_malformed_scene_file_is_one_line(tmp_path: Path, in_process_cli) -> None:
    scene = tmp_path / "broken.xml"
    scene.write_text("<mujoco><worldbody><body name='a'></worldbody></mujoco>")
    code, err = in_process_cli(
        "experiment=full_stack", f"scene.file={scene}", f"hydra.run.dir={tmp_path / 'run'}"
    )
    assert_one_line_error(code, err, f"scene.file='{scene}'", "XML")
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize(
    ("overrides", "needles"),
    [
        (["outer.forgtting=0.9"], ["outer.forgtting=0.9"]),  # Hydra's composition error
        (["admittance.R=-1"], ["admittance.R=-1", "R > 0"]),  # our range check
        (["experiment=full_stack", "env=constant", "env.damping=-1"], ["env.damping=-1"]),
    ],
)
def test_bad_input_in_a_process_has_no_traceback(
    overrides: list[str], needles: list[str], tmp_path: Path
) -> None:
    done = cli_run(*overrides, f"hydra.run.dir={tmp_path / 'run'}", cwd=tmp_path)
    assert_one_line_error(done.returncode, done.stderr, *needles)
    assert not (tmp_path / "run").exists()
    assert {p.name for p in tmp_path.iterdir()} == set()  # no outputs/, no log anywhere


def test_a_range_error_found_in_the_job_leaves_only_hydras_record(tmp_path: Path) -> None:
    """Past the pre-flight (``--config-name`` is left to Hydra), the job still says one line and
    writes nothing but .hydra/."""
    done = cli_run(
        "--config-name", "config", "admittance.R=0", f"hydra.run.dir={tmp_path / 'run'}",
        cwd=tmp_path,
    )  # fmt: skip
    assert_one_line_error(done.returncode, done.stderr, "admittance.R=0")
    assert leftovers(tmp_path / "run") == set()


def _value(draw_float: float) -> str:
    return repr(draw_float) if math.isfinite(draw_float) else str(draw_float)


ANY = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=32),
    st.sampled_from([0.0, 1.0, -1.0, 1e-12, 1e12]),
)


def mostly(valid: st.SearchStrategy) -> st.SearchStrategy:
    """Values of ``valid`` four times in five, any float (NaN, Inf, edges) otherwise."""
    return st.one_of(valid, valid, valid, valid, ANY)


def _runs_or_rejects(overrides: list[str], tmp_path: Path) -> str:
    """The property: compose + run either writes a finished run or fails in one named line."""
    try:
        cfg = compose_config(overrides)
    except (HydraException, OmegaConfBaseException):
        return "rejected by Hydra"
    try:
        metrics = run(cfg, tmp_path)
    except ConfigError as err:
        message = str(err)
        assert "\n" not in message and "allowed" in message, message
        keys = [o.split("=", 1)[0] for o in overrides]
        assert any(message.startswith(k) or k in message for k in keys), message
        assert leftovers(tmp_path) == set()
        return "rejected"
    on_disk = json.loads((tmp_path / "metrics.json").read_text())
    assert on_disk["status"] in ("ok", "diverged"), on_disk["reason"]
    assert metrics["status"] == on_disk["status"]
    for name in list(tmp_path.iterdir()):
        name.unlink()
    return on_disk["status"]


@pytest.mark.slow  # dozens of whole runs; the default run rejects the same keys (BAD_INPUT)
@settings(
    max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    beta=mostly(st.floats(1e-3, 1.0)), R=mostly(st.floats(1e-3, 1e3)),
    S=mostly(st.floats(0.0, 1e3)), G=mostly(st.floats(-1.5, 1.5)),
    period_steps=st.one_of(st.integers(5, 500), st.integers(5, 500), st.integers(-2, 800),
                           st.floats(0.0, 30.0)),
)  # fmt: skip
def test_admittance_inputs_run_or_are_rejected(beta, R, S, G, period_steps, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("adm")
    overrides = [
        "experiment=admittance", *QUICK, "experiment.admittance.duration_s=1.0",
        "experiment.admittance.eval_start_s=0.5", f"outer.forgetting={_value(beta)}",
        f"admittance.R={_value(R)}", f"admittance.S={_value(S)}", f"admittance.G={_value(G)}",
        f"env.period_s={_value(period_steps * 0.001)}",
    ]  # fmt: skip
    event(_runs_or_rejects(overrides, tmp))


@pytest.mark.slow  # dozens of whole runs; the default run rejects the same keys (BAD_INPUT)
@settings(
    max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    gamma=mostly(st.floats(1e-3, 0.999)), prune=mostly(st.floats(1e-4, 10.0)),
    nodes=st.one_of(st.integers(1, 300), st.integers(1, 300), st.integers(-3, 0),
                    st.floats(0.5, 3.0)),
)  # fmt: skip
def test_tracking_inputs_run_or_are_rejected(gamma, prune, nodes, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("trk")
    overrides = [
        "experiment=tracking", *QUICK, f"inner.gamma={_value(gamma)}",
        f"inner.prune_threshold={_value(prune)}", f"inner.nodes_initial={nodes}",
    ]  # fmt: skip
    event(_runs_or_rejects(overrides, tmp))


# --- unstable runs -----------------------------------------------------------------------------


def _recorded_until(path: Path, entity_prefix: str) -> float:
    """The last sim_time [s] logged under ``entity_prefix`` in a recording (it must be readable)."""
    last = -1.0
    for chunk in RrdReader(path).stream().to_chunks():
        if not chunk.entity_path.startswith(entity_prefix) or chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        if "sim_time" in batch.schema.names:
            times = batch.column("sim_time").to_pylist()
            last = max(last, max(t / datetime.timedelta(seconds=1) for t in times))
    return last


def test_unstable_admittance_run_stops_at_its_bound_with_step_time_and_partial_recording(
    tmp_path: Path,
) -> None:
    from admittance_bench.control.admittance import greedy_rollout
    from admittance_bench.env.presets import discrete_sequence
    from admittance_bench.run.admittance import desired_realizations, lqr_reference_gains

    cfg = compose_config(["experiment=admittance", *QUICK, "recorder=rerun", "outer=fixed",
                          "outer.gain=[-2.0,2.0]"])  # fmt: skip
    metrics = run(cfg, tmp_path)
    on_disk = json.loads((tmp_path / "metrics.json").read_text())
    assert on_disk["status"] == metrics["status"] == "diverged"
    at = on_disk["stopped_at"]
    assert at["part"] == "admittance" and at["episode"] == "admittance/fixed"
    # ground truth: the first sample whose force passes 100 x the LQR's peak on the same x_d
    # (at least 100 x |x_d(0)| = 100: the floor)
    samples = int(round(cfg.experiment.admittance.duration_s / 0.01))
    A_e, B_e = discrete_sequence(cfg.env, samples)
    x_d = desired_realizations(samples, 0.98, 1.0, [0], 50, True)[:, 0]
    _, f = greedy_rollout(A_e, B_e, x_d, np.tile([-2.0, 2.0], (samples, 1)), 0.0)
    _, f_lqr = greedy_rollout(A_e, B_e, x_d, lqr_reference_gains(A_e, B_e, 1, 1, 0.98), 0.0)
    bound = 100 * max(np.abs(f_lqr).max(), 1.0)
    assert at["step"] == int(np.flatnonzero(np.abs(f) > bound)[0]) > 10
    assert at["time_s"] == pytest.approx(at["step"] * 0.01)
    assert "bounds.force_N" in on_disk["reason"] and f"sample {at['step']}" in on_disk["reason"]
    episode = np.load(tmp_path / "trajectories.npz")
    assert episode["admittance/fixed/x"].shape == (at["step"],)  # every sample before the stop
    assert np.isfinite(episode["admittance/fixed/x"]).all()
    assert episode["admittance/lqr/x"].shape == (300,)  # the baseline finished before it
    assert on_disk["admittance"]["baseline"]["force_rms_N"] >= 0  # and its metrics are kept
    last = _recorded_until(tmp_path / "recording.rrd", "/admittance/fixed")
    assert last == pytest.approx((at["step"] - 1) * 0.01)


def test_joint_speed_beyond_the_limit_is_a_divergence(tmp_path: Path) -> None:
    """Ground truth from a free run: with a bound of half its peak speed, the run stops at the
    first step whose speed exceeds it, and records the free run's samples until then."""
    free_cfg = compose_config(["experiment=tracking", *QUICK])
    run(free_cfg, tmp_path / "free")
    q_free = np.load(tmp_path / "free" / "trajectories.npz")["tracking/rbfnn/q"]  # (T, 7)
    dt = float(free_cfg.scene.timestep_s)
    # implicitfast integrates q with the new velocity: |q(i+1) - q(i)| / dt is v after step i
    speed = np.abs(np.diff(q_free, axis=0)).max(axis=1) / dt  # (T-1,)
    limit = 0.5 * float(speed.max())
    first = int(np.flatnonzero(speed > limit)[0])
    run(compose_config(["experiment=tracking", *QUICK, f"scene.max_joint_speed_rad_s={limit!r}"]),
        tmp_path / "limited")  # fmt: skip
    on_disk = json.loads((tmp_path / "limited" / "metrics.json").read_text())
    assert on_disk["status"] == "diverged"
    assert "speed" in on_disk["reason"] and f"limit {limit:g} rad/s" in on_disk["reason"]
    at = on_disk["stopped_at"]
    assert at["episode"] == "tracking/rbfnn"
    assert 0 < at["step"] <= first  # the left arm (not recorded) may trip it first
    assert at["time_s"] == pytest.approx((at["step"] + 1) * dt)
    q = np.load(tmp_path / "limited" / "trajectories.npz")["tracking/rbfnn/q"]
    np.testing.assert_array_equal(q, q_free[: at["step"]])  # the check does not alter the run
    assert (speed[: at["step"] - 1] <= limit).all()


@pytest.mark.parametrize(
    ("limit", "reason"),
    [("1e12", "MuJoCo warning mjWARN_BADQACC"), ("20.0", "beyond the limit 20 rad/s")],
)
def test_a_too_coarse_physics_step_diverges(limit: str, reason: str, tmp_path: Path) -> None:
    """dt = 50 ms makes the arm's stiff loops unstable: the joint speed bound (default 20 rad/s)
    stops it first; without it, MuJoCo's bad-acceleration warning does."""
    cfg = compose_config([
        "experiment=tracking", *QUICK, "experiment.tracking.duration_s=2.0",
        "scene.timestep_s=0.05", "env.period_s=0.1", f"scene.max_joint_speed_rad_s={limit}",
    ])  # fmt: skip
    run(cfg, tmp_path)
    on_disk = json.loads((tmp_path / "metrics.json").read_text())
    assert on_disk["status"] == "diverged" and reason in on_disk["reason"], on_disk["reason"]
    at = on_disk["stopped_at"]
    assert at["time_s"] == pytest.approx((at["step"] + 1) * 0.05)
    time = np.load(tmp_path / "trajectories.npz")[f"{at['episode']}/time"]
    np.testing.assert_allclose(time, np.arange(at["step"]) * 0.05, atol=1e-12)


class BrokenAdmittance:
    """A user's outer controller with a bug that shows at sample ``fail_at``."""

    def __init__(self, fail_at: int = 50):
        self.fail_at = fail_at

    def reset(self, n_runs: int, seed: object) -> None:
        self.n = n_runs

    def admittance_gain(self, k: int) -> np.ndarray:
        return np.full((self.n, 1, 2), [0.3, -0.3])

    def act(self, chi: np.ndarray, k: int) -> np.ndarray:
        if k == self.fail_at:
            raise RuntimeError("bug in the user's controller")
        return np.einsum("bmn,bn->bm", self.admittance_gain(k), chi)

    def update(
        self, chi: np.ndarray, f: np.ndarray, chi_next: np.ndarray, k: int,
        learn: np.ndarray | None = None,
    ) -> None:  # fmt: skip
        pass


def test_a_bug_in_a_run_is_status_failed_with_its_partial_episode_and_is_raised(
    tmp_path: Path,
) -> None:
    cfg = compose_config(["experiment=admittance", *QUICK, "outer=custom",
                          "outer._target_=test_reliability.BrokenAdmittance"])  # fmt: skip
    with pytest.raises(RuntimeError, match="bug in the user's controller"):
        run(cfg, tmp_path)
    on_disk = json.loads((tmp_path / "metrics.json").read_text())
    assert on_disk["status"] == "failed"
    assert on_disk["reason"] == "admittance: RuntimeError: bug in the user's controller"
    assert on_disk["stopped_at"] == {
        "part": "admittance", "episode": "admittance/custom", "step": 50, "time_s": 0.5,
    }  # fmt: skip
    episode = np.load(tmp_path / "trajectories.npz")
    assert episode["admittance/custom/x"].shape == (50,)
    assert on_disk["admittance"]["baseline"]["controller"] == "lqr"  # the episode before it


FULL_STACK_QUICK = [
    "experiment=full_stack", *QUICK, "experiment.full_stack.duration_s=0.6",
    "experiment.full_stack.eval_start_s=0.3", "experiment.full_stack.settle_s=0.2",
]  # fmt: skip


def test_full_stack_stopped_by_a_bug_keeps_both_stacks_records(tmp_path: Path) -> None:
    broken = ["outer=custom", "outer._target_=test_reliability.BrokenAdmittance"]
    cfg = compose_config([*FULL_STACK_QUICK, *broken, "+outer.fail_at=20"])
    with pytest.raises(RuntimeError):
        run(cfg, tmp_path)
    on_disk = json.loads((tmp_path / "metrics.json").read_text())
    assert on_disk["status"] == "failed"
    assert on_disk["stopped_at"] == {
        "part": "full_stack", "episode": "full_stack/custom+prbfnn", "step": 20, "time_s": 0.21,
    }  # fmt: skip
    episode = np.load(tmp_path / "trajectories.npz")
    assert episode["full_stack/custom+prbfnn/x"].shape == (20,)
    assert episode["full_stack/lqr+rbfnn/x"].shape == (60,)  # the baseline stack finished
    assert set(on_disk["full_stack"]["admittance"]) == {"baseline"}  # its metrics are kept


def test_full_stack_joint_speed_bound(tmp_path: Path) -> None:
    """Default 20 rad/s: the quick full stack runs ok; at 6.9 rad/s the wrist's kick as the
    interaction starts (7.0 rad/s measured) stops it in its second outer sample."""
    run(compose_config(FULL_STACK_QUICK), tmp_path / "default")
    assert json.loads((tmp_path / "default" / "metrics.json").read_text())["status"] == "ok"
    run(compose_config([*FULL_STACK_QUICK, "scene.max_joint_speed_rad_s=6.9"]), tmp_path / "low")
    on_disk = json.loads((tmp_path / "low" / "metrics.json").read_text())
    assert on_disk["status"] == "diverged" and "beyond the limit 6.9 rad/s" in on_disk["reason"]
    at = on_disk["stopped_at"]
    assert at["episode"] == "full_stack/lqr+rbfnn" and at["time_s"] == pytest.approx(
        (at["step"] + 1) * 0.01
    )
    default = np.load(tmp_path / "default" / "trajectories.npz")["full_stack/lqr+rbfnn/q"]
    low = np.load(tmp_path / "low" / "trajectories.npz")["full_stack/lqr+rbfnn/q"]
    np.testing.assert_array_equal(low, default[: at["step"]])  # the same run until the stop


def test_multirun_continues_past_a_diverged_run_and_the_report_lists_it_apart(
    tmp_path: Path,
) -> None:
    from admittance_bench.report.cli import main as report_main

    sweep = tmp_path / "sweep"
    done = cli_run(
        "-m", "experiment=admittance", *QUICK, "outer=fixed",
        f"outer.gain=[0.35,-0.53],{UNSTABLE_GAIN.split('=', 1)[1]}", f"hydra.sweep.dir={sweep}",
        cwd=tmp_path,
    )  # fmt: skip
    assert done.returncode == 1, done.stderr  # a run not ok: told, but every run ran
    assert "1 of 2 runs not ok (diverged)" in done.stderr
    first, second = (json.loads((sweep / d / "metrics.json").read_text()) for d in "01")
    assert first["status"] == "ok" and second["status"] == "diverged"
    assert leftovers(sweep / "1") == {"metrics.json", "table.md", "trajectories.npz"}
    assert (
        report_main([str(sweep), "--out", str(tmp_path / "report"), "--no-plots", "--quiet"]) == 0
    )
    failed = (tmp_path / "report" / "failed_runs.csv").read_text()
    assert "diverged" in failed and str(sweep / "1") in failed and str(sweep / "0") not in failed
    assert "## Failed runs" in (tmp_path / "report" / "report.md").read_text()


# --- interruption ------------------------------------------------------------------------------


def _wait_for(proc: subprocess.Popen, needle: str, timeout: float = 60.0) -> list[str]:
    """Read stderr lines until one contains ``needle`` (the process is killed after timeout)."""
    timer = threading.Timer(timeout, proc.kill)
    timer.start()
    seen = []
    try:
        assert proc.stderr is not None
        for line in proc.stderr:
            seen.append(line)
            if needle in line:
                return seen
    finally:
        timer.cancel()
    raise AssertionError(f"{needle!r} never printed: {''.join(seen)}")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_interrupted_run_leaves_a_readable_recording_and_says_interrupted(
    sig: signal.Signals, tmp_path: Path
) -> None:
    run_dir = tmp_path / "run"
    proc = cli_process(
        "experiment=tracking", "experiment.tracking.duration_s=120",
        "experiment.record_timings=false", f"hydra.run.dir={run_dir}", cwd=tmp_path,
    )  # fmt: skip
    _wait_for(proc, "tracking: rbfnn 5.0/120.0 s")  # it is stepping
    proc.send_signal(sig)
    _wait_for(proc, "tracking: interrupted")  # it writes its files now (about a second)
    proc.send_signal(sig)  # impatient: a second signal waits until the files are complete
    _, rest = proc.communicate(timeout=120)
    assert f"{sig.name} received: stopping once the files are written" in rest
    assert proc.returncode == 128 + sig, rest
    assert "Traceback" not in rest and f"interrupted ({sig.name})" in rest
    assert leftovers(run_dir) == RUN_FILES  # no temp file left beside them
    metrics = json.loads((run_dir / "metrics.json").read_text())
    assert metrics["status"] == "interrupted" and sig.name in metrics["reason"]
    at = metrics["stopped_at"]
    assert at["episode"] == "tracking/rbfnn" and 4999 <= at["step"] < 120_000  # after 5 s
    rows = np.load(run_dir / "trajectories.npz")["tracking/rbfnn/time"]
    assert rows.shape == (at["step"],)  # every step before the signal
    assert rows[-1] == pytest.approx((at["step"] - 1) * 0.001)
    assert rows[-1] < at["time_s"] <= rows[-1] + 0.0025
    assert _recorded_until(run_dir / "recording.rrd", "/tracking/rbfnn") == pytest.approx(
        rows[-1], abs=1e-6
    )


def test_a_hard_killed_run_is_reported_missing_and_finished_by_the_same_command(
    tmp_path: Path,
) -> None:
    from admittance_bench.report.cli import main as report_main

    sweep = tmp_path / "sweep"
    args = ("-m", "hydra/launcher=basic", "experiment=tracking", "seed=0,1",
            "experiment.tracking.duration_s=4", "experiment.tracking.eval_start_s=2",
            "experiment.record_timings=false",
            f"hydra.sweep.dir={sweep}")  # fmt: skip
    proc = cli_process(*args, cwd=tmp_path)
    _wait_for(proc, "wrote")  # job 0 is complete
    _wait_for(proc, "tracking: rbfnn 2.0/4.0 s")  # job 1 is stepping (2 s and prbfnn to go)
    proc.kill()  # SIGKILL: no handler runs, nothing more is written
    proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    assert leftovers(sweep / "0") == RUN_FILES
    assert leftovers(sweep / "1") == set()  # no metrics.json, no half-written file (.hydra aside)
    out = tmp_path / "report"
    assert report_main([str(sweep), "--out", str(out), "--no-plots", "--quiet"]) == 0
    failed = (out / "failed_runs.csv").read_text()
    assert str(sweep / "1") in failed and "missing" in failed and str(sweep / "0") not in failed
    done = cli_run(*args, cwd=tmp_path)  # the same command: job 0 is skipped, job 1 runs
    assert done.returncode == 0, done.stderr
    assert f"skipped {sweep / '0'}" in done.stderr
    assert json.loads((sweep / "1" / "metrics.json").read_text())["status"] == "ok"
    assert leftovers(sweep / "1") == RUN_FILES


# --- resumption --------------------------------------------------------------------------------


def test_rerunning_a_multirun_skips_the_runs_that_ended_ok(tmp_path: Path) -> None:
    sweep = tmp_path / "sweep"
    args = ["-m", "experiment=admittance", *QUICK, "seed=0,1", f"hydra.sweep.dir={sweep}"]
    first = cli_run(*args, cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    files = {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in sweep.glob("*/metrics.json")}
    assert len(files) == 2
    hashes = {json.loads(b)["config_hash"] for _, b in files.values()}
    assert len(hashes) == 2  # the seed is part of the config
    second = cli_run(*args, cwd=tmp_path)
    assert second.returncode == 0, second.stderr
    assert second.stderr.count("skipped") == 2, second.stderr
    assert {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in files} == files


def test_resume_reruns_interrupted_failed_and_changed_runs_and_rerun_true(tmp_path: Path) -> None:
    overrides = ["experiment=admittance", *QUICK]
    first = run(compose_config(overrides), tmp_path)
    stamp = (tmp_path / "metrics.json").stat().st_mtime_ns
    assert run(compose_config(overrides), tmp_path) == first  # skipped: the file is untouched
    assert (tmp_path / "metrics.json").stat().st_mtime_ns == stamp
    rerun = run(compose_config([*overrides, "rerun=true"]), tmp_path)
    assert (tmp_path / "metrics.json").stat().st_mtime_ns != stamp
    assert rerun == first  # rerun is not part of the config's hash, and the run is deterministic
    for status in ("interrupted", "failed", "diverged"):
        metrics = json.loads((tmp_path / "metrics.json").read_text())
        (tmp_path / "metrics.json").write_text(json.dumps({**metrics, "status": status}))
        assert run(compose_config(overrides), tmp_path)["status"] == "ok"
    stamp = (tmp_path / "metrics.json").stat().st_mtime_ns
    changed = run(compose_config([*overrides, "admittance.R=2.0"]), tmp_path)
    assert (tmp_path / "metrics.json").stat().st_mtime_ns != stamp
    assert changed["config_hash"] != first["config_hash"]


# --- determinism -------------------------------------------------------------------------------


def test_same_config_and_seed_give_identical_metrics_in_one_process_and_in_two(
    tmp_path: Path,
) -> None:
    overrides = [
        "experiment=paper", *QUICK, "experiment.full_stack.duration_s=0.3",
        "experiment.full_stack.eval_start_s=0.1", "experiment.full_stack.settle_s=0.1",
    ]  # fmt: skip
    run(compose_config(overrides), tmp_path / "a")
    run(compose_config(overrides), tmp_path / "b")
    procs = [cli_process(*overrides, f"hydra.run.dir={tmp_path / d}", cwd=tmp_path) for d in "cd"]
    for proc in procs:
        _, err = proc.communicate(timeout=180)
        assert proc.returncode == 0, err
    texts = [(tmp_path / d / "metrics.json").read_bytes() for d in "abcd"]
    assert texts[0] == texts[1] == texts[2] == texts[3]
    metrics = json.loads(texts[0])
    assert metrics["status"] == "ok"
    assert metrics["tracking"]["proposed"]["controller_us_per_step"] is None  # no timing


# --- entry points, folders, resources, launchers (the real `admittance-bench` command) --------

COMMAND = str(Path(sys.executable).with_name("admittance-bench"))


def command(*args: str, cwd: Path, timeout: float = 120, **kwargs) -> subprocess.CompletedProcess:
    """``admittance-bench ARGS`` as a user runs it (the installed console script)."""
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    return subprocess.run(
        [COMMAND, *args], cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env,
        **kwargs,
    )  # fmt: skip


def tree(root: Path) -> dict[str, bytes | None]:
    """Every path under ``root`` with a file's bytes (None for a folder)."""
    return {
        str(p.relative_to(root)): (p.read_bytes() if p.is_file() else None)
        for p in sorted(root.rglob("*"))
    }


QUICK_TRACKING = [*QUICK, "experiment=tracking"]
ENTRY_POINT_ERRORS = [
    # (arguments, what the one line must name); none may leave anything behind
    (["hydra.run.dir=afile/run", *QUICK_TRACKING], ["hydra.run.dir=afile/run", "is a file"]),
    (["hydra.run.dir=/proc/admittance-bench", *QUICK_TRACKING],
     ["hydra.run.dir=/proc/admittance-bench", "cannot be written"]),
    (["-m", "hydra.sweep.dir=afile/sweep", "seed=0,1", *QUICK_TRACKING],
     ["hydra.sweep.dir=afile/sweep"]),
    (["experiment=tracking", "experiment.tracking.duration_s=1e7"],
     ["experiment.tracking.duration_s=10000000.0", "GiB of series", "GiB is available"]),
    (["outer.forgetting=1e-320"], ["outer.forgetting=1e-320", "allowed is"]),
    (["clik.gain=1e300"], ["clik.gain=1e+300", "[1e-12, 1e+12]"]),
    (["env=constant", "env.damping_amplitude=nan"], ["env.damping_amplitude=nan", "finite"]),
    (["outer=critic_schema"], ["outer=critic_schema", "no such option", "'critic'"]),
    (["~seed"], ["~seed is invalid", "seed=VALUE"]),
    (["inner@baseline_inner=critic"], ["inner@baseline_inner=critic", "'rbfnn'"]),
    (["-m", "hydra.launcher.n_jobs=0", "seed=0,1"], ["hydra.launcher.n_jobs=0", "-1 for every"]),
    (["-m", "hydra/launcher=joblib", "hydra.launcher.n_jobs=1.5", "seed=0,1"],
     ["hydra.launcher.n_jobs=1.5"]),
    (["-m", "hydra/launcher=submitit_local", "hydra.launcher.timeout_min=-5", "seed=0,1"],
     ["hydra.launcher.timeout_min=-5", "a time > 0 [min]"]),
    (["-m", "seed=0", "--cfg", "job"], ["-m --cfg is invalid"]),
]  # fmt: skip


@pytest.mark.parametrize(("args", "needles"), ENTRY_POINT_ERRORS, ids=lambda a: " ".join(a)[:60])
def test_bad_input_at_every_entry_is_one_line_and_leaves_nothing(
    args: list[str], needles: list[str], tmp_path: Path
) -> None:
    (tmp_path / "afile").write_text("a file, not a folder\n")
    before = tree(tmp_path)
    done = command(*args, cwd=tmp_path)
    assert_one_line_error(done.returncode, done.stderr, *needles)
    assert done.stderr.count(needles[0]) == 1, done.stderr  # said once, not repeated by Hydra
    assert tree(tmp_path) == before  # no folder, the file untouched
    assert not Path("/proc/admittance-bench").exists()


@pytest.mark.skipif(shutil.which("sbatch") is not None, reason="SLURM is installed here")
def test_slurm_launcher_without_slurm_is_one_line(tmp_path: Path) -> None:
    done = command("-m", "hydra/launcher=submitit_slurm", "seed=0,1", *QUICK, cwd=tmp_path)
    assert_one_line_error(
        done.returncode, done.stderr, "hydra/launcher=submitit_slurm", "sbatch is not on PATH"
    )
    assert tree(tmp_path) == {}


def test_help_and_info_name_the_command_and_no_internal_option(tmp_path: Path) -> None:
    helped = command("--help", cwd=tmp_path)
    assert helped.returncode == 0 and helped.stdout.startswith("admittance-bench: ")
    groups = helped.stdout.split("Config groups (GROUP=OPTION):")[1].split("Every key")[0]
    assert "outer: critic, critic_bank, custom, fixed, identified, lqr, policy\n" in groups
    assert "_schema" not in groups and "cli" not in helped.stdout.split("\n")[0]
    info = command("--info", "plugins", cwd=tmp_path)
    launchers = info.stdout.split("Launcher:")[1].split("Sweeper:")[0].split()
    assert launchers.count("BatchedLauncher") == 1 and "JoblibLauncher" in launchers
    piped = subprocess.run(f"'{COMMAND}' --help | head -1", shell=True, cwd=tmp_path,
                           capture_output=True, text=True, timeout=60)  # fmt: skip
    assert "Traceback" not in piped.stderr and "BrokenPipe" not in piped.stderr


@pytest.mark.parametrize("experiment", ["tracking", "admittance"])
def test_the_memory_estimate_is_the_series_a_run_writes(experiment: str, tmp_path: Path) -> None:
    """Ground truth: the bytes of the episode's arrays in trajectories.npz."""
    from admittance_bench.run.resources import check_memory, series_bytes

    cfg = compose_config([*QUICK, f"experiment={experiment}"])
    run(cfg, tmp_path)
    with np.load(tmp_path / "trajectories.npz") as saved:
        written = sum(saved[name].nbytes for name in saved.files)
    assert series_bytes(cfg) == {experiment: written}
    check_memory(cfg, available=written)  # fits exactly
    with pytest.raises(ConfigError, match=rf"experiment\.{experiment}\.duration_s=.* is invalid"):
        check_memory(cfg, available=written - 1)


def test_n_jobs_minus_one_is_every_core(tmp_path: Path) -> None:
    from admittance_bench.launch.batched_launcher import BatchedLauncher
    from admittance_bench.launch.launcher_checks import cores

    assert BatchedLauncher(n_jobs=-1).n_jobs == cores()
    done = command("-m", "hydra.launcher.n_jobs=-1", "seed=0,1", "experiment=admittance", *QUICK,
                   f"hydra.sweep.dir={tmp_path / 'sweep'}", cwd=tmp_path, timeout=240)  # fmt: skip
    assert done.returncode == 0, done.stderr
    for job in ("0", "1"):
        assert json.loads((tmp_path / "sweep" / job / "metrics.json").read_text())["status"] == "ok"


def test_a_second_process_on_the_same_run_folder_refuses_in_one_line(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    args = [*QUICK_TRACKING, "experiment.tracking.duration_s=20.0", f"hydra.run.dir={run_dir}"]
    first = subprocess.Popen([COMMAND, *args], cwd=tmp_path, stderr=subprocess.PIPE, text=True)
    try:
        _wait_for(first, "tracking: tracking ...")
        record = tree(run_dir)
        second = command(*args, cwd=tmp_path)
        assert_one_line_error(
            second.returncode, second.stderr, f"hydra.run.dir={run_dir}", "another admittance"
        )
        assert tree(run_dir) == record  # the first run's record untouched
    finally:
        first.send_signal(signal.SIGINT)
        first.communicate(timeout=120)
    assert json.loads((run_dir / "metrics.json").read_text())["status"] == "interrupted"
    again = command(*QUICK_TRACKING, f"hydra.run.dir={run_dir}", cwd=tmp_path)
    assert again.returncode == 0, again.stderr  # the lock ends with its process


@pytest.mark.parametrize(
    ("launcher", "to_group", "sig"),
    [("joblib", False, signal.SIGTERM), ("joblib", True, signal.SIGINT),
     ("batched", False, signal.SIGTERM)],
    ids=["joblib-SIGTERM-parent", "joblib-ctrl-c-group", "batched-n_jobs=2-SIGTERM"],
)  # fmt: skip
def test_a_signal_in_a_sweep_of_worker_processes_ends_every_run_interrupted(
    launcher: str, to_group: bool, sig: signal.Signals, tmp_path: Path
) -> None:
    sweep = tmp_path / "sweep"
    args = ["-m", f"hydra/launcher={launcher}", "seed=0,1", *QUICK_TRACKING,
            "experiment.tracking.duration_s=30.0", f"hydra.sweep.dir={sweep}"]  # fmt: skip
    if launcher == "batched":
        args.append("hydra.launcher.n_jobs=2")
    proc = subprocess.Popen([COMMAND, *args], cwd=tmp_path, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)  # fmt: skip
    seen = _wait_for(proc, "tracking: tracking ...", timeout=120)
    if not any("tracking: tracking ..." in line for line in seen[:-1]):
        _wait_for(proc, "tracking: tracking ...", timeout=120)  # both workers in their runs
    time.sleep(2.0)  # and past the line: a signal between the line and the part's start is lost
    if to_group:
        os.killpg(proc.pid, sig)  # what Ctrl-C in a terminal does
    else:
        proc.send_signal(sig)
    _, err = proc.communicate(timeout=180)
    assert proc.returncode == 128 + sig, err
    assert "Traceback" not in err, err
    for job in ("0", "1"):
        metrics = json.loads((sweep / job / "metrics.json").read_text())
        assert metrics["status"] == "interrupted", metrics["reason"]
        assert metrics["stopped_at"]["part"] == "tracking"
        files = {p.name for p in (sweep / job).iterdir()}
        assert {"metrics.json", "table.md"} <= files <= RUN_FILES | {".hydra"}  # no temp file
        if (metrics["stopped_at"].get("step") or 0) > 0:  # stopped while stepping
            assert "trajectories.npz" in files


def test_a_sigterm_in_a_submitit_local_sweep_ends_every_run_interrupted(tmp_path: Path) -> None:
    """submitit's local jobs print to their own logs: wait there until both runs are stepping."""
    sweep = tmp_path / "sweep"
    args = ["-m", "hydra/launcher=submitit_local", "seed=0,1", *QUICK_TRACKING,
            "experiment.tracking.duration_s=30.0", f"hydra.sweep.dir={sweep}"]  # fmt: skip
    proc = subprocess.Popen([COMMAND, *args], cwd=tmp_path, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)  # fmt: skip

    def stepping() -> int:
        logs = (sweep / ".submitit").glob("*/*_log.err")
        return sum("tracking: tracking ..." in log.read_text(errors="replace") for log in logs)

    deadline = time.monotonic() + 180
    while stepping() < 2:
        assert proc.poll() is None and time.monotonic() < deadline, "the jobs did not start"
        time.sleep(0.5)
    time.sleep(2.0)  # past the line: both runs are stepping
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=180)
    assert proc.returncode == 128 + signal.SIGTERM, err
    for job in ("0", "1"):
        metrics = json.loads((sweep / job / "metrics.json").read_text())
        assert metrics["status"] == "interrupted", metrics["reason"]
        assert metrics["stopped_at"]["part"] == "tracking"
        files = {p.name for p in (sweep / job).iterdir()}
        assert {"metrics.json", "table.md"} <= files <= RUN_FILES | {".hydra"}  # no temp file


# --- every key of every group, the launchers' and the suite's arguments (hypothesis) ------------

PROPERTY_BASE = [*QUICK, "experiment=admittance"]  # a value the pre-check accepts runs in ~1 s
GROUP_OPTIONS = {
    "outer": ["critic", "fixed", "identified", "lqr"],
    "inner": ["computed_torque", "pd", "prbfnn", "rbfnn"],
    "clik": ["dls", "transpose"],
    "env": ["constant", "paper", "slow"],
    "scene": ["contact", "free"],
    "recorder": ["off", "rerun"],
}
# bad for any key: not finite, subnormal, beyond 1e12, the wrong type, an empty list
BAD_VALUES = ["nan", "inf", "-inf", "1e-320", "1e300", "-1e300", "abc", "[]", "[nan]"]


def _leaf_keys(node: object, prefix: str) -> list[str]:
    from omegaconf import DictConfig

    assert isinstance(node, DictConfig)
    keys = []
    for key in node:
        child = node._get_node(key)
        if isinstance(child, DictConfig):
            keys += _leaf_keys(child, f"{prefix}{key}.")
        elif str(key) not in ("_target_", "name"):
            keys.append(f"{prefix}{key}")
    return keys


@functools.cache
def _every_key() -> list[tuple[tuple[str, ...], str]]:
    """(overrides that make the key exist, key) for every key of every group's options, the
    experiment's, the top level's, and every key of every launcher (with -m). Composed when the
    property test draws its first key (st.deferred), not when the module is collected: every
    worker collects the module, one runs the test."""
    from hydra import compose, initialize_config_dir

    from admittance_bench.config.schema import register_schemas

    out: list[tuple[tuple[str, ...], str]] = []
    base = compose_config(PROPERTY_BASE)
    out += [((), k) for k in _leaf_keys(base, "") if not k.startswith(tuple(GROUP_OPTIONS))]
    for group, options in GROUP_OPTIONS.items():
        for option in options:
            cfg = compose_config([*PROPERTY_BASE, f"{group}={option}"])
            out += [((f"{group}={option}",), k) for k in _leaf_keys(cfg[group], f"{group}.")]
    register_schemas()
    with initialize_config_dir(str(cli.config_dir()), version_base="1.3"):
        for launcher in ("batched", "joblib", "submitit_local", "submitit_slurm"):
            choice = f"hydra/launcher={launcher}"
            hydra_cfg = compose("config", overrides=[choice], return_hydra_config=True)
            node = hydra_cfg.hydra.launcher
            checked = [k for k, _, _ in LAUNCHER_RULES[launcher]]  # the free strings aside
            out += [(("-m", choice), f"hydra.launcher.{k}") for k in node if k in checked]
    return sorted(set(out))


from admittance_bench.launch.launcher_checks import RULES as LAUNCHER_RULES  # noqa: E402


@settings(max_examples=25, deadline=None, suppress_health_check=list(HealthCheck))
@given(key=st.deferred(lambda: st.sampled_from(_every_key())), value=st.sampled_from(BAD_VALUES))
def test_a_bad_value_of_any_key_runs_to_a_status_or_is_rejected_in_one_line(
    key: tuple[tuple[str, ...], str], value: str, tmp_path_factory: pytest.TempPathFactory
) -> None:
    """The pre-check (in-process, as the command calls it) rejects in one line naming the key;
    a value it accepts runs to one of the four statuses."""
    from admittance_bench.launch import preflight

    setup, name = key
    multirun = setup[:1] == ("-m",)
    overrides = [*(setup[1:] if multirun else setup), *PROPERTY_BASE, f"{name}={value}"]
    argv = ["-m", *overrides, "seed=0"] if multirun else overrides
    event(name.split(".")[0])
    try:
        preflight.check_command_line(argv)
    except ConfigError as err:
        line = str(err)
    except (HydraException, OmegaConfBaseException) as err:
        line = preflight.one_line(err, overrides)
    else:
        if multirun:  # the launcher accepted it: its runs are the launcher's to run
            pytest.fail(f"{name}={value} passed the pre-check of a launcher")
        metrics = run(compose_config(overrides), tmp_path_factory.mktemp("run"))
        assert metrics["status"] in ("ok", "diverged", "interrupted", "failed")
        return
    assert "\n" not in line and "Traceback" not in line, line
    # the key, its group's option (a class rejecting it), or a launcher the machine lacks
    assert name in line or f"{name.split('.')[0]}=" in line or (setup[-1:] and setup[-1] in line), (
        line
    )


SUITE_BAD = {
    "random": [-1, 2**32, 1.5, "x", True],
    "time_limit": [0.0, -1.0, float("nan"), "x"],
    "init_noise_rad": [-1.0, float("nan"), float("inf")],
    "overrides": ["seed=1", [1], ["nope=1"], ["outer.forgetting=1e-320"]],
    "env": ["nope", 3],
    "cost_scale": [0.0, -1.0, float("nan")],
    "error_scale_rad": [0.0, -1.0, float("nan")],
    "control_timestep": [0.0, 0.0015, float("nan"), -1.0],
    "n_sub_steps": [0, 1.5, -2],
}


@st.composite
def suite_call(draw: st.DrawFn) -> tuple[str, dict, dict, str]:
    argument = draw(st.sampled_from(sorted(SUITE_BAD)))
    value = draw(st.sampled_from(SUITE_BAD[argument]))
    task = draw(st.sampled_from(
        ["contact"] if argument in ("env", "cost_scale") else
        ["tracking"] if argument == "error_scale_rad" else ["tracking", "contact", "contact_slow"]
    ))  # fmt: skip
    if argument in ("control_timestep", "n_sub_steps"):
        return task, {"time_limit": 0.05}, {argument: value}, argument
    return task, {argument: value}, {}, argument


@settings(max_examples=10, deadline=None, suppress_health_check=list(HealthCheck))
@given(call=suite_call())
def test_a_bad_suite_argument_is_rejected_in_one_line_naming_it(call) -> None:
    from admittance_bench import suite

    task, kwargs, env_kwargs, argument = call
    event(argument)
    with pytest.raises(ConfigError) as err:
        suite.load(task, kwargs, env_kwargs)
    line = str(err.value)
    assert "\n" not in line and "is invalid" in line, line
    names = {"overrides": ("overrides",)}.get(argument, (argument,))
    assert any(n in line for n in names), line


def test_the_memory_estimate_counts_the_series_the_loops_allocate() -> None:
    """Ground truth: the series tables of the loops themselves, plus gain_lqr (2) per stack."""
    import math

    from admittance_bench.config.parts import PARTS
    from admittance_bench.run import full_stack, interaction, resources

    def width(series: dict[str, tuple[int, ...]]) -> int:
        return sum(math.prod(shape) for shape in series.values()) + 2

    assert PARTS["full_stack"].series == width(full_stack.SERIES) + 3  # + its 3 replays
    assert PARTS["press3d"].series == PARTS["wipe"].series == width(interaction.SERIES)
    ideal = compose_config([*QUICK, "experiment=tracking"])
    noisy = compose_config([*QUICK, "experiment=tracking", "sensor.noise_std_N=0.1"])
    rows = ideal.experiment.tracking.duration_s / ideal.scene.timestep_s
    extra = resources.series_bytes(noisy)["tracking"] - resources.series_bytes(ideal)["tracking"]
    assert extra == rows * 3 * 8 * 2  # force_measured_N (3,) in both stacks
    for task in ("press3d", "wipe"):
        cfg = compose_config([*QUICK, f"experiment={task}"])
        samples = cfg.experiment[task].duration_s / cfg.env.period_s
        assert resources.series_bytes(cfg) == {task: samples * width(interaction.SERIES) * 8 * 2}
