"""baxter_assets/baxter.xml against the numbers of the official baxter.urdf.

Ground truth is tests/data/baxter_urdf_reference.json, parsed straight from the URDF XML
(baxter_assets/tools/extract_reference.py), independently of the params file the MJCF generator
read. Kinematics and the gravity torque are recomputed here in numpy from that reference.
"""

import json
from pathlib import Path

import mujoco
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
ASSETS = ROOT / "baxter_assets"
REF = json.loads((Path(__file__).parent / "data" / "baxter_urdf_reference.json").read_text())
SIDES = ("right", "left")
ARM_JOINTS = ("s0", "s1", "e0", "e1", "w0", "w1", "w2")
ARM_LINKS = (
    "upper_shoulder",
    "lower_shoulder",
    "upper_elbow",
    "upper_elbow_visual",
    "lower_elbow",
    "upper_forearm",
    "upper_forearm_visual",
    "lower_forearm",
    "wrist",
    "hand",
)
# URDF links left out of the MJCF: frame-only links with the 1e-4 kg / 1e-8 kg m^2 placeholder
# inertial and no geometry (or a 1 mm sphere). Documented in baxter_assets/README.md.
OMITTED = {
    "base",
    "left_torso_itb",
    "right_torso_itb",
    "sonar_ring",
    "display",
    "head_camera",
    "dummyhead1",
} | {
    f"{s}_{n}"
    for s in SIDES
    for n in (
        "arm_itb",
        "hand_camera",
        "hand_camera_axis",
        "hand_range",
        "hand_accelerometer",
        "gripper_base",
        "gripper",
    )
}
# The head_pan joint is fixed at 0 in the MJCF.
FIXED_AT_ZERO = {"head_pan": 0.0}


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(ASSETS / "baxter.xml"))


# ---------------------------------------------------------------- independent URDF kinematics


def rot_rpy(rpy) -> np.ndarray:
    """URDF fixed-axis roll-pitch-yaw: R = Rz(yaw) Ry(pitch) Rx(roll). # (3, 3)"""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def rot_axis(axis, angle: float) -> np.ndarray:
    """Rodrigues rotation by ``angle`` [rad] about unit ``axis``. # (3, 3)"""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx


