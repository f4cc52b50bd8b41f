"""The Rerun recording: written from an Episode, read back with ``rerun.chunk.RrdReader``.

Ground truth: the arrays sent, MuJoCo's own geom world poses (``geom_xpos``/``geom_xmat``) against
the recorded body and geom transforms composed independently with scipy, and the model's sizes.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
from rerun.chunk import RrdReader
from scipy.spatial.transform import Rotation

from admittance_bench.assets import scene_path
from admittance_bench.errors import ConfigError
from admittance_bench.plugin import load_model
from admittance_bench.record import (
    FILENAME,
    ContactView,
    NullRecorder,
    RecordingError,
    RerunRecorder,
    make_recorder,
    record_episode,
    truncate,
)
from admittance_bench.record import recorder as recorder_module

# A small arm of our own: hinge chain with every primitive type, collision twins in group 3,
# a floor, and a box surface site in front of the hand.
ARM_XML = """
<mujoco>
  <option timestep="0.001" gravity="0 0 -9.81"/>
  <asset><material name="red" rgba="0.8 0.1 0.1 1"/></asset>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 0.05" rgba="0.9 0.9 0.9 1"/>
    <site name="contact_surface" type="box" pos="0.6 0 0.5" size="0.2 0.2 0.01"
          zaxis="-1 0 0"/>
    <body name="base" pos="0 0 0.5">
      <geom name="base_box" type="box" size="0.1 0.1 0.05" group="2" rgba="0.2 0.2 0.2 1"/>
      <geom type="box" size="0.1 0.1 0.05" group="3"/>
      <body name="upper" pos="0 0 0.1">
        <joint name="j1" type="hinge" axis="0 1 0" damping="0.1"/>
        <geom name="upper_capsule" type="capsule" size="0.04 0.15" pos="0.15 0 0"
              euler="0 90 0" group="2" material="red"/>
        <geom type="capsule" size="0.04 0.15" pos="0.15 0 0" euler="0 90 0" group="3"/>
        <body name="fore" pos="0.3 0 0">
          <joint name="j2" type="hinge" axis="0 0 1" damping="0.1"/>
          <geom name="fore_cyl" type="cylinder" size="0.03 0.1" pos="0.1 0 0" euler="0 90 0"
                group="2" rgba="0 0.5 1 1"/>
          <body name="hand" pos="0.2 0 0">
            <joint name="j3" type="hinge" axis="1 0 0" damping="0.1"/>
            <geom name="hand_ball" type="sphere" size="0.03" group="2" rgba="1 1 0 1"/>
            <geom name="hand_ell" type="ellipsoid" size="0.02 0.03 0.04" pos="0.03 0 0"
                  group="2" rgba="0 1 0 1"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""

T_TRACK, T_ADM, T_STACK = 1001, 101, 501  # 1 s at 1 kHz, 100 Hz, 500 Hz


@pytest.fixture(scope="module")
def arm() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(ARM_XML)


def simulate(model: mujoco.MjModel, n: int) -> dict[str, np.ndarray]:
    """robot/time, robot/xpos, robot/xquat of n steps from a tilted start, and geom poses."""
    data = mujoco.MjData(model)
    data.qpos[:] = [0.4, 0.3, 0.2]
    data.qvel[:] = [1.0, -2.0, 3.0]
    time, xpos, xquat, gpos, gmat = [], [], [], [], []
    for _ in range(n):
        mujoco.mj_forward(model, data)
        time.append(data.time)
        xpos.append(data.xpos.copy())
        xquat.append(data.xquat.copy())
        gpos.append(data.geom_xpos.copy())
        gmat.append(data.geom_xmat.copy().reshape(-1, 3, 3))
        mujoco.mj_step(model, data)
    return {
        "robot/time": np.array(time), "robot/xpos": np.array(xpos), "robot/xquat": np.array(xquat),
        "geom_xpos": np.array(gpos), "geom_xmat": np.array(gmat),
    }  # fmt: skip


