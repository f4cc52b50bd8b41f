"""PD + gravity and computed torque on the small arm: against MuJoCo's own forward dynamics."""

import mujoco
import numpy as np
import pytest
from arm7_mjcf import ARM_JOINTS, arm7_model

from admittance_bench.control.baselines import (
    ComputedTorqueController,
    PdGravityController,
)
from admittance_bench.control.interfaces import InnerController
from admittance_bench.errors import ConfigError

ZERO = np.zeros((1, 7))


def _reference(t: float, q0: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    w = np.linspace(0.5, 1.5, 7)
    return q0 + 0.3 * np.sin(w * t), 0.3 * w * np.cos(w * t), -0.3 * w**2 * np.sin(w * t)


def _simulate(model, ctrl, steps=1500):
    """Closed loop at the physics rate; returns max |q_r − q| and the per-step residuals
    (v_{k+1} − v_k)/h − a_k of the commanded acceleration a_k (computed torque's law)."""
    data = mujoco.MjData(model)
    adr = ctrl.dynamics.joints.qpos_adr
    q0 = np.full(7, 0.2)
    data.qpos[adr] = q0
    data.qvel[adr] = _reference(0.0, q0)[1]
    ctrl.reset(1, 0)
    err, resid, h = 0.0, 0.0, model.opt.timestep
    for _ in range(steps):
        q_r, dq_r, ddq_r = (x[None] for x in _reference(data.time, q0))
        q, dq = data.qpos[adr][None].copy(), data.qvel[adr][None].copy()
        data.ctrl[:] = ctrl.torque(q, dq, q_r, dq_r, ddq_r, ZERO, h)[0]
        mujoco.mj_step(model, data)
        if isinstance(ctrl, ComputedTorqueController):
            acc = ddq_r + ctrl.kd * (dq_r - dq) + ctrl.kp * (q_r - q)
            resid = max(resid, np.abs((data.qvel[adr] - dq[0]) / h - acc[0]).max())
        err = max(err, np.abs(_reference(data.time, q0)[0] - data.qpos[adr]).max())
    return err, resid


def test_pd_gravity_term_equals_qfrc_bias_at_zero_velocity():
    model = arm7_model()
    pd = PdGravityController(model, ARM_JOINTS)
    rng = np.random.default_rng(0)
    q = rng.uniform(-1.0, 1.0, (4, 7))
    pd.reset(4, 0)
    g = pd.dynamics.gravity(q)
    data = mujoco.MjData(model)
    for b in range(4):
        data.qpos[pd.dynamics.joints.qpos_adr] = q[b]
        data.qvel[:] = 0.0
        mujoco.mj_forward(model, data)
        np.testing.assert_allclose(g[b], data.qfrc_bias[pd.dynamics.joints.dof_adr], atol=1e-12)
    tau = pd.torque(
        q, np.zeros((4, 7)), q, np.zeros((4, 7)), np.zeros((4, 7)), np.zeros((4, 7)), 1e-3
    )
    np.testing.assert_allclose(tau, g, atol=1e-12)  # zero error: gravity only


@pytest.mark.parametrize("integrator", ["Euler", "implicitfast"])
def test_computed_torque_imposes_the_acceleration_exactly(integrator):
    model = arm7_model(damping=0.5, armature=0.01)
    model.opt.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{integrator.upper()}")
    err, resid = _simulate(model, ComputedTorqueController(model, ARM_JOINTS))
    assert resid < 1e-8  # (v_{k+1} − v_k)/h equals the commanded acceleration
    pd_err, _ = _simulate(model, PdGravityController(model, ARM_JOINTS))
    assert err < 1e-4 < pd_err  # what is left is the reference's own discretization


def test_computed_torque_continuous_mode_matches_forward_qacc():
    model = arm7_model(damping=0.5, armature=0.01)
    ct = ComputedTorqueController(model, ARM_JOINTS, discrete=False)
    ct.reset(1, 0)
    rng = np.random.default_rng(1)
    q, dq, q_r, dq_r, ddq_r = (rng.uniform(-0.5, 0.5, (1, 7)) for _ in range(5))
    tau_e = rng.uniform(-1, 1, (1, 7))
    tau = ct.torque(q, dq, q_r, dq_r, ddq_r, tau_e, 1e-3)
    data = mujoco.MjData(model)
    adr = ct.dynamics.joints
    data.qpos[adr.qpos_adr], data.qvel[adr.dof_adr] = q[0], dq[0]
    data.ctrl[:] = tau[0]
    data.qfrc_applied[adr.dof_adr] = tau_e[0]  # the interaction torque acting on the robot
    mujoco.mj_forward(model, data)
    acc = ddq_r + ct.kd * (dq_r - dq) + ct.kp * (q_r - q)
    np.testing.assert_allclose(data.qacc[adr.dof_adr], acc[0], atol=1e-9)


@pytest.mark.parametrize("cls", [PdGravityController, ComputedTorqueController])
def test_batched_equals_single_runs(cls):
    model = arm7_model(damping=0.3)
    rng = np.random.default_rng(3)
    args = [rng.uniform(-0.5, 0.5, (3, 7)) for _ in range(6)]
    hold = np.tile(model.qpos0, (3, 1))
    hold[:, 0] = [0.1, 0.2, 0.3]  # the head joint, not controlled
    ctrl = cls(model, ARM_JOINTS)
    assert isinstance(ctrl, InnerController)
    ctrl.reset(3, 0, hold=hold)
    batched = ctrl.torque(*args, 1e-3)
    for b in range(3):
        single = cls(model, ARM_JOINTS)
        single.reset(1, 0, hold=hold[b])
        out = single.torque(*(a[b : b + 1] for a in args), 1e-3)
        np.testing.assert_allclose(batched[b : b + 1], out, rtol=1e-13, atol=1e-13)


def test_bad_configuration_raises():
    model = arm7_model()
    with pytest.raises(
        ConfigError, match=r"^inner.kp=\[1.0, 2.0\] is invalid: allowed is \(7,\) values"
    ):
        PdGravityController(model, ARM_JOINTS, kp=[1.0, 2.0])
    with pytest.raises(ConfigError, match=r"inner.kd=\[-1.0, -1.0"):
        ComputedTorqueController(model, ARM_JOINTS, kd=-1.0)
    ct = ComputedTorqueController(model, ARM_JOINTS)
    ct.reset(2, 0)
    with pytest.raises(ConfigError, match=r"^q.shape=\(1, 7\) is invalid: allowed is \(2, 7\)$"):
        ct.torque(*([np.zeros((1, 7))] * 6), 1e-3)
