"""The suite as Gymnasium environments: every task registered, Gymnasium's own checker passes on
each, spaces from the dm_env specs, seeding equal to dm_env's ``random``, episode end, one-line
errors for bad options; rendering where an EGL context exists."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import gymnasium
import numpy as np
import pytest
from gymnasium import spaces

from admittance_bench import suite
from admittance_bench.errors import ConfigError
from admittance_bench.suite.registration import env_id

URDF_EFFORT = np.array([50.0, 100.0, 50.0, 50.0, 15.0, 15.0, 15.0])
# check_env's advice on spaces: the torques stay in [N m] as in dm_env, the observations unbounded
ADVICE = ("recommend using a symmetric and normalized space", "is probably too")


def test_every_task_is_registered_under_its_id() -> None:
    ids = [i for i in gymnasium.registry if i.startswith("admittance_bench/")]
    assert "admittance_bench/Admittance-v0" in ids  # the model level (test_admittance_env.py)
    ids.remove("admittance_bench/Admittance-v0")
    assert ids == [env_id(name) for name in suite.ALL_TASKS]
    assert env_id("contact_slow") == "admittance_bench/ContactSlow-v0"
    assert env_id("press3d") == "admittance_bench/Press3d-v0"
    assert "admittance_bench/Tracking-v0" in ids and "admittance_bench/Contact-v0" in ids


@pytest.mark.parametrize("name", ["tracking", "contact_slow"])
def test_spaces_are_the_dm_env_specs(name: str) -> None:
    env = gymnasium.make(env_id(name)).unwrapped
    dm = suite.load(name)
    assert isinstance(env.action_space, spaces.Box) and env.action_space.dtype == np.float64
    np.testing.assert_array_equal(env.action_space.high, URDF_EFFORT)
    np.testing.assert_array_equal(env.action_space.low, -URDF_EFFORT)
    obs_space = env.observation_space
    assert isinstance(obs_space, spaces.Dict)
    assert list(obs_space) == list(dm.observation_spec())  # the spec's order, not sorted
    for key, spec in dm.observation_spec().items():
        box = obs_space[key]
        assert box.shape == spec.shape and box.dtype == np.float64
        assert np.all(box.low == -np.inf) and np.all(box.high == np.inf)
    flat = gymnasium.make(env_id(name), environment_kwargs={"flat_observation": True}).unwrapped
    size = sum(int(np.prod(s.shape)) for s in dm.observation_spec().values())
    assert isinstance(flat.observation_space, spaces.Box)
    assert flat.observation_space.shape == (size,)
    obs, _ = flat.reset(seed=0)
    assert obs in flat.observation_space


def _episode(env: gymnasium.Env, seed: int, actions: np.ndarray) -> list[np.ndarray]:
    obs, _ = env.reset(seed=seed)
    out = [np.concatenate(list(obs.values()))]
    for a in actions:
        obs, *_ = env.step(a)
        out.append(np.concatenate(list(obs.values())))
    return out


def test_same_seed_same_episode_as_dm_env_random() -> None:
    """reset(seed=s) is dm_env's random=s bit for bit; another seed draws another start."""
    actions = np.random.default_rng(0).uniform(-URDF_EFFORT, URDF_EFFORT, size=(8, 7))
    kwargs = {"time_limit": 0.1, "init_noise_rad": 0.05}
    env = gymnasium.make("admittance_bench/Contact-v0", **kwargs)
    a, b, c = _episode(env, 3, actions), _episode(env, 3, actions), _episode(env, 4, actions)
    dm = suite.load("contact", {"random": 3, **kwargs})
    ref = [np.concatenate(list(dm.reset().observation.values()))]
    ref += [np.concatenate(list(dm.step(u).observation.values())) for u in actions]
    for x, y, z in zip(a, b, ref, strict=True):
        np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(x, z)
    assert not np.array_equal(a[0], c[0])


