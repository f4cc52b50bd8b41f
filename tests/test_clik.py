"""CLIK (eq. (60)): convergence to reachable targets, Jacobian vs finite differences, batching."""

import mujoco
import numpy as np
import pytest
from arm7_mjcf import ARM_JOINTS, arm7_model

from admittance_bench.assets import assets_dir
from admittance_bench.control.clik import Clik
from admittance_bench.errors import ConfigError


def baxter_model() -> mujoco.MjModel:
    """The project's Baxter (baxter_assets/baxter.xml), right arm joints right_s0 .. right_w2."""
    return mujoco.MjModel.from_xml_path(str(assets_dir() / "baxter.xml"))


MODELS = [pytest.param(arm7_model, id="arm7"), pytest.param(baxter_model, id="baxter")]


def site_jacobian(clik: Clik, q: np.ndarray) -> np.ndarray:
    """The Jacobian CLIK steps with at q: (B, 3, n) [m/rad], or (B, 6, n) with orientation (rows
    3..5 the world-frame angular Jacobian [rad/rad], unweighted)."""
    clik.chain.run(clik.hold, np.asarray(q, dtype=float))
    return (clik.chain.jac if clik.orientation else clik.chain.jacp).copy()


def _targets(clik: Clik, rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = clik.joints.lower, clik.joints.upper
    q_target = lo + (hi - lo) * rng.uniform(0.15, 0.85, (n, clik.joints.n))
    clik.reset(q_target)
    return q_target, clik.forward_kinematics(q_target)[0]


@pytest.mark.parametrize("make_model", MODELS)
@pytest.mark.parametrize(("method", "gain"), [("transpose", 100.0), ("dls", 50.0)])
def test_converges_to_reachable_targets(make_model, method, gain):
    clik = Clik(make_model(), ARM_JOINTS, gain=gain, method=method, damping=0.01)
    _, x_target = _targets(clik, np.random.default_rng(1), 8)
    mid = (clik.joints.lower + clik.joints.upper) / 2
    clik.reset(np.tile(mid, (8, 1)))
    for _ in range(20000):
        q_r, _, _ = clik.step(x_target, 0.002)
        err = np.linalg.norm(clik.forward_kinematics(q_r)[0] - x_target, axis=1)
        if err.max() < 1e-4:
            break
    assert err.max() < 1e-4
    assert np.all(q_r >= clik.joints.lower) and np.all(q_r <= clik.joints.upper)


@pytest.mark.parametrize("make_model", MODELS)
def test_jacobian_matches_finite_differences(make_model):
    clik = Clik(make_model(), ARM_JOINTS, orientation=True)
    q, _ = _targets(clik, np.random.default_rng(2), 3)
    jac = site_jacobian(clik, q)  # (B, 6, n)
    h = 1e-6
    pos0, quat0 = clik.forward_kinematics(q)
    for j in range(clik.joints.n):
        dq = np.zeros_like(q)
        dq[:, j] = h
        pos_p, quat_p = clik.forward_kinematics(q + dq)
        pos_m, _ = clik.forward_kinematics(q - dq)
        np.testing.assert_allclose(jac[:, :3, j], (pos_p - pos_m) / (2 * h), atol=1e-7)
        # angular: world-frame rotation vector from quat0 to quat_p, per unit angle
        for b in range(3):
            local = np.empty(3)
            mujoco.mju_subQuat(local, quat_p[b], quat0[b])
            mat = np.empty(9)
            mujoco.mju_quat2Mat(mat, quat0[b])
            np.testing.assert_allclose(jac[b, 3:, j], mat.reshape(3, 3) @ local / h, atol=1e-5)


def test_orientation_task_converges():
    clik = Clik(arm7_model(), ARM_JOINTS, gain=20.0, method="dls", damping=0.01, orientation=True)
    _, _ = _targets(clik, np.random.default_rng(3), 4)
    q_target = clik.q_r.copy()
    x_target, quat_target = clik.forward_kinematics(q_target)
    clik.reset(q_target + 0.2)
    for _ in range(3000):
        q_r, _, _ = clik.step(x_target, 0.002, quat_r=quat_target)
    pos, quat = clik.forward_kinematics(q_r)
    assert np.linalg.norm(pos - x_target, axis=1).max() < 1e-4
    assert np.min(np.abs(np.sum(quat * quat_target, axis=1))) > 1 - 1e-8


def test_rate_is_eq_60_and_derivatives_are_consistent():
    clik = Clik(arm7_model(), ARM_JOINTS, gain=3.0, clip_to_limits=False)
    q0 = np.full((2, 7), 0.3)
    clik.reset(q0)
    x_r = clik.forward_kinematics(q0)[0] + np.array([0.05, -0.02, 0.03])
    jac = site_jacobian(clik, q0)
    err = x_r - clik.forward_kinematics(q0)[0]
    q1, dq1, ddq1 = clik.step(x_r, 0.01)
    np.testing.assert_allclose(dq1, 3.0 * np.einsum("bmn,bm->bn", jac, err), rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(q1, q0 + 0.01 * dq1, rtol=1e-12, atol=1e-15)
    assert np.all(ddq1 == 0)
    _, dq2, ddq2 = clik.step(x_r, 0.01)
    np.testing.assert_allclose(ddq2, (dq2 - dq1) / 0.01, rtol=1e-12, atol=1e-11)


def test_limits_clip_and_other_joints_held():
    model = arm7_model()
    clik = Clik(model, ARM_JOINTS, gain=50.0)
    hold = model.qpos0.copy()
    hold[0] = 0.7  # head_pan, not an active joint
    q0 = np.maximum(clik.joints.upper - 1e-3, -3.0)[None, :]  # just inside the upper limits
    clik.reset(q0, hold=hold)
    x_r = clik.forward_kinematics(q0)[0] + np.array([[0.3, -0.3, 0.3]])
    err, jac = clik._task(q0, x_r, None)
    unclipped = q0 + 0.01 * clik.rate(err, jac, None)
    q_r, dq_r, _ = clik.step(x_r, 0.01)
    assert np.any(unclipped > clik.joints.upper)  # the step does push joints past their ranges
    np.testing.assert_array_equal(q_r, np.clip(unclipped, clik.joints.lower, clik.joints.upper))
    np.testing.assert_allclose(dq_r, (q_r - q0) / 0.01, rtol=1e-12)
    # the held joint really is held in the kinematics: κ(q_r) is mj_kinematics at head_pan = 0.7
    data = mujoco.MjData(model)
    data.qpos[:] = hold
    data.qpos[clik.joints.qpos_adr] = q_r[0]
    mujoco.mj_kinematics(model, data)
    assert data.qpos[0] == 0.7
    np.testing.assert_array_equal(clik.forward_kinematics(q_r)[0][0], data.site_xpos[clik.site_id])


def test_kinematics_with_held_chain_joints_are_mujocos():
    """One active joint of Baxter's right arm; the rest of the chain held at random angles: κ(q)
    is mj_kinematics (bit for bit) and the Jacobian mj_jacSite's column (to rounding)."""
    model = baxter_model()
    clik = Clik(model, ["right_e1"], orientation=True)
    rng = np.random.default_rng(5)
    hold = np.tile(model.qpos0, (4, 1))
    for name in ARM_JOINTS:
        joint = model.joint(name)
        hold[:, joint.qposadr[0]] = rng.uniform(*joint.range, 4)
    q = rng.uniform(*model.joint("right_e1").range, (4, 1))
    clik.reset(q, hold=hold)
    pos, quat = clik.forward_kinematics(q)
    jac = site_jacobian(clik, q)  # (B, 6, 1)
    data = mujoco.MjData(model)
    for b in range(4):
        data.qpos[:] = hold[b]
        data.qpos[clik.joints.qpos_adr] = q[b]
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
        mujoco.mj_jacSite(model, data, jacp, jacr, clik.site_id)
        np.testing.assert_array_equal(pos[b], data.site_xpos[clik.site_id])
        want = np.empty(4)
        mujoco.mju_mat2Quat(want, data.site_xmat[clik.site_id])
        np.testing.assert_array_equal(quat[b], want)
        dof = clik.joints.dof_adr
        np.testing.assert_allclose(jac[b], np.vstack([jacp[:, dof], jacr[:, dof]]), atol=1e-12)


def test_batched_equals_single_runs():
    model = arm7_model()
    rng = np.random.default_rng(4)
    q0 = rng.uniform(-0.5, 0.5, (3, 7))
    x_r = rng.uniform(-0.1, 0.1, (3, 3)) + np.array([0.6, 0.0, 0.8])
    for method in ("transpose", "dls"):
        batched = Clik(model, ARM_JOINTS, method=method)
        batched.reset(q0)
        out_b = [batched.step(x_r, 0.005) for _ in range(20)][-1]
        for b in range(3):
            single = Clik(model, ARM_JOINTS, method=method)
            single.reset(q0[b : b + 1])
            out_s = [single.step(x_r[b : b + 1], 0.005) for _ in range(20)][-1]
            for a, s in zip(out_b, out_s, strict=True):
                np.testing.assert_array_equal(a[b : b + 1], s)  # bit for bit


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"method": "pinv"}, "clik.method='pinv'"),
        ({"site": "nope"}, "clik.site='nope'"),
        ({"gain": -1.0}, "clik.gain=-1.0"),
        (
            {"joints": ("right_s0", "elbow")},
            r"^joints=\['right_s0', 'elbow'\] is invalid: .*\('elbow' is not one\)$",
        ),
    ],
)
def test_bad_configuration_raises(kwargs, match):
    args = {"joints": ARM_JOINTS, **kwargs}
    with pytest.raises(ConfigError, match=match):
        Clik(arm7_model(), **args)


