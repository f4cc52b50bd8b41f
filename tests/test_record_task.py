"""The Rerun drawings of press3d and wipe: the surface at its pose coloured by stiffness, the path,
normal and friction force arrows; from synthetic series and from a short press3d run, read back
from the .rrd."""

from __future__ import annotations

import json

import numpy as np
import pytest
from rerun.chunk import RrdReader
from scipy.spatial.transform import Rotation
from test_record import nanos, read

from admittance_bench.assets import scene_path
from admittance_bench.plugin import load_model
from admittance_bench.record import record_episode
from admittance_bench.record.task3d import z_to_normal_xyzw
from admittance_bench.run.surface_task import surface_normal

YELLOW = (253 << 24) | (231 << 16) | (37 << 8) | 255  # viridis' stiffest end, packed RGBA
PURPLE = (68 << 24) | (1 << 16) | (84 << 8) | 255  # its softest end


def timed(path, entity: str, column: str) -> tuple[np.ndarray, list]:
    """(sim_time [ns], first instance per row) of a temporal column, from the chunks holding it."""
    times, values = [], []
    for chunk in RrdReader(path).stream().to_chunks():
        if chunk.entity_path != entity or chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        if column in batch.schema.names:
            times += batch.column("sim_time").to_pylist()
            values += [v[0] for v in batch.column(column).to_pylist()]
    return nanos(times), values


def test_z_to_normal_rotates_world_z_onto_each_normal() -> None:
    rng = np.random.default_rng(0)
    normals = rng.normal(size=(50, 3))
    normals = np.vstack([normals, [[0, 0, 1], [0, 0, -1], [1, 0, 0], [0, -1, 1e-12]]])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    q = z_to_normal_xyzw(normals)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(Rotation.from_quat(q).apply([0.0, 0.0, 1.0]), normals, atol=1e-9)
    np.testing.assert_allclose(q[50], [0, 0, 0, 1], atol=1e-12)  # +z: no rotation


@pytest.fixture(scope="module")
def press_scene():
    return load_model(scene_path("scene_press.xml"))


def test_task_drawings_are_the_series(tmp_path, press_scene) -> None:
    n = 11
    t = np.arange(n) * 0.02  # 50 Hz: the 3D view keeps every sample
    g = "wipe/critic+prbfnn"
    normal = np.tile(surface_normal("table", 20.0), (n, 1))
    path = np.stack([0.7 + 0.1 * np.cos(t), -0.3 + 0.1 * np.sin(t), np.full(n, 0.9)], axis=1)
    hand = path + 0.001 * np.arange(n)[:, None]
    f_n = -normal * np.linspace(0.0, 20.0, n)[:, None]  # the surface pushes the hand out
    f_t = np.stack([np.full(n, -3.0), np.linspace(0, 40.0, n), np.zeros(n)], axis=1)
    stiffness = np.array([5, 4, 3, 1, 2, 6, 9, 8, 7, 6.0, 5])  # softest at 3, stiffest at 6
    ep = {
        f"{g}/time": t, f"{g}/surface_pos": np.tile([0.75, -0.35, 0.9], (n, 1)) + 0.01 * t[:, None],
        f"{g}/surface_normal": normal, f"{g}/stiffness": stiffness,
        f"{g}/path_ref": path, f"{g}/hand_pos": hand, f"{g}/force_vec_N": f_n,
        f"{g}/friction_vec_N": f_t, f"{g}/force": -np.linspace(0.0, 20.0, n),
    }  # fmt: skip
    path_rrd = record_episode(tmp_path, ep, press_scene, pose_rate_hz=None)
    rec = read(path_rrd)
    c = "wipe_critic\\+prbfnn"
    # the surface: at surface_pos, its z-axis the normal, coloured by stiffness
    entity = f"/world/surfaces/{c}"
    at, translation = timed(path_rrd, entity, "Transform3D:translation")
    np.testing.assert_allclose(at, np.round(t * 1e9))
    np.testing.assert_allclose(translation, ep[f"{g}/surface_pos"], atol=1e-6)
    _, quats = timed(path_rrd, entity, "Transform3D:quaternion")
    np.testing.assert_allclose(Rotation.from_quat(quats).apply([0, 0, 1]), normal, atol=1e-6)
    at, colours = timed(path_rrd, entity, "Boxes3D:colors")
    np.testing.assert_allclose(at, np.round(t * 1e9))
    assert colours[6] == YELLOW and colours[3] == PURPLE  # the stiffest and the softest sample
    static = rec[(f"/world/surfaces/{c}", True)]
    half = static["Boxes3D:half_sizes"][0][0]
    assert static["Boxes3D:centers"][0][0] == [0.0, 0.0, pytest.approx(-half[2])]
    # the path: the reference and the hand's trace as strips, the target point over time
    strip = rec[(f"/world/path/{c}/reference", True)]["LineStrips3D:strips"][0][0]
    np.testing.assert_allclose(strip, path, atol=1e-6)
    trace = rec[(f"/world/path/{c}/hand", True)]["LineStrips3D:strips"][0][0]
    np.testing.assert_allclose(trace, hand, atol=1e-6)
    target = rec[(f"/world/path/{c}/target", False)]
    np.testing.assert_allclose([v[0] for v in target["Points3D:positions"]], path, atol=1e-6)
    # the arrows at the hand, on one scale: the largest force (friction, 40.1 N) is 0.25 m
    scale = 0.25 / np.max(np.linalg.norm(f_t, axis=1))
    for name, vectors in (("normal_force", f_n), ("friction_force", f_t)):
        cols = rec[(f"/world/contact/{c}/{name}", False)]
        np.testing.assert_allclose([v[0] for v in cols["Arrows3D:origins"]], hand, atol=1e-6)
        np.testing.assert_allclose(
            [v[0] for v in cols["Arrows3D:vectors"]], vectors * scale, atol=1e-6
        )
    # drawn from the series, not on the model's parked surface nor as a scalar along its site
    assert (f"/world/contact/{c}/force", False) not in rec
    assert not any(e.startswith("/world/bodies/") and "/surface/" in e for e, _ in rec)
    # the world vectors are plotted by component
    assert (f"/{g.replace('+', chr(92) + '+')}/friction_vec_N/y", False) in rec


