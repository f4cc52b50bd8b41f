"""The suite's physics step (``BaxterPhysics.step``: the left arm's hold compiled, the MuJoCo
calls and the warning check in one loop) against what it replaces, one dm_control ``step(1)`` per
physics step with the hold's torques written before each: the same bits, the same errors."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
import pytest
from dm_control import mujoco as dm_mujoco
from dm_control.rl import control

from admittance_bench import suite
from admittance_bench.env.arm import ArmHold, hold_into


def reference_step(physics: Any, nstep: int) -> None:
    """The per-physics-step dm_control path: hold torques, then ``Physics.step(1)``."""
    hold = physics._hold
    for _ in range(nstep):
        physics.data.ctrl[hold.actuator] = hold.torque(physics.data.ptr)
        dm_mujoco.Physics.step(physics, 1)


def state(physics: Any) -> np.ndarray:
    d = physics.data
    return np.concatenate([d.qpos, d.qvel, d.ctrl, d.qacc, d.sensordata, [d.time]])


@pytest.mark.parametrize("name", ["contact", "press3d"])
@pytest.mark.parametrize("legacy_step", [True, False])
def test_step_is_bit_identical_to_the_per_step_dm_control_path(name: str, legacy_step: bool):
    envs = [suite.load(name, {"random": 0}, {"legacy_step": legacy_step}) for _ in range(2)]
    for env in envs:
        env.reset()
    rng = np.random.default_rng(1)
    spec = envs[0].action_spec()
    n = envs[0]._n_sub_steps
    for _ in range(30):
        action = rng.uniform(spec.minimum, spec.maximum)
        for env, step in zip(
            envs, (lambda p: p.step(n), lambda p: reference_step(p, n)), strict=True
        ):
            env.task.before_step(action, env.physics)
            step(env.physics)
        np.testing.assert_array_equal(state(envs[0].physics), state(envs[1].physics))
    assert state(envs[0].physics)[-1] == pytest.approx(30 * n * envs[0].physics.timestep())


def bad_ctrl(env: Any) -> None:
    env.reset()
    env.physics.set_arm_torque(np.full(7, np.nan))  # MuJoCo: mjWARN_BADCTRL, ctrl reset to 0


def test_a_new_mujoco_warning_raises_dm_controls_physics_error() -> None:
    messages = []
    for step in (lambda p: p.step(10), lambda p: reference_step(p, 10)):
        env = suite.load("contact", {"random": 0})
        bad_ctrl(env)
        with pytest.raises(control.PhysicsError) as err:
            step(env.physics)
        messages.append(str(err.value))
        assert env.physics.data.time == pytest.approx(env.physics.timestep())  # the first step
    assert messages[0] == messages[1] and "mjWARN_BADCTRL" in messages[0]


def test_suppressed_warnings_are_logged_as_dm_control_logs_them(monkeypatch) -> None:
    from absl import logging as absl_logging

    runs = []
    for step in (lambda p: p.step(10), lambda p: reference_step(p, 10)):
        logged: list[str] = []
        monkeypatch.setattr(absl_logging, "warning", lambda m, *a, out=logged: out.append(m))
        monkeypatch.setattr(absl_logging, "warn", lambda m, *a, out=logged: out.append(m))
        env = suite.load("contact", {"random": 0})
        bad_ctrl(env)  # the NaN stays in ctrl: a new warning at every physics step
        with env.physics.suppress_physics_errors():
            step(env.physics)
        runs.append((logged, state(env.physics)))
    assert runs[0][0] == runs[1][0]
    assert sum("mjWARN_BADCTRL" in m for m in runs[0][0]) == 10
    np.testing.assert_array_equal(runs[0][1], runs[1][1])


def test_hold_into_writes_the_hold_torque_bit_for_bit() -> None:
    env = suite.load("contact", {"random": 0})
    env.reset()
    hold: ArmHold = env.physics._hold
    d = env.physics.data.ptr
    rng = np.random.default_rng(2)
    d.qpos[:] += rng.normal(0.0, 0.1, d.qpos.size)
    d.qvel[:] = rng.normal(0.0, 1.0, d.qvel.size)
    mujoco.mj_forward(env.physics.model.ptr, d)
    ctrl = d.ctrl.copy()
    hold_into(ctrl, hold.actuator, hold.q_hold, hold.kp, hold.kd, hold.qpos_adr, hold.dof_adr,
              d.qpos, d.qvel, d.qfrc_bias)  # fmt: skip
    expected = d.ctrl.copy()
    expected[hold.actuator] = hold.torque(d)
    np.testing.assert_array_equal(ctrl, expected)
    # and by its definition: kp (q_hold - q) - kd dq + bias
    by_hand = (hold.kp * (hold.q_hold - d.qpos[hold.qpos_adr]) - hold.kd * d.qvel[hold.dof_adr]
               + d.qfrc_bias[hold.dof_adr])  # fmt: skip
    np.testing.assert_array_equal(ctrl[hold.actuator], by_hand)


@pytest.mark.parametrize("name", ["contact", "press3d", "wipe"])
def test_the_step_log_is_what_the_task_functions_give(name: str) -> None:
    env = suite.load(name, {"random": 0})
    env.reset()
    rng = np.random.default_rng(3)
    spec, task = env.action_spec(), env.task
    for _ in range(20):
        step = env.step(rng.uniform(spec.minimum, spec.maximum))
        log = {key: values[-1] for key, values in task._log.items()}
        physics = env.physics
        assert log["reward"] == step.reward == task.get_reward(physics)
        assert log["time"] == physics.time()
        assert log["x"] == physics.interaction_position()
        assert log["x_d"] == task.desired_position(physics.time())
        assert log["force_N"] == float(physics.contact()[0])
        if "cost" in log:
            assert log["cost"] == task.step_cost(physics)
            e_t = task.tangential_error(physics)
            assert log["path_error_m"] == float(np.linalg.norm(e_t))