def test_bad_step_input_raises():
    clik = Clik(arm7_model(), ARM_JOINTS)
    clik.reset(np.zeros((2, 7)))
    with pytest.raises(ConfigError, match=r"^x_r.shape=\(1, 3\) is invalid: allowed is \(2, 3\)$"):
        clik.step(np.zeros((1, 3)), 0.01)
    with pytest.raises(
        ConfigError, match="^dx_r='given' is invalid: allowed is None unless clik.method=dls"
    ):
        clik.step(np.zeros((2, 3)), 0.01, dx_r=np.zeros((2, 3)))


def test_dls_rate_equals_the_numpy_solve_and_flags_a_singular_matrix() -> None:
    from admittance_bench.control.clik import dls_rate

    rng = np.random.default_rng(4)
    for m, n in ((3, 1), (3, 7), (6, 7)):
        jac, v = rng.normal(size=(5, m, n)), rng.normal(size=(5, m))
        for damping2 in (0.05**2, 1.0):
            a = jac @ jac.transpose(0, 2, 1) + damping2 * np.eye(m)
            want = np.einsum("bmn,bm->bn", jac, np.linalg.solve(a, v[..., None])[..., 0])
            got, singular = dls_rate(jac, v, damping2)
            assert singular == -1
            np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-12)
    jac = np.zeros((2, 3, 7))
    jac[0] = rng.normal(size=(3, 7))  # run 1: J = 0, no damping: J Jᵀ + λ² I = 0
    assert dls_rate(jac, np.ones((2, 3)), 0.0)[1] == 1


