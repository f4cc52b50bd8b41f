"""The seven-joint tasks press3d and wipe: contact along the configured normal, the pose held,
the exact baseline tracks, B rows equal B single runs bit for bit, one-line config errors."""

from __future__ import annotations

import numpy as np
import pytest
from test_batched import assert_same_outcome, quiet

from admittance_bench.errors import ConfigError
from admittance_bench.report.runs import controller_view
from admittance_bench.run.compose import compose_config
from admittance_bench.run.interaction import interaction
from admittance_bench.run.surface_task import path_offset, surface_normal, tangents

BASELINES = ["inner=pd", "inner@baseline_inner=computed_torque"]


def short(task: str, *extra: str) -> list[str]:
    at = f"experiment.{task}."
    return [
        f"experiment={task}", "recorder=off", "experiment.record_timings=false",
        at + "settle_s=0.2", at + "duration_s=1.2", at + "eval_start_s=0.6", *BASELINES, *extra,
    ]  # fmt: skip


def _run(task: str, *extra: str) -> tuple[dict, dict]:
    (result,) = interaction(task, [compose_config(short(task, *extra))], quiet)
    assert not isinstance(result, BaseException), result
    return controller_view(result[0])[task], result[1]


@pytest.mark.parametrize("surface", ["table", "wall"])
def test_press3d_presses_along_the_normal_with_the_pose_held(surface: str) -> None:
    block, series = _run("press3d", f"experiment.press3d.surface={surface}",
                         "experiment.press3d.tilt_deg=15")  # fmt: skip
    label = "press3d/lqr+computed_torque"
    n = surface_normal(surface, 15.0)
    assert np.allclose(series[f"{label}/surface_normal"], n)
    force = series[f"{label}/force_vec_N"]  # the force on the hand: along +n (pushes it out)
    touching = series[f"{label}/force_N"] < 0
    assert touching[len(touching) // 2 :].all()
    assert np.allclose(np.cross(force[touching], n), 0.0, atol=1e-9)
    assert (force[touching] @ n > 0).all()
    # computed torque tracks the CLIK reference on every joint; the hand keeps its orientation
    ct = block["tracking"]["computed_torque"]
    assert ct["max_abs_error_rad"] < 1e-3 and len(ct["rms_error_rad_per_joint"]) == 7
    assert series[f"{label}/orientation_error_rad"].max() < 1e-3
    task = block["task"]["lqr+computed_torque"]
    assert task["path_error_rms_m"] < 1e-3 and task["contact_loss_fraction"] == 0.0
    assert task["force_mean_N"] < 0
    # the depth along the normal is the penetration the plugin reports
    x = series[f"{label}/x"]
    assert np.all(np.isfinite(x)) and x.max() < 0.06


def test_rows_equal_single_runs_bit_for_bit() -> None:
    for task, sensor in (("press3d", "sensor=ideal"), ("wipe", "sensor.noise_std_N=0.5")):
        extras = [
            ["seed=0"],
            ["seed=1", "outer.noise_std=0.5"],
            ["seed=2", "inner.kv=[3,4,3,3,2,2,1]"],
        ]
        cfgs = [compose_config(short(task, sensor, *e)) for e in extras]
        batched = interaction(task, cfgs, quiet)
        for cfg, result in zip(cfgs, batched, strict=True):
            (single,) = interaction(task, [cfg], quiet)
            assert_same_outcome(single, result)


def test_surface_geometry_is_orthonormal_and_paths_start_at_rest() -> None:
    for surface in ("table", "wall"):
        for tilt in (-30.0, 0.0, 20.0):
            n = surface_normal(surface, tilt)
            t1, t2 = tangents(n)
            frame = np.stack([t1, t2, n])
            assert np.allclose(frame @ frame.T, np.eye(3), atol=1e-12)
            assert np.isclose(np.linalg.det(frame), 1.0)
    assert np.allclose(surface_normal("table", 90.0), [1.0, 0.0, 0.0])
    t1, t2 = np.array([0.0, 1.0, 0.0]), np.array([-1.0, 0.0, 0.0])
    for kind in ("line", "circle"):
        p, v = path_offset(kind, 0.0, 0.1, 0.2, 0.5, t1, t2)
        assert np.all(p == 0) and np.all(v == 0)
        # the rate is the derivative of the offset (central differences)
        for t in (0.3, 1.7, 4.2):
            h = 1e-6
            dp = (path_offset(kind, t + h, 0.1, 0.2, 0.5, t1, t2)[0]
                  - path_offset(kind, t - h, 0.1, 0.2, 0.5, t1, t2)[0]) / (2 * h)  # fmt: skip
            assert np.allclose(dp, path_offset(kind, t, 0.1, 0.2, 0.5, t1, t2)[1], atol=1e-8)
    # the circle: radius 0.2 about start - r t1 at full speed 0.1 m/s after the ramp
    p, v = path_offset("circle", 3.0, 0.1, 0.2, 0.5, t1, t2)
    assert np.isclose(np.linalg.norm(p + 0.2 * t1), 0.2) and np.isclose(np.linalg.norm(v), 0.1)
    # the line stays on [0, L] t1 with peak speed v
    ts = np.linspace(0.01, 10, 2000)
    s = np.array([path_offset("line", t, 0.1, 0.2, 0.5, t1, t2)[0] @ t1 for t in ts])
    assert s.min() >= 0 and np.isclose(s.max(), 0.2, atol=1e-5)


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("experiment.press3d.surface=floor", "experiment.press3d.surface='floor' is invalid"),
        ("experiment.press3d.tilt_deg=80", "experiment.press3d.tilt_deg=80.0 is invalid"),
        ("experiment.press3d.path=zigzag", "experiment.press3d.path='zigzag' is invalid"),
        ("experiment.press3d.keyframe=nope", "experiment.press3d.keyframe='nope' is invalid"),
        ("experiment.press3d.scene=scene.xml", "experiment.press3d.scene='scene.xml' is invalid"),
        ("experiment.press3d.nn_joints=[right_x]", "experiment.press3d.nn_joints=['right_x']"),
    ],
)
def test_bad_task_keys_are_one_line_errors(override: str, message: str) -> None:
    from admittance_bench.config.validate import validate

    with pytest.raises(ConfigError) as err:
        validate(compose_config(short("press3d", override)))
    assert str(err.value).startswith(message) and "\n" not in str(err.value)


