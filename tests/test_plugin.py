"""The native plugin admittance_bench.compliant_env against the numpy reference and ground truth."""

from __future__ import annotations

import subprocess
import sys
import zlib

import mujoco
import mujoco.rollout
import numpy as np
import pytest
from compliant_cases import (
    BAD_CONFIGS,
    BAD_SITES,
    NORMAL,
    PROFILE_CONFIGS,
    WALL_POS,
    scene_config,
    slider_xml,
    with_sites,
)
from mujoco.batch import Batch
from plugin_attributes import environment_of, model_config

from admittance_bench import plugin
from admittance_bench.env.compliant import (
    CONFIG_KEYS,
    paper_eq76,
    tangential_velocity,
)
from admittance_bench.errors import ModelError

plugin.load()  # idempotent; `import mujoco` has already done it through the entry point


def make(config: dict[str, str], timestep: float = 0.002) -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_string(slider_xml(scene_config(config), timestep))
    return model, mujoco.MjData(model)


def reference_state(d: mujoco.MjData) -> tuple[float, float]:
    """Penetration [m] and its rate [m/s] from qpos/qvel (slide joints along world axes)."""
    p_hand, p_surface = d.qpos[0:3], WALL_POS + d.qpos[3:6]
    v_hand, v_surface = d.qvel[0:3], d.qvel[3:6]
    return float(NORMAL @ (p_surface - p_hand)), float(NORMAL @ (v_surface - v_hand))


# ---------------------------------------------------------------------------- loading