def synthetic_episode(rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Every series name of the Episode docstring, random values on three time axes."""
    ep: dict[str, np.ndarray] = {}
    t = np.arange(T_TRACK) * 1e-3
    for c in ("rbfnn", "prbfnn"):
        g = f"tracking/{c}"
        ep |= {
            f"{g}/time": t, f"{g}/q": rng.normal(size=(T_TRACK, 7)),
            f"{g}/q_d": rng.normal(size=(T_TRACK, 7)), f"{g}/joint_error": rng.normal(size=T_TRACK),
            f"{g}/F": rng.normal(size=T_TRACK), f"{g}/F_hat": rng.normal(size=T_TRACK),
            f"{g}/weights": rng.normal(size=(T_TRACK, 4)),
            f"{g}/nodes": rng.integers(100, 300, T_TRACK).astype(float),
        }  # fmt: skip
    k = np.arange(T_ADM) * 0.01  # k T
    for c in ("lqr", "critic"):
        g = f"admittance/{c}"
        ep |= {f"{g}/time": k, f"{g}/gain": rng.normal(size=(T_ADM, 2)),
               f"{g}/gain_lqr": rng.normal(size=(T_ADM, 2))}  # fmt: skip
        ep |= {f"{g}/{n}": rng.normal(size=T_ADM) for n in ("x", "x_d", "x_r", "force")}
    g = "full_stack/critic"
    ts = np.arange(T_STACK) * 2e-3
    ep[f"{g}/time"] = ts
    ep |= {f"{g}/{n}": rng.normal(size=T_STACK) for n in ("x", "x_d", "x_r", "force", "damping")}
    ep[f"{g}/stiffness"] = 100.0 + 50.0 * np.sin(ts)
    ep |= {
        f"{g}/q_r": rng.normal(size=(T_STACK, 7)),
        f"{g}/hand_pos": rng.normal(size=(T_STACK, 3)),
    }
    return ep


def read(path: Path) -> dict[tuple[str, bool], dict[str, list]]:
    """{(entity, static): {column: python values, concatenated over chunks}} of the recording."""
    out: dict[tuple[str, bool], dict[str, list]] = {}
    for chunk in RrdReader(path).stream().to_chunks():
        batch = chunk.to_record_batch()
        cols = out.setdefault((chunk.entity_path, chunk.is_static), {})
        for name in batch.schema.names:
            if name != "rerun.controls.RowId":
                cols.setdefault(name, []).extend(batch.column(name).to_pylist())
    return out


def nanos(values: list) -> np.ndarray:
    """sim_time values read back (timedelta) as integer nanoseconds."""
    return np.array([v.days * 86400e9 + v.seconds * 1e9 + v.microseconds * 1e3 for v in values])


def scalar(rec: dict, entity: str) -> tuple[np.ndarray, np.ndarray]:
    """(sim_time [ns], value) of a scalar entity."""
    cols = rec[(entity, False)]
    return nanos(cols["sim_time"]), np.array([v[0] for v in cols["Scalars:scalars"]])


@pytest.fixture(scope="module")
def recorded(tmp_path_factory, arm):
    rng = np.random.default_rng(0)
    ep = synthetic_episode(rng)
    poses = simulate(arm, T_TRACK)
    ep |= {k: v for k, v in poses.items() if k.startswith("robot/")}
    run_dir = tmp_path_factory.mktemp("run")
    path = record_episode(run_dir, ep, arm, recording_name="test-run")
    return ep, poses, path, read(path)


def test_writes_recording_rrd_in_the_run_dir_and_nothing_else(recorded):
    _, _, path, _ = recorded
    assert path.name == FILENAME
    assert sorted(p.name for p in path.parent.iterdir()) == [FILENAME]
    RrdReader(path).store()  # needs the footer: the file was finalized before the rename


def test_every_series_has_an_entity_mirroring_its_name(recorded):
    ep, _, _, rec = recorded
    entities = {e for e, static in rec if not static}
    expected = {
        "/tracking/prbfnn/joint_error", "/tracking/rbfnn/F_hat", "/tracking/prbfnn/nodes",
        "/tracking/prbfnn/q/right_s1", "/tracking/rbfnn/q_d/right_w2", "/tracking/prbfnn/weights/3",
        "/admittance/critic/x_r", "/admittance/lqr/force", "/admittance/critic/gain/iota_x",
        "/admittance/critic/gain_lqr/iota_d", "/full_stack/critic/q_r/right_e0",
        "/full_stack/critic/hand_pos/z", "/full_stack/critic/stiffness",
        # derived
        "/tracking/prbfnn/approx_error", "/admittance/lqr/gain_norm",
        "/admittance/critic/gain_lqr_norm",
    }  # fmt: skip
    assert expected <= entities
    n_columns = sum(
        1 if v.ndim == 1 else v.shape[1]
        for k, v in ep.items()
        if not k.startswith("robot/") and not k.endswith("/time")
    )
    n_derived = 2 + 2 * 2  # approx_error per tracking group; two gain norms per admittance group
    plotted = {e for e in entities if not e.startswith(("/world", "/marks"))}  # marks: spikes
    assert len(plotted) == n_columns + n_derived


def test_logged_values_and_times_equal_what_was_sent(recorded):
    ep, _, _, rec = recorded
    t_ns, values = scalar(rec, "/tracking/prbfnn/joint_error")
    np.testing.assert_array_equal(values, ep["tracking/prbfnn/joint_error"])
    np.testing.assert_array_equal(t_ns, np.arange(T_TRACK) * 1_000_000)
    _, q_s1 = scalar(rec, "/tracking/rbfnn/q/right_s1")
    np.testing.assert_array_equal(q_s1, ep["tracking/rbfnn/q"][:, 1])
    # the admittance series sit on the same sim_time timeline at k T = 10 ms
    t_ns, gain_d = scalar(rec, "/admittance/critic/gain/iota_d")
    np.testing.assert_array_equal(t_ns, np.arange(T_ADM) * 10_000_000)
    np.testing.assert_array_equal(gain_d, ep["admittance/critic/gain"][:, 1])


def test_derived_series(recorded):
    ep, _, _, rec = recorded
    _, err = scalar(rec, "/tracking/rbfnn/approx_error")
    np.testing.assert_allclose(err, ep["tracking/rbfnn/F"] - ep["tracking/rbfnn/F_hat"])
    _, norm = scalar(rec, "/admittance/lqr/gain_lqr_norm")
    g = ep["admittance/lqr/gain_lqr"]
    np.testing.assert_allclose(norm, np.sqrt(g[:, 0] ** 2 + g[:, 1] ** 2))


def test_series_have_legend_names(recorded):
    _, _, _, rec = recorded
    assert rec[("/tracking/prbfnn/q_d/right_s1", True)]["SeriesLines:names"] == [
        ["tracking/prbfnn q_d[right_s1]"]
    ]


def test_blueprint_is_embedded_with_the_paper_tabs(recorded):
    _, _, path, _ = recorded
    reader = RrdReader(path)
    (recording,) = reader.recordings()
    (blueprint,) = reader.blueprints()
    assert recording.application_id == blueprint.application_id == "admittance-bench"
    names = set()
    for chunk in reader.stream(store=blueprint).to_chunks():
        batch = chunk.to_record_batch()
        for col in batch.schema.names:
            if col.endswith(":display_name"):
                names.update(v[0] for v in batch.column(col).to_pylist())
    tabs = {
        "3D scene", "Tracking (Figs. 6-7)", "Approximation (Figs. 8-10)", "Weights (Figs. 11-12)",
        "Nodes", "x_d, x_r (Figs. 13-14)", "Force (Fig. 15)", "Gains (Fig. 16)",
    }  # fmt: skip
    assert tabs <= names
    assert any(n.startswith("tracking/prbfnn: joint right_s1 [rad]") for n in names)


def test_body_poses_subsampled_to_50_hz_and_equal_mujoco(recorded, arm):
    _, poses, _, rec = recorded
    cols = rec[("/world/bodies/hand", False)]
    t_ns = nanos(cols["sim_time"])
    stride = 20  # 1 kHz -> 50 Hz
    idx = np.arange(0, T_TRACK, stride)
    np.testing.assert_array_equal(t_ns, np.round(poses["robot/time"][idx] * 1e9))
    hand = arm.body("hand").id
    np.testing.assert_allclose(
        np.array([v[0] for v in cols["Transform3D:translation"]]),
        poses["robot/xpos"][idx, hand], atol=1e-6,
    )  # fmt: skip
    # Rerun's quaternion (x, y, z, w), converted by scipy, is MuJoCo's rotation of the body
    quat = np.array([v[0] for v in cols["Transform3D:quaternion"]])
    expected = poses["robot/xquat"][idx, hand]
    np.testing.assert_allclose(
        Rotation.from_quat(quat).as_matrix(),
        Rotation.from_quat(expected[:, [1, 2, 3, 0]]).as_matrix(),
        atol=1e-6,
    )


@pytest.mark.parametrize("geom", ["upper_capsule", "fore_cyl", "hand_ell"])
def test_geom_world_pose_composes_to_mujoco_geom_xpos(recorded, arm, geom):
    _, poses, _, rec = recorded
    g = arm.geom(geom)
    body = arm.body(int(g.bodyid[0])).name
    body_cols = rec[(f"/world/bodies/{body}", False)]
    geom_cols = rec[(f"/world/bodies/{body}/{geom}", True)]
    step = 40  # sample 40 is the 3rd subsampled pose
    i = step // 20
    body_t = np.array(body_cols["Transform3D:translation"][i][0])
    body_r = Rotation.from_quat(body_cols["Transform3D:quaternion"][i][0])
    local_t = np.array(geom_cols["Transform3D:translation"][0][0])
    local_r = Rotation.from_quat(geom_cols["Transform3D:quaternion"][0][0])
    world_t = body_t + body_r.apply(local_t)
    world_r = (body_r * local_r).as_matrix()
    np.testing.assert_allclose(world_t, poses["geom_xpos"][step, g.id], atol=1e-5)
    np.testing.assert_allclose(world_r, poses["geom_xmat"][step, g.id], atol=1e-5)


def test_geoms_are_primitives_of_the_model_sizes_and_colours(recorded, arm):
    _, _, _, rec = recorded
    cap = rec[("/world/bodies/upper/upper_capsule", True)]
    assert cap["Capsules3D:lengths"] == [[pytest.approx(0.3)]]
    assert cap["Capsules3D:radii"] == [[pytest.approx(0.04)]]
    assert cap["Capsules3D:translations"] == [[[0.0, 0.0, pytest.approx(-0.15)]]]
    red = (204 << 24) | (26 << 16) | (26 << 8) | 255  # the material's rgba, as 0xRRGGBBAA
    assert cap["Capsules3D:colors"] == [[red]]
    cyl = rec[("/world/bodies/fore/fore_cyl", True)]
    assert cyl["Cylinders3D:lengths"] == [[pytest.approx(0.2)]]
    ball = rec[("/world/bodies/hand/hand_ball", True)]
    assert ball["Ellipsoids3D:half_sizes"] == [[[pytest.approx(0.03)] * 3]]
    box = rec[("/world/bodies/base/base_box", True)]
    assert box["Boxes3D:half_sizes"] == [[[pytest.approx(v) for v in (0.1, 0.1, 0.05)]]]
    floor = rec[("/world/bodies/world/floor", True)]  # infinite plane: a 2 m thin box
    assert floor["Boxes3D:half_sizes"] == [[[1.0, 1.0, pytest.approx(1e-3)]]]
    # collision geoms (group 3, unnamed) are not drawn
    drawn = {e for e, s in rec if s and e.startswith("/world/bodies/")}
    assert not any("geom_" in e for e in drawn)


def test_surface_coloured_by_stiffness(recorded, arm):
    ep, _, _, rec = recorded
    cols = rec[("/world/bodies/world/surface/full_stack_critic", False)]
    stiffness = ep["full_stack/critic/stiffness"][np.arange(0, T_STACK, 10)]  # 500 Hz -> 50 Hz
    colors = np.array([c[0] for c in cols["Boxes3D:colors"]], dtype=np.uint64)
    assert len(colors) == len(stiffness)
    # the stiffest instant is viridis' yellow end, the softest its purple end
    assert colors[np.argmax(stiffness)] == (253 << 24) | (231 << 16) | (37 << 8) | 255
    assert colors[np.argmin(stiffness)] == (68 << 24) | (1 << 16) | (84 << 8) | 255
    static = rec[("/world/bodies/world/surface/full_stack_critic", True)]
    assert static["Boxes3D:half_sizes"] == [[[pytest.approx(v) for v in (0.2, 0.2, 0.01)]]]
    # the box lies behind the site's plane: its front face is the surface
    assert static["Boxes3D:centers"] == [[[0.0, 0.0, pytest.approx(-0.01)]]]


def test_force_arrow_at_the_hand_along_the_normal(tmp_path, arm):
    rng = np.random.default_rng(1)
    n = 11
    t = np.arange(n) * 0.02
    force, hand = rng.normal(size=n), rng.normal(size=(n, 3))
    ep = {"full_stack/c/time": t, "full_stack/c/force": force, "full_stack/c/hand_pos": hand}
    view = ContactView(site="contact_surface", direction=(0.0, 0.0, 2.0), force_scale=0.5)
    path = record_episode(tmp_path / "x.rrd", ep, arm, contact=view)
    cols = read(path)[("/world/contact/full_stack_c/force", False)]
    np.testing.assert_allclose([v[0] for v in cols["Arrows3D:origins"]], hand, atol=1e-6)
    vectors = np.zeros((n, 3))
    vectors[:, 2] = force * 0.5  # the direction is normalised
    np.testing.assert_allclose([v[0] for v in cols["Arrows3D:vectors"]], vectors, atol=1e-6)


def test_model_without_poses_is_drawn_at_its_reference_pose(tmp_path, arm):
    path = record_episode(tmp_path, {"g/time": np.arange(3.0), "g/y": np.zeros(3)}, arm)
    rec = read(path)
    data = mujoco.MjData(arm)
    mujoco.mj_kinematics(arm, data)
    cols = rec[("/world/bodies/fore", True)]
    np.testing.assert_allclose(
        cols["Transform3D:translation"][0][0], data.xpos[arm.body("fore").id], atol=1e-6
    )


def test_truncated_episode_records_up_to_the_stop_time(tmp_path):
    rng = np.random.default_rng(2)
    ep = synthetic_episode(rng)
    cut = truncate(ep, 0.3)
    assert cut["tracking/prbfnn/time"][-1] == pytest.approx(0.3)
    assert len(cut["tracking/prbfnn/q"]) == 301
    assert len(cut["admittance/lqr/x"]) == 31
    np.testing.assert_array_equal(cut["full_stack/critic/q_r"], ep["full_stack/critic/q_r"][:151])
    rec = read(record_episode(tmp_path, cut))
    t_ns, x = scalar(rec, "/admittance/lqr/x")
    assert t_ns[-1] == 300_000_000
    np.testing.assert_array_equal(x, ep["admittance/lqr/x"][:31])


def test_recorder_off_writes_nothing(tmp_path):
    ep = synthetic_episode(np.random.default_rng(3))
    assert NullRecorder().record(tmp_path, ep) is None
    assert make_recorder("off").record(tmp_path, ep) is None
    assert list(tmp_path.iterdir()) == []


def test_rerun_recorder_writes_the_file(tmp_path):
    recorder = make_recorder("rerun", pose_rate_hz=10.0)
    assert isinstance(recorder, RerunRecorder)
    path = recorder.record(tmp_path, {"g/time": np.arange(3.0), "g/y": np.ones(3)})
    assert path == tmp_path / FILENAME
    assert scalar(read(path), "/g/y")[1].tolist() == [1.0, 1.0, 1.0]


def test_unknown_recorder_and_option_are_config_errors():
    with pytest.raises(
        ConfigError, match=r"^recorder='mp4' is invalid: allowed is one of \['off', 'rerun'\]$"
    ):
        make_recorder("mp4")
    with pytest.raises(
        ConfigError,
        match=r"^recorder=\['fps'\] is invalid: allowed is options among .*\(unknown option\)$",
    ):
        make_recorder("rerun", fps=30)


def test_malformed_episode_raises_and_leaves_no_file(tmp_path):
    ep = {"tracking/c/time": np.arange(5.0), "tracking/c/q": np.zeros((4, 7))}
    with pytest.raises(
        RecordingError, match=r"tracking/c/q: shape \(4, 7\), expected first axis 5"
    ):
        record_episode(tmp_path, ep)
    with pytest.raises(RecordingError, match=r"g/time: contains NaN"):
        record_episode(tmp_path, {"g/time": np.array([0.0, np.nan])})
    with pytest.raises(RecordingError, match="neither a .rrd file nor a directory"):
        record_episode(tmp_path / "missing", {"g/time": np.arange(2.0)})
    with pytest.raises(RecordingError, match="directory .*missing' does not exist"):
        record_episode(tmp_path / "missing" / "x.rrd", {"g/time": np.arange(2.0)})
    with pytest.raises(
        ConfigError, match=r"^recorder.pose_rate_hz=0.0 is invalid: allowed is a rate > 0"
    ):
        record_episode(tmp_path, {"g/time": np.arange(2.0)}, pose_rate_hz=0.0)
    with pytest.raises(
        ConfigError, match=r"^recorder.plot_rate_hz=-5 is invalid: allowed is a rate > 0"
    ):
        record_episode(tmp_path, {"g/time": np.arange(2.0)}, plot_rate_hz=-5)
    assert list(tmp_path.iterdir()) == []


def test_failure_while_writing_leaves_neither_file_nor_temp(tmp_path, arm, monkeypatch):
    def boom(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(recorder_module.scene3d, "log_geometry", boom)
    with pytest.raises(RuntimeError, match="disk full"):
        record_episode(tmp_path, {"g/time": np.arange(3.0), "g/y": np.zeros(3)}, arm)
    assert list(tmp_path.iterdir()) == []


def test_rewrite_replaces_the_previous_recording(tmp_path):
    record_episode(tmp_path, {"g/time": np.arange(3.0), "g/y": np.zeros(3)})
    record_episode(tmp_path, {"g/time": np.arange(2.0), "g/y": np.full(2, 7.0)})
    assert scalar(read(tmp_path / FILENAME), "/g/y")[1].tolist() == [7.0, 7.0]


def test_comparison_puts_runs_side_by_side(tmp_path):
    from admittance_bench.episode import save
    from admittance_bench.record.compare import main, record_comparison

    a = {"tracking/p/time": np.arange(3.0), "tracking/p/joint_error": np.array([1.0, 2.0, 3.0])}
    b = {"tracking/p/time": np.arange(2.0), "tracking/p/joint_error": np.array([5.0, 6.0])}
    rec = read(record_comparison(tmp_path / "c.rrd", {"a": a, "b": b}))
    assert scalar(rec, "/a/tracking/p/joint_error")[1].tolist() == [1.0, 2.0, 3.0]
    assert scalar(rec, "/b/tracking/p/joint_error")[1].tolist() == [5.0, 6.0]
    with pytest.raises(RecordingError, match="run name: 'x/y'"):
        record_comparison(tmp_path / "d.rrd", {"x/y": a})
    # from the command line, on run folders holding trajectories.npz
    for name, ep in (("run_a", a), ("run_b", b)):
        (tmp_path / name).mkdir()
        save(ep, tmp_path / name)
    out = tmp_path / "cli.rrd"
    main([str(tmp_path / "run_a"), str(tmp_path / "run_b"), "-o", str(out)])
    rec = read(out)
    assert scalar(rec, "/run_b/tracking/p/joint_error")[1].tolist() == [5.0, 6.0]


def test_names_with_reserved_characters_are_escaped_in_data_and_layout(tmp_path):
    g = "full_stack/critic+prbfnn"
    ep = {f"{g}/time": np.arange(3.0), f"{g}/force": np.array([1.0, -1.0, 0.5])}
    path = record_episode(tmp_path, ep)
    rec = read(path)
    assert scalar(rec, "/full_stack/critic\\+prbfnn/force")[1].tolist() == [1.0, -1.0, 0.5]
    reader = RrdReader(path)
    contents = []
    for chunk in reader.stream(store=reader.blueprints()[0]).to_chunks():
        batch = chunk.to_record_batch()
        for col in batch.schema.names:
            if col.endswith(":query"):
                contents += [q for row in batch.column(col).to_pylist() for q in row]
    assert any("/full_stack/critic\\+prbfnn/force" in q for q in contents)


def test_recorder_options_from_a_config_mapping():
    recorder = make_recorder("rerun", contact={"site": "s", "direction": [1, 0, 0]})
    assert isinstance(recorder, RerunRecorder)
    assert recorder.contact == ContactView(site="s", direction=(1, 0, 0))
    with pytest.raises(
        ConfigError, match=r"^recorder.contact=.* is invalid: allowed is fields among \["
    ):
        make_recorder("rerun", contact={"colour": "red"})


@pytest.fixture(scope="module")
def contact_scene() -> mujoco.MjModel:
    return load_model(scene_path("scene_contact.xml"))  # the plugin is part of the install


def test_baxter_contact_scene_surface_and_force_direction(tmp_path, contact_scene):
    m = contact_scene
    n = 5
    force = np.array([0.0, -1.0, -2.0, -4.0, -2.0])  # negative pushes the hand back (-x)
    hand = np.tile([0.8, -0.3, 1.15], (n, 1))
    g = "full_stack/critic+prbfnn"
    ep = {
        f"{g}/time": np.arange(n) * 0.01, f"{g}/force": force, f"{g}/hand_pos": hand,
        f"{g}/stiffness": np.array([1.0, 2.0, 3.0, 2.0, 1.0]),
    }  # fmt: skip
    rec = read(record_episode(tmp_path, ep, m, pose_rate_hz=None))
    # exactly the visual geoms (group 2) and the world's own (the floor) are drawn, on their bodies
    expected = {
        f"/world/bodies/{m.body(int(m.geom_bodyid[i])).name}/{m.geom(i).name or f'geom_{i}'}"
        for i in range(m.ngeom)
        if m.geom_group[i] == 2 or (m.geom_bodyid[i] == 0 and m.geom_group[i] <= 2)
    }
    drawn = {e for e, s in rec if s and e.startswith("/world/bodies/") and e.count("/") == 4} - {
        f"/world/bodies/{m.body(int(m.site('compliant_surface').bodyid[0])).name}/surface"
    }
    assert drawn == expected
    assert len(expected) > 20
    # the scene's interaction direction is world +x: the largest push is an arrow 0.25 m along -x
    arrows = rec[("/world/contact/full_stack_critic\\+prbfnn/force", False)]
    vectors = np.array([v[0] for v in arrows["Arrows3D:vectors"]])
    np.testing.assert_allclose(vectors[3], [-0.25, 0.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(vectors[1], [-0.0625, 0.0, 0.0], atol=1e-6)
    # the surface frame, on the mocap body at its reference pose, is the site's world pose
    site = m.site("compliant_surface")
    body = m.body(int(site.bodyid[0])).name
    frame = rec[(f"/world/bodies/{body}/surface", True)]
    body_pose = rec[(f"/world/bodies/{body}", True)]
    body_r = Rotation.from_quat(body_pose["Transform3D:quaternion"][0][0])
    local_r = Rotation.from_quat(frame["Transform3D:quaternion"][0][0])
    world_t = np.array(body_pose["Transform3D:translation"][0][0]) + body_r.apply(
        frame["Transform3D:translation"][0][0]
    )
    data = mujoco.MjData(m)
    mujoco.mj_kinematics(m, data)
    np.testing.assert_allclose(world_t, data.site_xpos[site.id], atol=1e-6)
    np.testing.assert_allclose(
        (body_r * local_r).as_matrix(), data.site_xmat[site.id].reshape(3, 3), atol=1e-6
    )
    assert (f"/world/bodies/{body}/surface/full_stack_critic\\+prbfnn", False) in rec


def test_each_stack_with_its_own_poses_gets_its_own_robot_and_view(tmp_path, arm):
    poses = simulate(arm, 21)
    ep = {}
    for c, shift in (("a", 0.0), ("b", 1.0)):
        g = f"full_stack/{c}"
        ep |= {
            f"{g}/time": poses["robot/time"], f"{g}/xquat": poses["robot/xquat"],
            f"{g}/xpos": poses["robot/xpos"] + shift, f"{g}/stiffness": np.linspace(1, 2, 21),
        }  # fmt: skip
    path = record_episode(tmp_path, ep, arm, pose_rate_hz=None)
    rec = read(path)
    assert not any("xpos" in e or "xquat" in e for e, _ in rec)  # poses are not plotted
    hand = arm.body("hand").id
    for c, shift in (("a", 0.0), ("b", 1.0)):
        cols = rec[(f"/world/robots/full_stack_{c}/hand", False)]
        np.testing.assert_allclose(
            [v[0] for v in cols["Transform3D:translation"]],
            poses["robot/xpos"][:, hand] + shift, atol=1e-6,
        )  # fmt: skip
        assert (f"/world/robots/full_stack_{c}/hand/hand_ball", True) in rec
        assert (f"/world/robots/full_stack_{c}/world/surface/full_stack_{c}", False) in rec
    assert not any(e.startswith("/world/bodies/") for e, _ in rec)  # no unposed robot drawn
    reader = RrdReader(path)
    names = set()
    for chunk in reader.stream(store=reader.blueprints()[0]).to_chunks():
        batch = chunk.to_record_batch()
        if "ViewBlueprint:display_name" in batch.schema.names:
            names.update(v[0] for v in batch.column("ViewBlueprint:display_name").to_pylist())
    assert {"full_stack/a", "full_stack/b"} <= names


def test_plot_rate_subsamples_the_scalar_plots(tmp_path):
    t = np.arange(101) * 1e-3  # 1 kHz
    ep = {"g/time": t, "g/y": np.sin(t)}
    rec = read(record_episode(tmp_path, ep, plot_rate_hz=100.0))
    t_ns, y = scalar(rec, "/g/y")
    np.testing.assert_array_equal(t_ns, np.arange(0, 101, 10) * 1_000_000)
    np.testing.assert_array_equal(y, np.sin(t[::10]))