@pytest.mark.parametrize(("path", "surface"), [("line", "table"), ("circle", "wall")])
def test_wipe_follows_the_path_against_friction_that_opposes_the_slip(path: str, surface: str):
    at = "experiment.wipe."
    block, series = _run("wipe", at + "duration_s=2.0", at + "eval_start_s=0.5",
                         at + "path_start_s=0.2", at + "path_speed_m_s=0.1", at + f"path={path}",
                         at + f"surface={surface}", at + "tilt_deg=-20")  # fmt: skip
    label = "wipe/lqr+computed_torque"
    n = series[f"{label}/surface_normal"][0]
    ref, hand = series[f"{label}/path_ref"], series[f"{label}/hand_pos"]
    friction = series[f"{label}/friction_vec_N"]
    moving = np.linalg.norm(np.diff(ref, axis=0), axis=1) > 1e-4  # 0.1 mm per 10 ms sample
    assert moving.sum() > 50
    # the hand follows the line (the exact inverse dynamics cancel the measured friction too)
    task = block["task"]["lqr+computed_torque"]
    assert task["path_error_rms_m"] < 2e-3 and task["contact_loss_fraction"] < 0.05
    # friction lies in the surface plane and opposes the hand's motion along it
    v = np.diff(hand, axis=0)[moving]
    f_t = friction[1:][moving]
    assert np.allclose(f_t @ n, 0.0, atol=1e-9)
    assert np.all(np.sum(f_t * v, axis=1) < 0)
    for key in ("normal_force_error_rms_N", "path_error_rms_m", "contact_loss_fraction",
                "force_peak_abs_N"):  # fmt: skip
        assert np.isfinite(task[key])


def test_press3d_without_friction_has_none() -> None:
    _, series = _run("press3d")
    assert np.all(series["press3d/lqr+computed_torque/friction_vec_N"] == 0.0)


@pytest.mark.slow
@pytest.mark.parametrize("task", ["press3d", "wipe"])
def test_default_task_runs_through_the_app_with_both_stacks(task: str, tmp_path) -> None:
    """The task at its defaults (the proposed stack critic + prbfnn, one network per joint,
    against lqr + rbfnn), as ``admittance-bench experiment=<task>`` runs it."""
    from admittance_bench.run.app import run

    metrics = run(compose_config([f"experiment={task}", "recorder=off"]), tmp_path)
    assert metrics["status"] == "ok", metrics["reason"]
    block = metrics[task]
    assert block["tracking"] == metrics["tracking"]
    assert {r: b["controller"] for r, b in block["tracking"].items()} == {
        "baseline": "rbfnn", "proposed": "prbfnn"}  # fmt: skip
    assert {r: b["controller"] for r, b in block["admittance"].items()} == {
        "baseline": "lqr", "proposed": "critic"}  # fmt: skip
    assert {r: (b["outer"], b["inner"]) for r, b in block["task"].items()} == {
        "baseline": ("lqr", "rbfnn"), "proposed": ("critic", "prbfnn")}  # fmt: skip
    assert sorted(controller_view(metrics)[task]["task"]) == ["critic+prbfnn", "lqr+rbfnn"]
    for stack in block["task"].values():
        assert stack["contact_loss_fraction"] < 1.0  # both press the surface
    assert (tmp_path / "table.md").is_file() and (tmp_path / "trajectories.npz").is_file()


def test_the_controllers_read_the_sensor_and_the_series_keep_the_true_force() -> None:
    bias = np.array([0.3, -0.2, -1.5])  # [N], world
    _, series = _run("press3d", "sensor.bias_N=[0.3,-0.2,-1.5]")
    label = "press3d/lqr+computed_torque"
    u = -series[f"{label}/surface_normal"]
    true = series[f"{label}/force_vec_N"] + series[f"{label}/friction_vec_N"]
    np.testing.assert_allclose(series[f"{label}/force_measured_vec_N"], true + bias, atol=1e-12)
    np.testing.assert_allclose(
        series[f"{label}/force_measured_N"], series[f"{label}/force_N"] + u @ bias, atol=1e-12
    )
    # the true normal force is the plugin's own reading, along the normal
    assert np.allclose(
        np.sum(series[f"{label}/force_vec_N"] * u, axis=1), series[f"{label}/force_N"]
    )
