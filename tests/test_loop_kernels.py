"""The compiled physics-rate pieces (``control/loop_kernels.py``) against the numpy expressions
of the contact loop they stand for: the same inputs give the same bits, at B = 1 and batched, on
random rows, on rows with (signed) zeros, and on a real hand Jacobian and contact reading."""

from __future__ import annotations

import numpy as np
import pytest

from admittance_bench.control import loop_kernels as lk
from admittance_bench.env.arm import ArmHold, _hold_torque

SIZES = [1, 3, 64]


def rows(rng: np.random.Generator, *shape: int, zeros: bool = False) -> np.ndarray:
    """Random values over several decades (and, with ``zeros``, some +0.0 and -0.0 entries)."""
    a = rng.normal(size=shape) * 10.0 ** rng.integers(-6, 4, size=shape)
    if zeros:
        mask = rng.random(shape)
        a[mask < 0.2] = 0.0
        a[mask > 0.8] = -0.0
    return a


def unit_rows(rng: np.random.Generator, b: int) -> np.ndarray:
    u = rng.normal(size=(b, 3))
    return u / np.linalg.norm(u, axis=1)[:, None]


def same_bits(a: np.ndarray, b: np.ndarray) -> None:
    """Equal bit for bit, the sign of zeros and NaN payloads included."""
    assert a.shape == b.shape and a.dtype == b.dtype
    np.testing.assert_array_equal(a.view(np.uint64), b.view(np.uint64))


@pytest.mark.parametrize("b", SIZES)
@pytest.mark.parametrize("velocity", [False, True])
def test_reference_point(b: int, velocity: bool) -> None:
    rng = np.random.default_rng(b)
    p0, u = rows(rng, b, 3), unit_rows(rng, b)
    x_f, x0, v_f = rows(rng, b), rows(rng, b), rows(rng, b, zeros=True)
    p_f, dx = np.empty((b, 3)), np.full((b, 3), 7.0)
    lk.reference_point(p0, x_f, x0, u, v_f, p_f, dx, velocity)
    same_bits(p_f, p0 + (x_f - x0)[:, None] * u)
    same_bits(dx, v_f[:, None] * u if velocity else np.full((b, 3), 7.0))


@pytest.mark.parametrize("b", SIZES)
@pytest.mark.parametrize("zeros", [False, True])
def test_along_is_numpys_row_sum(b: int, zeros: bool) -> None:
    rng = np.random.default_rng(10 + b)
    a, u = rows(rng, b, 3, zeros=zeros), rows(rng, b, 3, zeros=zeros)
    out = np.empty(b)
    lk.along(a, u, out)
    same_bits(out, np.sum(a * u, axis=1))


def test_along_keeps_numpys_sign_of_a_zero_sum() -> None:
    a = np.array([[-0.0, -0.0, -0.0], [1.0, -1.0, 0.0]])
    u = np.ones((2, 3))
    out = np.empty(2)
    lk.along(a, u, out)
    same_bits(out, np.sum(a * u, axis=1))  # numpy starts from +0.0: (+0) + (-0) = +0


@pytest.mark.parametrize("b", SIZES)
def test_averaged_sums(b: int) -> None:
    rng = np.random.default_rng(20 + b)
    hand, p_s, u = rows(rng, b, 3), rows(rng, b, 3), unit_rows(rng, b)
    f_e = rows(rng, b, 3, zeros=True)
    sums, held = rows(rng, 2, b), rng.random(b) < 0.7
    want_sums, want_held = sums.copy(), held.copy()
    f_u = np.sum(u * f_e, axis=1)  # the loop's expressions
    want_sums[0] += np.sum((hand - p_s) * u, axis=1)
    want_sums[1] += f_u
    want_held[:] &= f_u < 0.0
    lk.averaged_sums(hand, p_s, u, f_e, sums, held)
    same_bits(sums, want_sums)
    np.testing.assert_array_equal(held, want_held)


def numpy_tau_e(jac, f_e, push, u, with_push):
    """The contact loop's J^T f_e (and push), as numpy computes it."""
    tau_e = np.matmul(jac.transpose(0, 2, 1), f_e[:, :, None])[:, :, 0]
    if with_push:
        f_p = push[:, None] * u
        tau_e = tau_e - np.matmul(jac.transpose(0, 2, 1), f_p[:, :, None])[:, :, 0]
    return tau_e


