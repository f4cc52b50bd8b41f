"""The simulation owner: loading with config replacement, accessors, divergence checks."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from admittance_bench.assets import scene_path
from admittance_bench.env.presets import plugin_config
from admittance_bench.env.sim import Simulation, load_model
from admittance_bench.errors import DivergenceError, ModelError
from admittance_bench.robot import RIGHT_ARM
from admittance_bench.run.compose import compose_config


def test_env_config_replaces_the_plugin_attributes_and_timestep() -> None:
    env = compose_config(["env=constant"]).env
    model = load_model(
        scene_path("scene_contact.xml"), plugin_config=plugin_config(env), timestep=0.001
    )
    assert model.opt.timestep == 0.001
    sim = Simulation(model, RIGHT_ARM)
    sim.reset("home")
    _, _, K, C, _ = sim.contact()
    assert K == pytest.approx(1.165 * 1000) and C == pytest.approx(0.165 * 1000)


def test_missing_file_and_rejected_plugin_config_are_one_line_errors(tmp_path) -> None:
    with pytest.raises(ModelError, match="does not exist"):
        load_model(tmp_path / "nope.xml")
    env = compose_config(["env=constant", "env.damping=-1"]).env
    with pytest.raises(ModelError) as err:
        load_model(scene_path("scene_contact.xml"), plugin_config=plugin_config(env))
    assert "damping" in str(err.value) and "\n" not in str(err.value)


def test_hand_jacobian_matches_finite_differences() -> None:
    sim = Simulation(load_model(scene_path("scene.xml")), RIGHT_ARM)
    sim.reset("home")
    jac = sim.hand_jacobian()
    eps = 1e-6
    for i, adr in enumerate(sim.qpos_adr):
        data = mujoco.MjData(sim.model)
        data.qpos[:] = sim.data.qpos
        data.qpos[adr] += eps
        mujoco.mj_kinematics(sim.model, data)
        fd = (data.site_xpos[sim.site] - sim.data.site_xpos[sim.site]) / eps
        np.testing.assert_allclose(jac[:, i], fd, atol=1e-5)


def test_hand_jacobian_after_steps_is_mj_jac_site_at_the_derived_fields_state() -> None:
    sim = Simulation(load_model(scene_path("scene_contact.xml")), RIGHT_ARM)
    sim.reset("home")
    rng = np.random.default_rng(0)
    for _ in range(5):
        for _ in range(20):
            sim.step(rng.uniform(-20, 20, len(RIGHT_ARM)))
        jacp = np.zeros((3, sim.model.nv))
        mujoco.mj_jacSite(sim.model, sim.data, jacp, None, sim.site)  # same data, after mj_step
        np.testing.assert_allclose(sim.hand_jacobian(), jacp[:, sim.dof_adr], rtol=0, atol=1e-12)


def test_place_surface_puts_the_site_at_the_point_with_normal_against_u() -> None:
    sim = Simulation(load_model(scene_path("scene_contact.xml")), RIGHT_ARM)
    sim.reset("home")
    u = np.array([-0.2, 0.1, -0.97])
    u /= np.linalg.norm(u)
    point = sim.hand_position() + 0.03 * u
    sim.place_surface("compliant_surface", point, u)
    site = sim.model.site("compliant_surface").id
    np.testing.assert_allclose(sim.data.site_xpos[site], point, atol=1e-12)
    np.testing.assert_allclose(sim.data.site_xmat[site].reshape(3, 3)[:, 2], -u, atol=1e-12)
    # 3 cm outside: the plugin reports a penetration of -3 cm and no force
    f, delta = sim.contact()[:2]
    assert f == 0.0 and delta == pytest.approx(-0.03, abs=1e-9)


def test_check_raises_on_nan_and_on_any_mujoco_warning() -> None:
    sim = Simulation(load_model(scene_path("scene.xml")), RIGHT_ARM)
    sim.reset("home")
    sim.check()  # a clean state passes
    sim.data.warning[int(mujoco.mjtWarning.mjWARN_BADQACC)].number = 1
    with pytest.raises(DivergenceError, match="mjWARN_BADQACC"):
        sim.check()
    sim.reset("home")
    sim.data.qvel[3] = np.nan
    with pytest.raises(DivergenceError, match="non-finite"):
        sim.check()