def test_episode_is_truncated_at_the_time_limit_with_the_metrics() -> None:
    env = gymnasium.make("admittance_bench/Tracking-v0", time_limit=0.1)
    env.reset(seed=0)
    ends = []
    for _ in range(10):  # 0.1 s at the 0.01 s control period
        obs, reward, terminated, truncated, info = env.step(np.zeros(7))
        assert 0.0 < reward <= 1.0
        ends.append((terminated, truncated))
    assert ends == [(False, False)] * 9 + [(False, True)]
    np.testing.assert_allclose(obs["time"], [0.1], atol=1e-12)
    assert info["episode_metrics"] == env.unwrapped.dm_env.task.episode_metrics()
    assert info["episode_metrics"]["steps"] == 10
    with pytest.raises(ConfigError, match="step='before reset or after the episode ended'"):
        env.unwrapped.step(np.zeros(7))


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: gymnasium.make("admittance_bench/Contact-v0", envv="slow"),
         "envv='slow' is invalid: allowed is a keyword among ['time_limit', 'env', "),
        (lambda: gymnasium.make("admittance_bench/ContactSlow-v0", env="paper"),
         "env='paper' is invalid: allowed is a keyword among"),
        (lambda: gymnasium.make("admittance_bench/Contact-v0", random=0),
         "random=0 is invalid: allowed is seeding through env.reset(seed=...)"),
        (lambda: gymnasium.make("admittance_bench/Contact-v0", env="nope"),
         f"env='nope' is invalid: allowed is one of {suite.env_profiles()}"),
        (lambda: gymnasium.make("admittance_bench/Tracking-v0", time_limit=-1.0),
         "time_limit=-1.0 is invalid"),
        (lambda: gymnasium.make("admittance_bench/Tracking-v0", overrides=["admittance.R=0"]),
         "admittance.R=0"),
        (lambda: gymnasium.make("admittance_bench/Tracking-v0",
                                environment_kwargs={"control_timestep": 0.0015}),
         "control_timestep=0.0015 is invalid: allowed is a whole multiple"),
        (lambda: gymnasium.make("admittance_bench/Tracking-v0", render_mode="depth_array"),
         "render_mode='depth_array' is invalid: allowed is None or one of ['rgb_array']"),
        (lambda: gymnasium.make("admittance_bench/Tracking-v0").reset(seed=2**32),
         "seed=4294967296 is invalid: allowed is None or an integer in [0, 2**32 - 1]"),
        (lambda: gymnasium.make("admittance_bench/Tracking-v0").reset(seed=-1),
         "seed=-1 is invalid"),
        (lambda: gymnasium.make("admittance_bench/Tracking-v0").reset(options={"env": "slow"}),
         "options={'env': 'slow'} is invalid: allowed is None"),
        (lambda: gymnasium.make("admittance_bench/Tracking-v0").unwrapped.step(np.zeros(7)),
         "step='before reset or after the episode ended' is invalid"),
    ],
)  # fmt: skip
def test_bad_options_raise_one_line(make, message: str) -> None:
    with pytest.raises(ConfigError) as err:
        make()
    assert message in str(err.value) and "\n" not in str(err.value), str(err.value)


# a machine with no display and no choice of OpenGL backend made by the user
HEADLESS = {
    k: v for k, v in os.environ.items()
    if k not in ("DISPLAY", "WAYLAND_DISPLAY", "MUJOCO_GL", "PYOPENGL_PLATFORM")
}  # fmt: skip

CHECK_TWICE = textwrap.dedent(
    """
    import sys, warnings
    import gymnasium, numpy as np
    import admittance_bench.suite
    from gymnasium.utils.env_checker import check_env
    ADVICE = ("recommend using a symmetric and normalized space", "is probably too")
    PART = {"Contact": "full_stack", "Press3d": "press3d", "Wipe": "wipe"}
    for attempt in range(2):  # the second round in the same interpreter must not abort
        for name in sys.argv[1:]:
            if name.endswith("+admittance"):  # action="admittance": the first round only
                if attempt:
                    continue
                part = PART[name.split("/")[1].split("-")[0]]
                env = gymnasium.make(name.split("+")[0], time_limit=0.05, action="admittance",
                                     inner="computed_torque", render_mode="rgb_array",
                                     overrides=[f"experiment.{part}.settle_s=0.05"])
            else:
                env = gymnasium.make(name, time_limit=0.05, init_noise_rad=0.02,
                                     render_mode="rgb_array")
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                try:
                    check_env(env.unwrapped)  # with the render checks
                except Exception as err:
                    print(name, "error", type(err).__name__, err)
                else:
                    print(name, "passed")
            for w in caught:
                if not any(a in str(w.message) for a in ADVICE):
                    print(name, "warning", w.message)
            env.reset(seed=0)
            obs, *_ = env.step(np.zeros(env.action_space.shape))  # every other method works
            print(name, "stepped")
    """
)


