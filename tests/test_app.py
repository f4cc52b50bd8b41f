"""The Hydra application: composition, validation, short runs of every experiment, determinism."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hydra.errors import HydraException
from omegaconf.errors import OmegaConfBaseException

from admittance_bench.assets import config_dir, scene_path
from admittance_bench.config.build import instantiate
from admittance_bench.env.sim import load_model
from admittance_bench.errors import ConfigError
from admittance_bench.robot import RIGHT_ARM
from admittance_bench.run.app import run
from admittance_bench.run.compose import compose_config

# short horizons: every experiment in a few seconds
SHORT = [
    "recorder=off",
    "experiment.record_timings=false",
    "experiment.tracking.duration_s=1.0",
    "experiment.tracking.eval_start_s=0.5",
    "experiment.admittance.duration_s=3.0",
    "experiment.admittance.eval_start_s=1.0",
    "experiment.full_stack.duration_s=0.6",
    "experiment.full_stack.eval_start_s=0.3",
    "experiment.full_stack.settle_s=0.2",
]

TRACKING_KEYS = {
    "max_abs_error_rad", "rms_error_rad", "eval_start_s", "approx_error_mean",
    "approx_error_max_abs", "nodes_initial", "nodes_final", "nodes_added", "nodes_pruned",
    "controller_us_per_step",
}  # fmt: skip
LQR_KEYS = {"gain_final", "force_rms_N", "force_peak_abs_N", "force_final_abs_N", "cost"}
CRITIC_KEYS = LQR_KEYS | {"gain_rel_error_mean", "gain_rel_error_final", "gain_norm_rel_error_mean"}


def options(group: str) -> list[str]:
    return sorted(p.stem for p in (config_dir() / group).glob("*.yaml"))


@pytest.mark.parametrize(
    "group", ["scene", "env", "outer", "clik", "inner", "experiment", "recorder"]
)
def test_every_group_option_composes(group: str) -> None:
    for option in options(group):
        cfg = compose_config([f"{group}={option}"])
        assert cfg[group].name == option
    if group in ("outer", "inner"):  # custom needs its _target_ from the user
        cfg = compose_config([f"{group}=custom", f"{group}._target_=mylab.Ctrl"])
        assert cfg[group]._target_ == "mylab.Ctrl"


# custom needs its _target_, policy a checkpoint (tests/test_outer_policy.py)
@pytest.mark.parametrize("option", [o for o in options("outer") if o not in ("custom", "policy")])
def test_every_outer_controller_instantiates_and_acts(option: str) -> None:
    cfg = compose_config([f"outer={option}"])
    ctrl = instantiate(
        cfg.outer, "outer", env_model=lambda k: (np.array(0.93), np.array(-0.06)),
        S=1.0, R=1.0, G=0.98, period=0.01,
    )  # fmt: skip
    ctrl.reset(2, 0)
    f = ctrl.act(np.array([[0.0, 1.0], [0.1, 0.5]]), 0)
    assert f.shape == (2, 1) and np.isfinite(f).all()
    assert ctrl.admittance_gain(0).shape == (2, 1, 2)


@pytest.mark.parametrize("option", [o for o in options("inner") if o != "custom"])
def test_every_inner_controller_instantiates_and_acts(option: str) -> None:
    cfg = compose_config([f"inner={option}"])
    model = load_model(scene_path("scene.xml"))
    ctrl = instantiate(cfg.inner, "inner", nn_joints=[1], joints=list(RIGHT_ARM), model=model)
    ctrl.reset(2, 0)
    z = np.zeros((2, 7))
    tau = ctrl.torque(z, z, z + 0.1, z, z, z, 1e-3)
    assert tau.shape == (2, 7) and np.isfinite(tau).all()


def _check_keys(block: dict, keys: set[str]) -> None:
    missing = keys - set(block)
    assert not missing, f"missing metrics keys {missing}"


@pytest.mark.parametrize("experiment", ["tracking", "admittance", "full_stack"])
def test_short_run_writes_the_documented_files_and_keys(experiment: str, tmp_path: Path) -> None:
    cfg = compose_config([f"experiment={experiment}", *SHORT])
    metrics = run(cfg, tmp_path)
    on_disk = json.loads((tmp_path / "metrics.json").read_text())
    assert on_disk["status"] == "ok", on_disk["reason"]
    assert on_disk["experiment"] == experiment and on_disk["seed"] == 0
    assert (tmp_path / "table.md").read_text().strip()
    assert not (tmp_path / "recording.rrd").exists()  # recorder=off
    assert on_disk["metrics_version"] == 2
    if experiment in ("tracking", "full_stack"):
        assert {r: b["controller"] for r, b in on_disk["tracking"].items()} == {
            "baseline": "rbfnn", "proposed": "prbfnn"}  # fmt: skip
        for block in on_disk["tracking"].values():
            _check_keys(block, TRACKING_KEYS)
    if experiment in ("admittance", "full_stack"):
        assert {r: b["controller"] for r, b in on_disk["admittance"].items()} == {
            "baseline": "lqr", "proposed": "critic"}  # fmt: skip
        _check_keys(on_disk["admittance"]["baseline"], LQR_KEYS)
        _check_keys(on_disk["admittance"]["proposed"], CRITIC_KEYS)
    assert metrics["experiment"] == experiment


def test_same_seed_gives_identical_metrics(tmp_path: Path) -> None:
    overrides = ["experiment=admittance", *SHORT]
    run(compose_config(overrides), tmp_path / "a")
    run(compose_config(overrides), tmp_path / "b")
    run(compose_config([*overrides, "seed=1"]), tmp_path / "c")
    a, b, c = ((tmp_path / d / "metrics.json").read_bytes() for d in "abc")
    assert a == b
    assert a != c  # the critic's exploration noise depends on the seed


def test_lqr_gain_in_admittance_run_is_the_riccati_recursion(tmp_path: Path) -> None:
    """Independent check: the recorded LQR gain equals a hand loop of (25), (27) on eq. (76)."""
    run(compose_config(["experiment=admittance", *SHORT]), tmp_path)
    episode = np.load(tmp_path / "trajectories.npz")
    gain = episode["admittance/lqr/gain"]
    P = np.zeros((2, 2))
    Q = np.array([[1.0, -1.0], [-1.0, 1.0]])
    for k in range(gain.shape[0]):
        c = 0.15 * (np.sin(0.05 * k) + 1.1)
        A = np.diag([0.99 - 0.01 / c, 0.98])
        B = np.array([[-0.01 / c], [0.0]])
        K = -np.linalg.solve(1.0 + B.T @ P @ B, B.T @ P @ A)
        np.testing.assert_allclose(gain[k], K[0], rtol=1e-9, atol=1e-12)
        P = A.T @ P @ A + Q - A.T @ P @ B @ np.linalg.solve(1.0 + B.T @ P @ B, B.T @ P @ A)


@pytest.mark.parametrize(
    ("override", "needle"),
    [
        ("outer.forgetting=1.5", "outer.forgetting=1.5"),
        ("admittance.R=0", "admittance.R=0"),
        ("admittance.S=-1", "admittance.S=-1"),
        ("inner.gamma=1.0", "inner.gamma=1.0"),
        ("inner.prune_threshold=0", "inner.prune_threshold=0"),
        ("env.period_s=0.0015", "env.period_s=0.0015"),
        ("seed=-3", "seed=-3"),
    ],
)
def test_out_of_range_values_are_rejected_naming_the_key(
    override: str, needle: str, tmp_path: Path
) -> None:
    cfg = compose_config(["experiment=admittance", override])
    with pytest.raises(ConfigError) as err:
        run(cfg, tmp_path)
    message = str(err.value)
    assert needle in message and "allowed" in message and "\n" not in message
    assert not (tmp_path / "metrics.json").exists()


@pytest.mark.parametrize(
    "override",
    ["outer.forgtting=0.9", "outer.forgetting=abc", "outer=nope", "inner.width=abc",
     "outer.warmup=1.5", "outer.gain_max=[1]"],
)  # fmt: skip
def test_typos_and_wrong_types_fail_while_composing(override: str) -> None:
    with pytest.raises((HydraException, OmegaConfBaseException)):
        compose_config([override])


def test_a_parameter_that_defaults_to_none_is_typed() -> None:
    """``width: float | None`` is Optional[float] in the schema: null by default, a number
    converted as the constructor's annotation says, and a string fails (above)."""
    assert compose_config([]).inner.width is None
    width = compose_config(["inner.width=2"]).inner.width
    assert width == 2.0 and isinstance(width, float)
    assert compose_config(["outer.warmup=7"]).outer.warmup == 7