def urdf_link_poses(q: dict[str, float]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """World pose (p [m] (3,), R (3, 3)) of every URDF link, for joint angles ``q`` [rad] by name.

    The URDF root 'base' sits at REF['torso_world_pos'] with identity rotation.
    """
    poses = {"base": (np.array(REF["torso_world_pos"], float), np.eye(3))}
    pending = dict(REF["joints"])
    while pending:
        for name, j in list(pending.items()):
            if j["parent"] not in poses:
                continue
            p, r = poses[j["parent"]]
            r_child = r @ rot_rpy(j["origin_rpy"])
            if j["type"] == "revolute":
                r_child = r_child @ rot_axis(j["axis"], q.get(name, 0.0))
            poses[j["child"]] = (p + r @ np.array(j["origin_xyz"]), r_child)
            del pending[name]
    return poses


def dh_hand_pose(side: str, q7: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """<side>_hand world pose from the DH table (standard DH, T_i = Rz(θ) Tz(d) Tx(a) Rx(α))."""
    sign = 1.0 if side == "left" else -1.0
    mount = REF["joints"][f"{side}_torso_arm_mount"]
    s0 = REF["joints"][f"{side}_s0"]
    r_base = rot_rpy(mount["origin_rpy"])  # s0 origin has rpy 0
    p_base = (
        np.array(REF["torso_world_pos"])
        + np.array(mount["origin_xyz"])
        + r_base @ np.array(s0["origin_xyz"])
    )
    base_json = REF["dh"]["base_in_torso"][side]
    # The DH base transform recorded beside the table (rounded to 1e-6) is the same transform.
    np.testing.assert_allclose(p_base - REF["torso_world_pos"], base_json["xyz"], atol=1e-6)
    np.testing.assert_allclose(r_base, base_json["R"], atol=1e-6)
    assert np.sign(r_base[1, 0]) == sign
    t = np.eye(4)
    t[:3, :3], t[:3, 3] = r_base, p_base
    for (_, d, a, alpha, offset), qi in zip(REF["dh"]["rows"], q7, strict=True):
        th = qi + offset
        ct, st, ca, sa = np.cos(th), np.sin(th), np.cos(alpha), np.sin(alpha)
        t = t @ np.array(
            [
                [ct, -st * ca, st * sa, a * ct],
                [st, ct * ca, -ct * sa, a * st],
                [0, sa, ca, d],
                [0, 0, 0, 1],
            ]
        )
    return t[:3, 3], t[:3, :3]


def random_arm_q(rng: np.random.Generator) -> dict[str, float]:
    q = {}
    for side in SIDES:
        for jn in ARM_JOINTS:
            lim = REF["joints"][f"{side}_{jn}"]["limit"]
            q[f"{side}_{jn}"] = rng.uniform(lim["lower"], lim["upper"])
    return q


def set_q(model: mujoco.MjModel, data: mujoco.MjData, q: dict[str, float]) -> None:
    for name, value in q.items():
        data.qpos[model.joint(name).qposadr[0]] = value


# ---------------------------------------------------------------- mass and inertia


def test_every_kept_link_has_urdf_mass_com_and_full_inertia(model):
    kept = [name for name in REF["links"] if name not in OMITTED]
    assert {f"{s}_{n}" for s in SIDES for n in ARM_LINKS} <= set(kept)
    for name in kept:
        link = REF["links"][name]
        body = model.body(name)
        assert link["inertial_rpy"] == [0.0, 0.0, 0.0]
        np.testing.assert_allclose(body.mass[0], link["mass"], rtol=1e-12, err_msg=name)
        np.testing.assert_allclose(body.ipos, link["com"], rtol=0, atol=1e-12, err_msg=name)
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, body.iquat)
        rot = rot.reshape(3, 3)
        tensor_model = rot @ np.diag(body.inertia) @ rot.T  # back into the body (= URDF link) frame
        i = link["inertia"]
        tensor_urdf = np.array(
            [
                [i["ixx"], i["ixy"], i["ixz"]],
                [i["ixy"], i["iyy"], i["iyz"]],
                [i["ixz"], i["iyz"], i["izz"]],
            ]
        )
        np.testing.assert_allclose(
            tensor_model, tensor_urdf, rtol=0, atol=1e-9 * np.abs(tensor_urdf).max(), err_msg=name
        )


def test_omitted_links_are_only_placeholder_dummies(model):
    total_urdf = sum(link["mass"] for link in REF["links"].values())
    for name in OMITTED - {"base"}:
        assert REF["links"][name]["mass"] == 1e-4, name
        assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name) == -1, name
    omitted_mass = sum(REF["links"][n]["mass"] for n in OMITTED if n in REF["links"])
    np.testing.assert_allclose(model.body_mass.sum(), total_urdf - omitted_mass, rtol=1e-12)


# ---------------------------------------------------------------- kinematics


def assert_pose(frame, p: np.ndarray, r: np.ndarray, name: str = "") -> None:
    """A body's or site's world position and rotation (xpos, xmat) equal p, r to 1e-6."""
    np.testing.assert_allclose(frame.xpos, p, rtol=0, atol=1e-6, err_msg=name)
    np.testing.assert_allclose(frame.xmat.reshape(3, 3), r, rtol=0, atol=1e-6, err_msg=name)


def test_bodies_and_hand_sites_follow_urdf_kinematics(model):
    data = mujoco.MjData(model)
    rng = np.random.default_rng(20261214)
    for _ in range(60):
        q = random_arm_q(rng)
        set_q(model, data, q)
        mujoco.mj_kinematics(model, data)
        poses = urdf_link_poses(q | FIXED_AT_ZERO)
        for side in SIDES:
            assert_pose(data.site(f"{side}_hand"), *poses[f"{side}_hand"], f"{side}_hand")
        for name in REF["links"]:
            if name in OMITTED:
                continue
            assert_pose(data.body(name), *poses[name], name)


def test_hand_sites_match_the_dh_table(model):
    data = mujoco.MjData(model)
    rng = np.random.default_rng(7)
    for _ in range(60):
        q = random_arm_q(rng)
        set_q(model, data, q)
        mujoco.mj_kinematics(model, data)
        for side in SIDES:
            p, r = dh_hand_pose(side, np.array([q[f"{side}_{j}"] for j in ARM_JOINTS]))
            assert_pose(data.site(f"{side}_hand"), p, r, f"{side}_hand")