PRESS = [
    "experiment=press3d", "experiment.record_timings=false", "experiment.press3d.settle_s=0.2",
    "experiment.press3d.duration_s=1.2", "experiment.press3d.eval_start_s=0.6",
    "experiment.press3d.tilt_deg=15", "inner=pd", "inner@baseline_inner=computed_torque",
]  # fmt: skip


def test_short_press3d_run_records_its_surface_path_and_forces(tmp_path) -> None:
    """A real press3d run (recorder on): both stacks' surface, path and force arrows are in its
    recording.rrd, the surface at the run's own surface_pos and tilted to the configured normal."""
    from admittance_bench import episode
    from admittance_bench.run.app import run
    from admittance_bench.run.compose import compose_config

    run(compose_config(PRESS), tmp_path)
    assert json.loads((tmp_path / "metrics.json").read_text())["status"] == "ok"
    rec = read(tmp_path / "recording.rrd")
    series = episode.load(tmp_path)
    normal = surface_normal("table", 15.0)
    for stack in ("lqr+computed_torque", "critic+pd"):
        c = "press3d_" + stack.replace("+", "\\+")
        for entity, static in [
            (f"/world/surfaces/{c}", False), (f"/world/surfaces/{c}", True),
            (f"/world/path/{c}/reference", True), (f"/world/path/{c}/hand", True),
            (f"/world/path/{c}/target", False), (f"/world/contact/{c}/normal_force", False),
            (f"/world/contact/{c}/friction_force", False),
        ]:  # fmt: skip
            assert (entity, static) in rec, entity
        entity = f"/world/surfaces/{c}"
        drawn, translation = timed(tmp_path / "recording.rrd", entity, "Transform3D:translation")
        time = np.round(series[f"press3d/{stack}/time"] * 1e9).astype(np.int64)
        at = np.searchsorted(time, np.round(drawn).astype(np.int64))
        np.testing.assert_array_equal(time[at], np.round(drawn))  # drawn at recorded samples
        np.testing.assert_allclose(
            translation, series[f"press3d/{stack}/surface_pos"][at], atol=1e-6
        )
        _, quats = timed(tmp_path / "recording.rrd", entity, "Transform3D:quaternion")
        np.testing.assert_allclose(
            Rotation.from_quat(quats).apply([0, 0, 1]), np.tile(normal, (len(quats), 1)), atol=1e-6
        )
        arrows = rec[(f"/world/contact/{c}/normal_force", False)]
        vectors = np.array([v[0] for v in arrows["Arrows3D:vectors"]])
        pushing = np.linalg.norm(vectors, axis=1) > 1e-9
        assert pushing.any()  # the hand is in contact: the force points out of the surface
        np.testing.assert_allclose(
            vectors[pushing] / np.linalg.norm(vectors[pushing], axis=1, keepdims=True),
            np.tile(normal, (int(pushing.sum()), 1)), atol=1e-6,
        )  # fmt: skip