def _python(code: str, *args: str, **env: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", code, *args], env={**HEADLESS, **env}, capture_output=True,
        text=True, timeout=600,
    )  # fmt: skip


def test_importing_the_suite_headless_prints_nothing() -> None:
    done = _python("import admittance_bench.suite")
    assert (done.returncode, done.stdout, done.stderr) == (0, "", "")


def _verdicts(done: subprocess.CompletedProcess[str], ids: list[str]) -> dict[str, set[str]]:
    """Each id's verdicts over both rounds, after checking that both rounds stepped every id and
    that nothing else was printed or warned."""
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr[-2000:]
    assert "GLFW" not in done.stderr, done.stderr
    lines = [line.split(" ", 1) for line in done.stdout.splitlines()]
    twice = ids + [i for i in ids if not i.endswith("+admittance")]
    assert [i for i, what in lines if what == "stepped"] == twice, done.stdout
    assert [line for line in lines if line[1].startswith("warning")] == []
    verdicts: dict[str, set[str]] = {i: set() for i in ids}
    for i, what in lines:
        if what != "stepped":
            verdicts[i].add(what)
    return verdicts


def test_gymnasium_checker_passes_twice_headless_on_every_task() -> None:
    """Gymnasium's checker with its render check on every id, twice in one fresh interpreter on a
    machine without a display or MUJOCO_GL: it passes where an offscreen backend loads (EGL,
    OSMesa), else it fails in one line (RenderError); nothing aborts, no other warning. The
    contact tasks with action="admittance" once (their rendering is the torque tasks')."""
    ids = [env_id(name) for name in suite.ALL_TASKS]
    ids += [f"{env_id(name)}+admittance" for name in ("contact", "press3d", "wipe")]
    for verdict in _verdicts(_python(CHECK_TWICE, *ids), ids).values():
        assert len(verdict) == 1, verdict  # the same verdict in both rounds
        (line,) = verdict
        assert line == "passed" or line.startswith("error RenderError render() needs an OpenGL")


def test_without_any_backend_render_fails_in_one_line_and_the_rest_works() -> None:
    """MUJOCO_GL=disable is what the package sets when neither EGL nor OSMesa loads."""
    ids = ["admittance_bench/Contact-v0"]
    done = _python(CHECK_TWICE, *ids, MUJOCO_GL="disable")
    (verdict,) = _verdicts(done, ids).values()
    assert len(verdict) == 1, verdict
    (line,) = verdict
    assert line.startswith("error RenderError render() needs an OpenGL context"), line
    assert "MUJOCO_GL='disable'" in line and "libegl1" in line


RENDER_CHECK = textwrap.dedent(
    """
    import gymnasium, numpy as np
    import admittance_bench.suite
    env = gymnasium.make("admittance_bench/Contact-v0", time_limit=0.03, render_mode="rgb_array")
    env.reset(seed=0)
    image = env.render()
    assert image.shape == (240, 320, 3) and image.dtype == np.uint8, image.shape
    assert image.std() > 1.0  # the scene, not a blank frame
    print("rendered")
    """
)


def test_rgb_array_rendering_where_egl_exists() -> None:
    env = {"MUJOCO_GL": "egl", "PYOPENGL_PLATFORM": "egl"}
    probe = "import mujoco; mujoco.GLContext(8, 8).make_current()"
    if _python(probe, **env).returncode:
        pytest.skip("no EGL context on this host: rgb_array rendering needs OpenGL")
    done = _python(RENDER_CHECK, **env)
    assert done.returncode == 0 and "rendered" in done.stdout, done.stderr[-2000:]