def test_urdf_sensor_frames_are_sites(model):
    data = mujoco.MjData(model)
    q = random_arm_q(np.random.default_rng(3))
    set_q(model, data, q)
    mujoco.mj_kinematics(model, data)
    poses = urdf_link_poses(q | FIXED_AT_ZERO)
    for side in SIDES:
        for name in ("hand_camera", "hand_range", "hand_accelerometer", "gripper"):
            p, r = poses[f"{side}_{name}"]
            site = data.site(f"{side}_{name}")
            np.testing.assert_allclose(site.xpos, p, rtol=0, atol=1e-6)
            np.testing.assert_allclose(site.xmat.reshape(3, 3), r, rtol=0, atol=1e-6)


# ---------------------------------------------------------------- joints and actuators


def test_joint_limits_axes_damping_and_motor_ranges_equal_urdf(model):
    assert model.nq == model.nv == model.nu == 14
    for side in SIDES:
        for jn in ARM_JOINTS:
            name = f"{side}_{jn}"
            urdf = REF["joints"][name]
            joint = model.joint(name)
            assert joint.type[0] == mujoco.mjtJoint.mjJNT_HINGE
            assert joint.limited[0] == 1
            assert list(joint.range) == [urdf["limit"]["lower"], urdf["limit"]["upper"]]
            assert list(joint.axis) == urdf["axis"]
            assert model.dof_damping[joint.dofadr[0]] == urdf["damping"]
            act = model.actuator(name)
            assert act.trntype[0] == mujoco.mjtTrn.mjTRN_JOINT and act.trnid[0] == joint.id
            assert (
                act.gainprm[0] == 1.0
                and act.gear[0] == 1.0
                and act.biastype[0] == mujoco.mjtBias.mjBIAS_NONE
            )
            assert act.ctrllimited[0] == 1
            assert list(act.ctrlrange) == [-urdf["limit"]["effort"], urdf["limit"]["effort"]]
    # baxter.urdf's s1 effort (100 N m), not the xacro's 50 N m.
    assert model.actuator("right_s1").ctrlrange[1] == 100.0


def test_keyframes_and_home_pose_faces_forward(model):
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("zero").id)
    assert not data.qpos.any() and not data.ctrl.any()
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    assert not data.ctrl.any()
    mujoco.mj_kinematics(model, data)
    hand = data.site("right_hand")
    # In front of the robot at chest height, flange normal (hand z) along world +x.
    assert hand.xpos[0] > 0.7 and 1.0 < hand.xpos[2] < 1.3
    assert hand.xmat.reshape(3, 3)[:, 2] @ np.array([1.0, 0.0, 0.0]) > 0.999
    for i in range(model.njnt):
        lo, hi = model.jnt_range[i]
        assert lo < data.qpos[model.jnt_qposadr[i]] < hi


def test_no_self_contact_as_one_arm_moves_about_home(model):
    """Normal motion of one arm (each joint within ±0.5 rad of home) touches no other robot geom."""
    data = mujoco.MjData(model)
    home = model.key("home").qpos
    rng = np.random.default_rng(5)
    for arm in (slice(0, 7), slice(7, 14)):
        for _ in range(300):
            q = home.copy()
            q[arm] += rng.uniform(-0.5, 0.5, 7)
            data.qpos[:] = np.clip(q, model.jnt_range[:, 0], model.jnt_range[:, 1])
            mujoco.mj_forward(model, data)
            assert data.ncon == 0, robot_self_contacts(model, data, robot_body_ids(model))


# ---------------------------------------------------------------- wrist force/torque sensor


def test_wrist_force_torque_sensor_reads_hand_weight_when_held(model):
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    data.ctrl[:] = data.qfrc_bias[model.actuator_trnid[:, 0]]  # hold: qacc = 0 at qvel = 0
    mujoco.mj_forward(model, data)
    assert np.abs(data.qacc).max() < 1e-8
    site = data.site("right_wrist_ft")
    assert model.site_bodyid[site.id] == model.body("right_hand").id
    r_site = site.xmat.reshape(3, 3)
    hand = REF["links"]["right_hand"]
    g = np.array(REF["gravity"])
    support = -hand["mass"] * g  # force the wrist exerts on the hand [N], world frame
    r_com = data.xipos[model.body("right_hand").id] - site.xpos
    np.testing.assert_allclose(r_site @ data.sensor("right_wrist_force").data, support, atol=1e-9)
    np.testing.assert_allclose(
        r_site @ data.sensor("right_wrist_torque").data, np.cross(r_com, support), atol=1e-9
    )


# ---------------------------------------------------------------- gravity torque at right_s1


