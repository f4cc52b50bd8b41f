"""press3d and wipe as dm_control tasks: the surface placed at its configured pose through the
hand's start point, observations against the physics, the path reference in closed form, reward
and metrics recomputed from the observations, friction against the slip."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from admittance_bench import suite
from admittance_bench.robot import RIGHT_ARM
from admittance_bench.run.surface_task import surface_normal

KD = np.array([10.0, 20.0, 5.0, 5.0, 0.2, 0.2, 0.05])  # joint damping of the push agent [N m s]


def push(env, step, force_N: float, along: tuple = (0.0, 0.0, 0.0)) -> np.ndarray:
    """Gravity compensation, J^T of a push of ``force_N`` into the surface plus ``along`` [N]
    (world), and joint damping: torques (7,) [N m]."""
    physics = env.physics
    model, data = physics.model.ptr, physics.data.ptr
    jac = np.zeros((3, model.nv))
    mujoco.mj_jacSite(model, data, jac, None, model.site("right_hand").id)
    dofs = [model.jnt_dofadr[model.joint(j).id] for j in RIGHT_ARM]
    o = step.observation
    wrench = -force_N * o["surface_normal"] + np.asarray(along)
    gravity = physics.named.data.qfrc_bias[list(RIGHT_ARM)]
    return gravity + jac[:, dofs].T @ wrench - KD * o["dq"]


@pytest.mark.parametrize(
    ("overrides", "surface", "tilt"),
    [
        ([], "table", 0.0),
        (["experiment.press3d.tilt_deg=15", "experiment.press3d.gap_m=0.01"], "table", 15.0),
        (["experiment.press3d.surface=wall"], "wall", 0.0),
    ],
)
def test_surface_at_its_pose_through_the_hands_start_point(overrides, surface, tilt) -> None:
    env = suite.load("press3d", {"random": 0, "time_limit": 0.05, "overrides": overrides})
    o = env.reset().observation
    normal = surface_normal(surface, tilt)
    np.testing.assert_allclose(o["surface_normal"], normal, atol=1e-12)
    gap = 0.01 if "experiment.press3d.gap_m=0.01" in overrides else 0.0
    physics = env.physics
    surface_pos = physics.named.data.site_xpos["compliant_surface"]
    np.testing.assert_allclose(surface_pos, env.task.p_start - gap * normal, atol=1e-12)
    np.testing.assert_allclose(o["hand_pos"], env.task.p_start, atol=1e-12)  # no start noise
    np.testing.assert_allclose(o["x"], [-gap], atol=1e-12)  # x = u . (p_hand - p_surface)
    np.testing.assert_allclose(o["path_ref"], env.task.p_start, atol=1e-15)  # press3d: held
    keyframe = "home" if surface == "wall" else "table"
    assert env.task.keyframe == keyframe
    env.reset()  # a second episode puts it at the same place
    np.testing.assert_allclose(
        physics.named.data.site_xpos["compliant_surface"], surface_pos, atol=1e-12
    )


def test_reward_metrics_and_path_from_the_observations() -> None:
    """wipe's line: path_ref = p0 + (L/2)(1 - cos(2 v (t - t0) / L)) t1 with t1 the world y in
    the table's plane; reward exp(-cost / 1e-3) with the cost from the observations; the metrics
    are those of the logged observations."""
    at = "experiment.wipe."
    overrides = [at + "path_start_s=0.1", at + "eval_start_s=0.2", at + "path_speed_m_s=0.1"]
    env = suite.load("wipe", {"time_limit": 0.6, "overrides": overrides})
    step = env.reset()
    p0 = step.observation["hand_pos"].copy()
    times, path_errors, forces, costs = [], [], [], []
    while not step.last():
        step = env.step(push(env, step, 20.0))
        o = step.observation
        t = o["time"][0]
        s = 0.05 * (1.0 - np.cos(2 * 0.1 * max(t - 0.1, 0.0) / 0.1))
        np.testing.assert_allclose(o["path_ref"], p0 + s * np.array([0.0, 1.0, 0.0]), atol=1e-12)
        n = o["surface_normal"]
        e = o["hand_pos"] - o["path_ref"]
        e_t = e - (e @ n) * n
        x_d = 0.02 * 0.98 ** round(t / 0.01)
        assert o["x_d"][0] == pytest.approx(x_d, rel=1e-12)
        cost = (o["x"][0] - x_d) ** 2 + e_t @ e_t + (o["force"][0] / 1000.0) ** 2
        assert step.reward == pytest.approx(np.exp(-cost / 1e-3), rel=1e-9)
        f = env.physics.contact()
        np.testing.assert_array_equal(o["force"], f[:1])
        np.testing.assert_array_equal(o["friction"], env.physics.friction())
        times.append(t)
        path_errors.append(np.linalg.norm(e_t))
        forces.append(o["force"][0])
        costs.append(cost)
    metrics = env.task.episode_metrics()
    inside = np.array(times) >= 0.2 - 1e-9
    assert metrics["path_error_rms_m"] == pytest.approx(
        np.sqrt(np.mean(np.square(path_errors)[inside])), rel=1e-9
    )
    assert metrics["contact_loss_fraction"] == np.mean(np.array(forces)[inside] >= 0.0)
    assert metrics["cost"] == pytest.approx(np.sum(costs), rel=1e-9)
    assert metrics["force_final_abs_N"] == pytest.approx(abs(forces[-1]), rel=1e-12)
    assert -22.0 < forces[-1] < -15.0  # the surface holds the 20 N push
    assert metrics["steps"] == 60


def test_wipe_friction_opposes_the_slip() -> None:
    """Pushed 20 N into the table (Coulomb 0.3, viscous 10 N s/m by default) and dragged along
    +y, the hand feels friction in the table's plane against its velocity there."""
    env = suite.load("wipe", {"time_limit": 0.4})
    step = env.reset()
    seen = 0
    while not step.last():
        step = env.step(push(env, step, 20.0, along=np.array([0.0, 15.0, 0.0])))
        o = step.observation
        jac = np.zeros((3, env.physics.model.nv))
        model = env.physics.model.ptr
        mujoco.mj_jacSite(model, env.physics.data.ptr, jac, None, model.site("right_hand").id)
        v = jac @ env.physics.data.qvel  # the hand's velocity [m/s]
        n = o["surface_normal"]
        v_t = v - (v @ n) * n
        friction = o["friction"]
        assert abs(friction @ n) < 1e-9  # tangential
        if o["force"][0] < 0.0 and np.linalg.norm(v_t) > 1e-3:
            assert friction @ v_t < 0.0
            seen += 1
    assert seen > 10