def test_a_users_controller_runs_by_target_from_the_command_line(tmp_path: Path) -> None:
    """The README's example: a class outside the package, chosen by _target_, in a subprocess."""
    import os
    import subprocess
    import sys

    repo = Path(__file__).resolve().parents[1]
    env = dict(os.environ, PYTHONPATH=str(repo / "experiments" / "custom_controller"))
    cmd = [
        sys.executable, "-m", "admittance_bench.cli", "experiment=admittance", "recorder=off",
        "outer=custom", "outer._target_=mylab.ProportionalAdmittance", "+outer.stiffness=0.3",
        "experiment.admittance.duration_s=2", "experiment.admittance.eval_start_s=1",
        f"hydra.run.dir={tmp_path}",
    ]  # fmt: skip
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["status"] == "ok"
    np.testing.assert_allclose(metrics["admittance"]["proposed"]["gain_final"], [-0.3, 0.3])


def test_a_users_inner_controller_runs_and_its_telemetry_is_recorded(tmp_path: Path) -> None:
    """The README's inner example (mylab.JointPD): K_p from telemetry() forms the true F's
    alpha-dot; without an estimate the F-hat series is NaN, without nodes the node count zero."""
    import sys

    from admittance_bench.run.tracking import tracking

    sys.path.insert(
        0, str(Path(__file__).resolve().parents[1] / "experiments" / "custom_controller")
    )
    try:
        cfg = compose_config([
            "experiment=tracking", "recorder=off", "experiment.record_timings=false",
            "experiment.tracking.duration_s=0.3", "experiment.tracking.eval_start_s=0.1",
            "inner=custom", "inner._target_=mylab.JointPD", "+inner.kp=300",
        ])  # fmt: skip
        ((block, episode),) = tracking([cfg], lambda _: None)
    finally:
        sys.path.pop(0)
    assert block["tracking"]["proposed"]["controller"] == "custom"
    assert block["tracking"]["proposed"]["nodes_initial"] == 0
    assert np.isnan(episode["tracking/custom/F_hat"]).all()
    assert not episode["tracking/custom/nodes"].any()
    assert np.isfinite(episode["tracking/custom/F"]).all() and episode["tracking/custom/F"].any()