def hand_gravity_torque_s1(q: dict[str, float], links: set[str]) -> float:
    """τ = Σ_i (a_s1 × (p_com,i − p_s1)) · (m_i g) over URDF ``links`` distal to right_s1 [N m]."""
    poses = urdf_link_poses(q | FIXED_AT_ZERO)
    p_s1, r_s1 = poses["right_lower_shoulder"]  # child frame of right_s1 = joint frame
    axis = r_s1 @ np.array(REF["joints"]["right_s1"]["axis"])
    g = np.array(REF["gravity"])
    tau = 0.0
    for name in links:
        p, r = poses[name]
        link = REF["links"][name]
        com = p + r @ np.array(link["com"])
        tau += np.cross(axis, com - p_s1) @ (link["mass"] * g)
    return tau


def distal_links(root: str) -> set[str]:
    out, frontier = {root}, [root]
    while frontier:
        parent = frontier.pop()
        for j in REF["joints"].values():
            if j["parent"] == parent:
                out.add(j["child"])
                frontier.append(j["child"])
    return out


def test_gravity_torque_at_right_s1_equals_hand_computation(model):
    assert list(model.opt.gravity) == REF["gravity"]
    data = mujoco.MjData(model)
    distal = distal_links("right_lower_shoulder")
    assert len(distal) == 16
    kept, omitted = distal - OMITTED, distal & OMITTED
    rng = np.random.default_rng(11)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    home = {model.joint(j).name: data.qpos[model.joint(j).qposadr[0]] for j in range(model.njnt)}
    poses = [home, {}] + [random_arm_q(rng) for _ in range(4)]
    dof = model.joint("right_s1").dofadr[0]
    for q in poses:
        data.qpos[:] = 0.0
        data.qvel[:] = 0.0
        set_q(model, data, q)
        mujoco.mj_forward(model, data)
        tau_gravity = hand_gravity_torque_s1(q, kept)
        # qfrc_bias is what the motor must supply: minus the torque gravity exerts.
        np.testing.assert_allclose(data.qfrc_bias[dof], -tau_gravity, rtol=1e-9, atol=1e-9)
        # The left-out 1e-4 kg placeholder links change it by at most Σm |g| reach (reach <= 1.1 m).
        bound = sum(REF["links"][n]["mass"] for n in omitted) * 9.81 * 1.1
        assert abs(hand_gravity_torque_s1(q, omitted)) <= bound < 8e-3
    # A pose with a large gravity load, so the comparison is not trivially near zero.
    assert abs(hand_gravity_torque_s1(home, kept)) > 10.0


# ---------------------------------------------------------------- scenes


def robot_body_ids(model: mujoco.MjModel) -> set[int]:
    root = model.body("torso").id
    return {b for b in range(model.nbody) if model.body_rootid[b] == root}


def robot_self_contacts(
    model: mujoco.MjModel, data: mujoco.MjData, robot: set[int]
) -> list[tuple[str, str]]:
    out = []
    for c in data.contact[: data.ncon]:
        b1, b2 = model.geom_bodyid[c.geom1], model.geom_bodyid[c.geom2]
        if b1 in robot and b2 in robot:
            out.append((model.body(b1).name, model.body(b2).name))
    return out


@pytest.mark.parametrize("scene", sorted(p.name for p in ASSETS.glob("scene*.xml")))
def test_scene_steps_one_second_from_home_without_warnings_or_self_contact(scene):
    model = mujoco.MjModel.from_xml_path(str(ASSETS / scene))  # the plugin loads with mujoco
    robot = robot_body_ids(model)
    steps = int(round(1.0 / model.opt.timestep))
    act_dofs = model.jnt_dofadr[model.actuator_trnid[:, 0]]
    # (a) keyframe controls (zero torque): the arms sag under gravity; no warnings.
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    for _ in range(steps):
        mujoco.mj_step(model, data)
    assert [w.number for w in data.warning] == [0] * len(data.warning)
    assert np.isfinite(data.qpos).all()
    # (b) the motors hold home against gravity: no robot self-contact at any step, no warnings.
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    assert robot_self_contacts(model, data, robot) == []
    for _ in range(steps):
        data.ctrl[:] = np.clip(data.qfrc_bias[act_dofs], *model.actuator_ctrlrange.T)
        mujoco.mj_step(model, data)
        assert robot_self_contacts(model, data, robot) == []
    assert [w.number for w in data.warning] == [0] * len(data.warning)