@pytest.mark.parametrize("b", SIZES)
@pytest.mark.parametrize("with_push", [False, True])
def test_transpose_force(b: int, with_push: bool) -> None:
    rng = np.random.default_rng(30 + b)
    jac, f_e = rows(rng, b, 3, 7), rows(rng, b, 3, zeros=True)
    push, u = rows(rng, b), unit_rows(rng, b)
    out = np.empty((b, 7))
    lk.transpose_force(jac, f_e, push, u, with_push, out)
    want = numpy_tau_e(jac, f_e, push, u, with_push)
    # a float order numpy's matmul may choose differently (BLAS): the largest difference shown
    diff = np.max(np.abs(out - want) / np.maximum(np.abs(want), 1e-300))
    assert np.array_equal(out, want), f"largest relative difference {diff:.3g}"


def test_transpose_force_on_a_real_hand_jacobian_and_reading() -> None:
    from admittance_bench import suite
    from admittance_bench.env.physics import physics
    from admittance_bench.robot import RIGHT_ARM

    env = suite.load("contact", {"random": 0})
    env.reset()
    sim = physics(env.physics.model.ptr, 1, RIGHT_ARM)
    sim.reset("home")
    jac = np.ascontiguousarray(sim.hand_jacobian())
    f_e = np.array([[-12.5, 0.25, -3.0]])
    out = np.empty((1, 7))
    lk.transpose_force(jac, f_e, np.array([4.0]), np.array([[1.0, 0.0, 0.0]]), True, out)
    same_bits(out, numpy_tau_e(jac, f_e, np.array([4.0]), np.array([[1.0, 0.0, 0.0]]), True))


@pytest.mark.parametrize("b", SIZES)
def test_held_torque_is_the_hold_minus_tau_e(b: int) -> None:
    rng = np.random.default_rng(40 + b)
    nq, nv, n = 19, 17, 7
    held = np.array([0, 2, 6])
    q_hold, kp, kd = rows(rng, 3), np.abs(rows(rng, 3)), np.abs(rows(rng, 3))
    qpos_adr, dof_adr = np.array([7, 9, 12]), np.array([5, 8, 11])
    qpos, qvel, bias = rows(rng, b, nq), rows(rng, b, nv), rows(rng, b, nv)
    tau_e, tau = rows(rng, b, n, zeros=True), rows(rng, b, n)
    want = tau.copy()
    hold = _hold_torque(q_hold, kp, kd, qpos_adr, dof_adr, qpos, qvel, bias)
    want[:, held] = hold - tau_e[:, held]
    lk.held_torque(q_hold, kp, kd, qpos_adr, dof_adr, qpos, qvel, bias, tau_e, held, tau)
    same_bits(tau, want)
    # and the hold part by its definition: kp (q_hold - q) - kd dq + bias
    by_hand = kp * (q_hold - qpos[:, qpos_adr]) - kd * qvel[:, dof_adr] + bias[:, dof_adr]
    same_bits(tau[:, held], by_hand - tau_e[:, held])


def test_held_torque_matches_an_arm_hold() -> None:
    import mujoco

    from admittance_bench.assets import scene_path
    from admittance_bench.env.sim import load_model
    from admittance_bench.robot import RIGHT_ARM

    model = load_model(scene_path("scene_contact.xml"))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    hold = ArmHold(model, RIGHT_ARM)
    hold.reset(data)
    data.qpos[hold.qpos_adr] += 0.01
    data.qvel[hold.dof_adr] = 0.3
    mujoco.mj_forward(model, data)
    held = np.arange(7)
    tau_e, tau = np.full((1, 7), 0.5), np.zeros((1, 7))
    lk.held_torque(hold.q_hold, hold.kp, hold.kd, hold.qpos_adr, hold.dof_adr, data.qpos[None],
                   data.qvel[None], data.qfrc_bias[None], tau_e, held, tau)  # fmt: skip
    same_bits(tau[0], hold.torque(data) - 0.5)


@pytest.mark.parametrize("b", SIZES)
def test_any_at_limit_is_the_numpy_test(b: int) -> None:
    from admittance_bench.env.physics import _any_at_limit

    rng = np.random.default_rng(50 + b)
    low, high = np.array([-50.0, -np.inf, -15.0]), np.array([50.0, np.inf, 15.0])
    for _ in range(50):
        torque = rng.uniform(-60.0, 60.0, size=(b, 3)) * (rng.random((b, 3)) < 0.1)
        torque[rng.random((b, 3)) < 0.05] = np.nan
        if rng.random() < 0.3:
            torque[rng.integers(b), 0] = 50.0  # exactly at the limit: MuJoCo's clamp
        want = bool(((torque <= low) | (torque >= high)).any())
        assert _any_at_limit(torque, low, high) == want