def test_orientation_error_kernel_is_mujocos_sub_quat_in_the_world_frame() -> None:
    from admittance_bench.control.clik import orientation_error

    rng = np.random.default_rng(7)
    quat = rng.normal(size=(64, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    quat_r = quat + rng.normal(scale=rng.uniform(0, 2, (64, 1)), size=(64, 4))  # small to large
    quat_r /= np.linalg.norm(quat_r, axis=1, keepdims=True)
    quat_r[:8] = quat[:8]  # no rotation
    quat_r[8:12] = -quat[8:12]  # the same rotation, the other sign
    xmat = np.empty((64, 3, 3))
    want = np.zeros((64, 6))
    for b in range(64):
        mujoco.mju_quat2Mat(xmat[b].reshape(9), quat[b])
        local = np.empty(3)
        mujoco.mju_subQuat(local, quat_r[b], quat[b])
        want[b, 3:] = xmat[b] @ local
    got = np.zeros((64, 6))
    orientation_error(quat, quat_r, xmat, got)
    np.testing.assert_allclose(got, want, atol=1e-12)
    assert np.all(got[:12] == 0.0)


def test_position_only_step_is_the_kernels_composed_bit_for_bit() -> None:
    """The 3-D case: SiteChain's position and Jacobian, the rate kernel, the Euler step, exactly
    as composed here (the orientation machinery takes no part)."""
    from admittance_bench.control.clik import dls_rate, integrate, transpose_rate
    from admittance_bench.kinematics.chain import SiteChain

    model = baxter_model()
    rng = np.random.default_rng(8)
    for method, gain in (("transpose", 20.0), ("dls", 50.0)):
        clik = Clik(model, ARM_JOINTS, gain=gain, method=method, damping=0.05)
        chain = SiteChain(model, clik.site_id, clik.joints)
        q0 = clik.joints.lower + (clik.joints.upper - clik.joints.lower) * rng.uniform(
            0.3, 0.7, (4, 7)
        )
        clik.reset(q0)
        hold = np.tile(model.qpos0, (4, 1))
        q, dq, ddq = q0.copy(), np.zeros((4, 7)), np.zeros((4, 7))
        for i in range(30):
            x_r = np.array([0.7, -0.3, 1.0]) + 0.01 * rng.normal(size=(4, 3))
            dx = 0.1 * rng.normal(size=(4, 3)) if method == "dls" else None
            got = clik.step(x_r, 0.002, dx_r=dx)
            chain.run(hold, q)
            err = x_r - chain.pos
            if method == "transpose":
                rate = transpose_rate(chain.jacp.copy(), np.full(3, gain), err)
            else:
                rate = dls_rate(chain.jacp.copy(), dx + gain * err, 0.05**2)[0]
            integrate(q, rate, 0.002, clik.joints.lower, clik.joints.upper, True, dq, ddq, i == 0)
            for a, b in zip(got, (q, dq, ddq), strict=True):
                np.testing.assert_array_equal(a, b)


def test_baxter_reaches_a_pose_with_the_hand_turned_down_and_its_orientation_error_decays():
    """From home, the right hand goes to (0.75, -0.35, 0.95) m with its z-axis turned from +x to
    -z: position and orientation both converge, the angle falling at CLIK's rate."""
    from admittance_bench.robot import RIGHT_ARM

    model = mujoco.MjModel.from_xml_path(str(assets_dir() / "baxter.xml"))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    clik = Clik(model, RIGHT_ARM, gain=5.0, method="dls", damping=0.05, orientation=True,
                orientation_weight=0.3)  # fmt: skip
    adr = [model.joint(j).qposadr[0] for j in RIGHT_ARM]
    clik.reset(data.qpos[adr][None], hold=data.qpos[None].copy())
    turn = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # +90 deg about y
    target = turn @ data.site_xmat[clik.site_id].reshape(3, 3)
    quat_r = np.empty(4)
    mujoco.mju_mat2Quat(quat_r, target.ravel())
    x_r = np.array([[0.75, -0.35, 0.95]])
    angles, local = [], np.empty(3)
    for _ in range(8000):
        q_r, _, _ = clik.step(x_r, 0.002, quat_r=quat_r[None])
        mujoco.mju_subQuat(local, quat_r, clik.forward_kinematics(q_r)[1][0])
        angles.append(float(np.linalg.norm(local)))
    pos, _ = clik.forward_kinematics(q_r)
    assert np.linalg.norm(pos - x_r) < 1e-6 and angles[-1] < 1e-6
    hand = mujoco.MjData(model)  # MuJoCo's own kinematics at the solution agree
    hand.qpos[:] = data.qpos
    hand.qpos[adr] = q_r[0]
    mujoco.mj_kinematics(model, hand)
    np.testing.assert_allclose(hand.site_xmat[clik.site_id].reshape(3, 3), target, atol=1e-6)
    # the error decays: each second (500 steps) takes at least half of what is left
    assert angles[0] > 1.5
    steps = [i for i in range(0, 7500, 500) if angles[i] > 1e-12]
    assert len(steps) > 4 and all(angles[i + 500] < 0.5 * angles[i] for i in steps), angles[::500]
