"""Tangential friction of the contact plugin (and its twin) against closed forms.

F_t = -(c_v + mu |f| / max(|v_t|, v_slip)) v_t on the hand, in contact only, with v_t the hand's
velocity relative to the surface projected on the surface plane; the wall gets the reaction.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from compliant_cases import NORMAL, WALL_POS, scene_config, slider_xml
from plugin_attributes import environment_of

from admittance_bench.env.compliant import ConstantProfile, EnvironmentModel, tangential_velocity
from admittance_bench.errors import ConfigError

K, C = 800.0, 15.0
FRICTION = {"friction_viscous": "12", "friction_coulomb": "0.4", "slip_velocity": "0.02"}
# two unit vectors of the surface plane (orthogonal to NORMAL = [-0.8, 0.36, 0.48])
T1 = np.array([0.6, 0.48, 0.64])
T2 = np.cross(NORMAL, T1)


def make(friction: dict[str, str]) -> tuple[mujoco.MjModel, mujoco.MjData]:
    config = {"profile": "constant", "stiffness": repr(K), "damping": repr(C), **friction}
    model = mujoco.MjModel.from_xml_string(slider_xml(scene_config(config)))
    return model, mujoco.MjData(model)


def at(
    model: mujoco.MjModel, d: mujoco.MjData, depth: float, v_hand: np.ndarray, v_wall: np.ndarray
) -> None:
    """The hand ``depth`` [m] inside the wall (negative: outside), both moving [m/s]."""
    d.qpos[:] = 0.0
    d.qpos[0:3] = WALL_POS - depth * NORMAL
    d.qvel[0:3], d.qvel[3:6] = v_hand, v_wall
    mujoco.mj_forward(model, d)


def test_basis_is_tangent() -> None:
    assert abs(T1 @ NORMAL) < 1e-15 and abs(np.linalg.norm(T1) - 1) < 1e-15
    assert abs(T2 @ NORMAL) < 1e-15 and abs(np.linalg.norm(T2) - 1) < 1e-15


@pytest.mark.parametrize("speed", [0.5, 0.005])  # above and below the slip velocity 0.02 m/s
def test_sliding_site_gets_exactly_the_viscous_and_coulomb_force(speed: float) -> None:
    model, d = make(FRICTION)
    depth, rate = 0.01, 0.03  # 1 cm inside, moving in at 3 cm/s
    v_t = speed * (0.8 * T1 + 0.6 * T2)  # |v_t| = speed
    wall = np.array([0.05, -0.1, 0.2])  # the wall moves too: only the relative velocity counts
    at(model, d, depth, wall + v_t - rate * NORMAL, wall)
    f = -(K * depth + C * rate)  # -8.45 N along u
    coulomb = 0.4 * abs(f) / max(speed, 0.02)
    F_t = -(12.0 + coulomb) * v_t
    np.testing.assert_allclose(d.sensordata[0], f, rtol=1e-12)
    np.testing.assert_allclose(d.sensordata[5:8], F_t, rtol=1e-12, atol=1e-14)
    F = -f * NORMAL + F_t
    np.testing.assert_allclose(d.qfrc_passive[0:3], F, rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(d.qfrc_passive[3:6], -F, rtol=1e-12, atol=1e-13)
    # above the slip velocity, the Coulomb part is mu |f| whatever the speed
    if speed > 0.02:
        assert np.linalg.norm(F_t + 12.0 * v_t) == pytest.approx(0.4 * abs(f), rel=1e-12)


def test_no_friction_out_of_contact() -> None:
    model, d = make(FRICTION)
    at(model, d, -0.002, 0.7 * T1 + 0.2 * NORMAL, np.zeros(3))  # 2 mm outside, sliding
    assert d.sensordata[0] == 0.0 and not d.sensordata[5:8].any()
    assert not d.qfrc_passive.any()


def test_friction_opposes_the_relative_tangential_velocity() -> None:
    model, d = make(FRICTION)
    env = environment_of(model)
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(100):
        v_hand, v_wall = rng.normal(0, 0.3, 3), rng.normal(0, 0.3, 3)
        at(model, d, float(rng.uniform(0.001, 0.02)), v_hand, v_wall)
        F_t = d.sensordata[5:8]
        v_t = tangential_velocity(NORMAL, v_hand - v_wall)
        assert F_t @ v_t < 0 and abs(F_t @ NORMAL) < 1e-12 * np.linalg.norm(F_t)
        # antiparallel to v_t: F_t = -a v_t with a = c_v + mu |f| / max(|v_t|, v_slip)
        a = 12.0 + 0.4 * abs(d.sensordata[0]) / max(np.linalg.norm(v_t), 0.02)
        np.testing.assert_allclose(F_t, -a * v_t, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(F_t, env.friction(d.sensordata[1], d.sensordata[0], v_t),
                                   rtol=1e-12, atol=1e-14)  # fmt: skip
        checked += 1
    assert checked == 100


def test_zero_friction_is_the_frictionless_law_bit_for_bit() -> None:
    zero = {"friction_viscous": "0", "friction_coulomb": "0", "slip_velocity": "0.5"}
    (m0, d0), (m1, d1) = make({}), make(zero)
    rng = np.random.default_rng(5)
    for data in (d0, d1):  # a sliding, bouncing start: the hand 1 cm in, moving 1 m/s along T1
        data.qpos[0:3] = WALL_POS - 0.01 * NORMAL
        data.qvel[0:3] = T1 + 0.1 * NORMAL
    touched = 0
    for _ in range(400):
        mujoco.mj_forward(m0, d0)
        mujoco.mj_forward(m1, d1)
        assert np.array_equal(d0.sensordata, d1.sensordata)
        assert not d1.sensordata[5:8].any()
        # the frictionless law as applied before friction existed: -f n on the slides, exactly
        n = d1.site_xmat[m1.site("surface").id].reshape(3, 3)[:, 2]
        assert np.array_equal(d1.qfrc_passive[0:3], -d1.sensordata[0] * n)
        assert np.array_equal(d0.qfrc_passive, d1.qfrc_passive)
        touched += d1.sensordata[0] < 0
        kick = rng.normal(0, 0.01, 6)
        for model, data in ((m0, d0), (m1, d1)):
            data.qvel[:] += kick
            mujoco.mj_step(model, data)
        assert np.array_equal(d0.qpos, d1.qpos) and np.array_equal(d0.qvel, d1.qvel)
    assert touched > 10


def test_twin_closed_forms_and_checks() -> None:
    env = EnvironmentModel(ConstantProfile(K, C), friction_viscous=2.0, friction_coulomb=0.5,
                           slip_velocity=0.1)  # fmt: skip
    v_t = np.array([[0.3, 0.4, 0.0], [0.03, 0.04, 0.0], [0.3, 0.4, 0.0]])  # |v_t| 0.5, 0.05
    F = env.friction(np.array([0.01, 0.01, -0.01]), np.array([-10.0, -10.0, 0.0]), v_t)
    np.testing.assert_allclose(F[0], -(2.0 + 0.5 * 10.0 / 0.5) * v_t[0], rtol=1e-15)
    np.testing.assert_allclose(F[1], -(2.0 + 0.5 * 10.0 / 0.1) * v_t[1], rtol=1e-15)
    assert not F[2].any()  # out of contact
    np.testing.assert_allclose(
        tangential_velocity(NORMAL, 2.0 * NORMAL + T1), T1, rtol=0, atol=1e-15
    )
    with pytest.raises(ConfigError, match=r"^config 'slip_velocity' = '0.0' is out of range"):
        EnvironmentModel(ConstantProfile(K, C), slip_velocity=0.0)
