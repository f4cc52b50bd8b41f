"""The true F of the NN's approximation error is the arm's own dynamics, never the environment's."""

from __future__ import annotations

import mujoco
import numpy as np

from admittance_bench.assets import scene_path
from admittance_bench.env.arm import InverseDynamics
from admittance_bench.env.sim import load_model
from admittance_bench.robot import RIGHT_ARM


def test_inverse_dynamics_excludes_the_contact_plugin_at_a_pose_inside_the_surface() -> None:
    model = load_model(scene_path("scene_contact.xml"))
    joints = [model.joint(name) for name in RIGHT_ARM]
    qpos_adr = np.array([j.qposadr[0] for j in joints])
    dof_adr = np.array([j.dofadr[0] for j in joints])
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.keyframe("home").id)
    surface = model.site("compliant_surface").id
    hand = model.site("right_hand").id
    mujoco.mj_forward(model, data)
    # move the hand 2 cm through the surface at its MJCF pose along the normal (Jacobian-transpose
    # steps of all seven joints until the penetration exceeds 2 cm)
    for _ in range(200):
        mujoco.mj_forward(model, data)
        n = data.site_xmat[surface].reshape(3, 3)[:, 2]
        if n @ (data.site_xpos[surface] - data.site_xpos[hand]) > 0.02:
            break
        jac = np.zeros((3, model.nv))
        mujoco.mj_jacSite(model, data, jac, None, hand)
        data.qpos[qpos_adr] += 0.02 * jac[:, dof_adr].T @ (-n)
    mujoco.mj_forward(model, data)
    assert np.abs(data.qfrc_passive[dof_adr]).max() > 1.0  # the environment pushes here

    dalpha = np.linspace(-1.0, 1.0, len(RIGHT_ARM))
    oracle = InverseDynamics(model, qpos_adr, dof_adr)
    F = oracle(data.qpos.copy(), np.zeros(model.nv), dalpha)
    # independent: M(q) alpha' + bias at rest, no passive forces (q' = 0: no joint damping)
    ref = mujoco.MjData(model)
    ref.qpos[:] = data.qpos
    mujoco.mj_forward(model, ref)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, ref, full)
    qacc = np.zeros(model.nv)
    qacc[dof_adr] = dalpha
    expected = (full @ qacc + ref.qfrc_bias)[dof_adr]
    np.testing.assert_allclose(F, expected, rtol=1e-9, atol=1e-9)