def test_import_mujoco_registers_the_plugin_through_the_entry_point() -> None:
    code = (
        "import sys, mujoco\n"
        "from compliant_cases import slider_xml, with_sites\n"
        "m = mujoco.MjModel.from_xml_string(slider_xml(with_sites({})))\n"
        "assert m.nplugin == 1 and 'admittance_bench.plugin' in sys.modules\n"
        "print('ok')\n"
    )
    result = subprocess.run(
        [sys.executable, "-W", "error::RuntimeWarning", "-c", code],
        capture_output=True,
        text=True,
        cwd=__file__.rsplit("/", 1)[0],
        check=False,
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "ok"


def test_library_is_found_and_loading_is_idempotent() -> None:
    path = plugin.library_path()
    assert path.is_file() and path.name.startswith("libcompliant_env")
    assert plugin.load() == plugin.load() == path


def test_config_keys_mirror_the_c_attribute_order() -> None:
    # every key set to a distinct value, one profile at a time; model_config reads plugin_attr by
    # the Python order, so a mismatch with kAttributes in compliant_env.c shows up as swapped values
    sets = [
        {
            "profile": "sinusoid",
            "stiffness": "11",
            "damping": "12",
            "stiffness_amplitude": "1",
            "stiffness_frequency": "2",
            "stiffness_phase": "3",
            "damping_amplitude": "4",
            "damping_frequency": "5",
            "damping_phase": "6",
            "clamp": "false",
        },
        {
            "profile": "piecewise",
            "times": "0 1",
            "stiffness_values": "7 8",
            "damping_values": "9 10",
        },
        {"profile": "paper", "scale": "13", "period": "0.5", "rate": "14"},
        {
            "profile": "constant",
            "stiffness": "15",
            "damping": "16",
            "friction_viscous": "17",
            "friction_coulomb": "18",
            "slip_velocity": "19",
        },
        {
            "profile": "step",
            "stiffness": "20",
            "damping": "21",
            "step_stiffness": "22",
            "step_damping": "23",
            "step_start": "24",
            "step_end": "25",
        },
        {
            "profile": "random_walk",
            "stiffness": "26",
            "damping": "27",
            "walk_step": "0.5",
            "walk_bound": "28",
            "seed": "29",
            "horizon": "30",
        },
    ]
    seen = set()
    for config in sets:
        full = scene_config(config)
        model = mujoco.MjModel.from_xml_string(slider_xml(full))
        assert model_config(model) == full
        seen |= set(full)
    assert seen == set(CONFIG_KEYS)


# ---------------------------------------------------------------------------- the law


def sampled_states(rng: np.random.Generator, n: int) -> list[tuple[float, np.ndarray, np.ndarray]]:
    states = []
    for i in range(n):
        qpos = np.concatenate([rng.uniform(-0.03, 0.03, 3), rng.uniform(-0.01, 0.01, 3)])
        # push the hand towards/into the wall along -NORMAL by a random depth in [-2, 3] cm
        qpos[0:3] += WALL_POS - NORMAL * rng.uniform(-0.02, 0.03)
        qvel = rng.uniform(-1.0, 1.0, 6) * (3.0 if i % 4 == 0 else 0.2)
        t = float(rng.uniform(-0.5, 6.0)) if i % 3 else float(rng.integers(0, 400) * 0.01)
        states.append((t, qpos, qvel))
    return states


@pytest.mark.parametrize("name", sorted(PROFILE_CONFIGS))
def test_force_and_sensor_equal_the_numpy_reference(name: str) -> None:
    model, d = make(PROFILE_CONFIGS[name])
    env = environment_of(model)
    rng = np.random.default_rng(zlib.crc32(name.encode()))  # the same samples in every process
    contacts = pulls = slides = 0
    for t, qpos, qvel in sampled_states(rng, 60):
        d.time, d.qpos[:], d.qvel[:] = t, qpos, qvel
        mujoco.mj_forward(model, d)
        delta, delta_dot = reference_state(d)
        f = float(env.force(delta, delta_dot, t))
        v_t = tangential_velocity(NORMAL, d.qvel[0:3] - d.qvel[3:6])
        F_t = env.friction(delta, f, v_t)
        f_out, delta_out, K_out, C_out, rate_out = d.sensordata[:5]
        np.testing.assert_allclose([delta_out, rate_out], [delta, delta_dot], rtol=0, atol=1e-14)
        np.testing.assert_allclose(
            [K_out, C_out], [env.stiffness(t), env.damping(t)], rtol=1e-13, atol=0
        )
        np.testing.assert_allclose(f_out, f, rtol=1e-12, atol=1e-11)
        np.testing.assert_allclose(d.sensordata[5:8], F_t, rtol=1e-12, atol=1e-11)
        # the force on the hand is f along u = -n plus the friction; the wall gets the reaction
        F = -f * NORMAL + F_t
        np.testing.assert_allclose(d.qfrc_passive[0:3], F, rtol=1e-12, atol=1e-11)
        np.testing.assert_allclose(d.qfrc_passive[3:6], -F, rtol=1e-12, atol=1e-11)
        slides += bool(np.any(F_t != 0))
        contacts += delta > 0 and f < 0
        pulls += delta > 0 and (env.stiffness(t) * delta + env.damping(t) * delta_dot) < 0
    assert contacts >= 10 and pulls >= 1  # the samples cover contact and the clamp's case
    assert slides >= 10 if "friction" in name or "coulomb" in name else slides == 0


def test_clamp_never_pulls_and_unclamped_does() -> None:
    state = (
        0.0,
        np.concatenate([WALL_POS - 0.01 * NORMAL, np.zeros(3)]),
        np.concatenate([1.0 * NORMAL, np.zeros(3)]),
    )  # 1 cm inside, withdrawing at 1 m/s
    forces = {}
    for name in ("constant", "constant_unclamped"):
        model, d = make(PROFILE_CONFIGS[name])
        d.time, d.qpos[:], d.qvel[:] = state
        mujoco.mj_forward(model, d)
        forces[name] = d.sensordata[0]
    assert forces["constant"] == 0.0
    np.testing.assert_allclose(forces["constant_unclamped"], -(800 * 0.01 + 15 * -1.0), rtol=1e-12)


def test_no_force_outside_the_surface() -> None:
    model, d = make(PROFILE_CONFIGS["constant"])
    d.qpos[0:3] = WALL_POS + 0.004 * NORMAL  # 4 mm outside
    d.qvel[0:3] = -5.0 * NORMAL  # approaching fast
    mujoco.mj_forward(model, d)
    np.testing.assert_allclose(d.sensordata[1], -0.004, atol=1e-15)
    assert d.sensordata[0] == 0.0 and not d.qfrc_passive.any()


# ---------------------------------------------------------------------------- eq. (76)


@pytest.mark.parametrize("scale", [1.0, 1000.0])
def test_paper_profile_sampled_by_stepping_gives_eq76(scale: float) -> None:
    period, steps_per_sample = 0.01, 5
    model, d = make(
        {"profile": "paper", "scale": repr(scale), "period": repr(period)},
        timestep=period / steps_per_sample,
    )
    ks, A, B, late = [], [], [], 0
    for n in range(2000 * steps_per_sample + 1):
        if n % steps_per_sample == 0:
            mujoco.mj_forward(model, d)  # sensors at the current d.time, as accumulated by mj_step
            k = n // steps_per_sample
            K, C = d.sensordata[2], d.sensordata[3]
            ks.append(k)
            A.append(1.0 - period * K / C)
            B.append(-period / C)
            late += d.time < k * period  # accumulated rounding put t just before kT
        mujoco.mj_step(model, d)
    A76, B76 = paper_eq76(np.array(ks))
    np.testing.assert_allclose(A, A76, rtol=1e-13)
    np.testing.assert_allclose(np.array(B) * scale, B76, rtol=1e-13)
    assert late > 100  # the floor tolerance was exercised


# ---------------------------------------------------------------------------- batch and rollout


def _initial_states(model: mujoco.MjModel, n: int) -> np.ndarray:
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    d = mujoco.MjData(model)
    rng = np.random.default_rng(7)
    out = np.empty((n, mujoco.mj_stateSize(model, spec)))
    for i in range(n):
        mujoco.mj_resetData(model, d)
        d.qpos[0:3] = WALL_POS - NORMAL * (0.005 * i - 0.004) + rng.uniform(-0.002, 0.002, 3)
        d.qvel[0:3] = -NORMAL * rng.uniform(0.1, 0.5) * (1 if i % 2 else -1)
        d.time = 0.013 * i
        mujoco.mj_getState(model, d, out[i], spec)
    return out


def _loop(model: mujoco.MjModel, state: np.ndarray, nstep: int) -> tuple[np.ndarray, np.ndarray]:
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    d = mujoco.MjData(model)
    mujoco.mj_setState(model, d, state, spec)
    states, sensors = [], []
    for _ in range(nstep):
        mujoco.mj_step(model, d)
        s = np.empty(mujoco.mj_stateSize(model, spec))
        mujoco.mj_getState(model, d, s, spec)
        states.append(s)
        sensors.append(d.sensordata.copy())
    return np.array(states), np.array(sensors)


@pytest.mark.parametrize(
    "name", ["paper_fast", "sinusoid", "piecewise", "friction", "step", "random_walk"]
)
def test_rollout_and_batch_are_bit_identical_to_a_step_loop(name: str) -> None:
    model, _ = make(PROFILE_CONFIGS[name])
    nsim, nstep = 4, 400
    init = _initial_states(model, nsim)
    loops = [_loop(model, init[i], nstep) for i in range(nsim)]
    assert any(np.any(s[:, 0] < 0) for _, s in loops)  # the runs touch the surface

    states, sensors = mujoco.rollout.rollout(
        model, [mujoco.MjData(model) for _ in range(2)], init, nstep=nstep
    )
    for i, (s_loop, y_loop) in enumerate(loops):
        assert np.array_equal(states[i], s_loop)
        assert np.array_equal(sensors[i], y_loop)

    batch = Batch(model, nsim, nthread=2)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    d = mujoco.MjData(model)
    for i in range(nsim):  # load each initial state into its row through the full-physics spec
        mujoco.mj_setState(model, d, init[i], spec)
        batch.qpos[i], batch.qvel[i], batch.time[i] = d.qpos, d.qvel, d.time
    record = batch.rollout(nstep, record=("qpos", "qvel", "sensordata"))
    for i, (s_loop, y_loop) in enumerate(loops):
        d = mujoco.MjData(model)
        for j in (0, nstep // 2, nstep - 1):
            mujoco.mj_setState(model, d, s_loop[j], spec)
            assert np.array_equal(record["qpos"][i, j], d.qpos)
            assert np.array_equal(record["qvel"][i, j], d.qvel)
        assert np.array_equal(record["sensordata"][i], y_loop)


# ---------------------------------------------------------------------------- bad configs


@pytest.mark.parametrize(
    ("config", "start", "rest"),
    BAD_CONFIGS + BAD_SITES,
    ids=[c[1] for c in BAD_CONFIGS + BAD_SITES],
)
def test_bad_config_fails_compilation_with_its_message(config, start, rest, tmp_path) -> None:
    xml = slider_xml(with_sites(config))
    with pytest.raises(ValueError) as err:
        mujoco.MjModel.from_xml_string(xml)
    line = plugin.plugin_error_message(str(err.value))
    assert line is not None, str(err.value)
    assert line.startswith(f"{plugin.PLUGIN_NAME}: {start}") and rest in line, line
    path = tmp_path / "bad.xml"
    path.write_text(xml)
    with pytest.raises(ModelError) as model_err:
        plugin.load_model(path)
    assert str(model_err.value) == line


def test_unknown_config_key_is_rejected_by_mujoco() -> None:
    with pytest.raises(ValueError, match="unrecognized attribute 'plugin:stifness'"):
        mujoco.MjModel.from_xml_string(slider_xml(with_sites({"stifness": "1"})))


# ---------------------------------------------------------------------------- the Baxter scene


def _baxter(name: str) -> tuple[mujoco.MjModel, mujoco.MjData]:
    from admittance_bench.assets import scene_path

    model = plugin.load_model(scene_path(name))
    d = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, d, model.key("home").id)
    return model, d


def _warnings(d: mujoco.MjData) -> int:
    return sum(int(w.number) for w in d.warning)


def test_scene_contact_surface_is_ahead_of_the_hand_at_home() -> None:
    model, d = _baxter("scene_contact.xml")
    mujoco.mj_forward(model, d)
    hand, surface = d.site("right_hand"), d.site("compliant_surface")
    normal = surface.xmat.reshape(3, 3)[:, 2]
    np.testing.assert_allclose(normal, [-1.0, 0.0, 0.0], atol=1e-12)  # interaction along +x
    gap = -d.sensordata[model.sensor("compliant_env").adr[0] + 1]
    assert 0.02 < gap < 0.05 and gap == pytest.approx(surface.xpos[0] - hand.xpos[0], abs=1e-12)
    assert d.sensordata[model.sensor("compliant_env").adr[0]] == 0.0


def test_scene_contact_steps_one_second_from_home_without_warnings() -> None:
    model, d = _baxter("scene_contact.xml")
    for _ in range(round(1.0 / model.opt.timestep)):
        mujoco.mj_step(model, d)
    assert _warnings(d) == 0 and np.all(np.isfinite(d.qpos))


def test_scene_contact_pushes_the_hand_back_as_the_reference_says() -> None:
    model, d = _baxter("scene_contact.xml")
    env = environment_of(model)
    adr = model.sensor("compliant_env").adr[0]
    hand = model.site("right_hand").id
    d.mocap_pos[0, 0] = 0.79  # the surface 1 cm behind the hand tip (x = 0.80 at home)
    jac = np.zeros((3, model.nv))
    forces = []
    for _ in range(round(1.0 / model.opt.timestep)):
        mujoco.mj_forward(model, d)
        mujoco.mj_jacSite(model, d, jac, None, hand)
        delta = d.site_xpos[hand][0] - 0.79  # n = -x: the hand is inside when x > 0.79
        delta_dot = (jac @ d.qvel)[0]
        f = float(env.force(delta, delta_dot, d.time))
        np.testing.assert_allclose(d.sensordata[adr], f, rtol=1e-10, atol=1e-10)
        forces.append(f)
        mujoco.mj_step(model, d)
    forces = np.array(forces)
    assert forces[0] == pytest.approx(-env.stiffness(0.0) * 0.01, rel=1e-3)
    assert np.all(forces <= 0) and forces.min() < -5.0  # pushes, never pulls
    assert _warnings(d) == 0 and np.all(np.isfinite(d.qpos))


def test_every_scene_steps_one_second_from_home_without_warnings() -> None:
    from admittance_bench.assets import assets_dir

    scenes = sorted(p.name for p in assets_dir().glob("scene*.xml"))
    assert "scene_contact.xml" in scenes
    for name in scenes:
        model, d = _baxter(name)
        for _ in range(round(1.0 / model.opt.timestep)):
            mujoco.mj_step(model, d)
        assert _warnings(d) == 0, name
