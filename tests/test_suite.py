"""The dm_control suite: every registered task runs and keeps its specs; rewards and metrics agree
with independent computations from the observations; the env profiles reach the plugin (eq. (76));
seeding; one-line ConfigErrors for bad control periods and names."""

from __future__ import annotations

import unittest
from collections.abc import Callable
from pathlib import Path

import dm_env
import mujoco
import numpy as np
import pytest
from dm_env import test_utils

from admittance_bench import suite
from admittance_bench.errors import ConfigError
from admittance_bench.robot import LEFT_ARM, RIGHT_ARM

# the Baxter URDF's effort limits of the right arm [N m] (s0, s1, e0, e1, w0, w1, w2)
URDF_EFFORT = np.array([50.0, 100.0, 50.0, 50.0, 15.0, 15.0, 15.0])
# PD gains that are stable under a 10 ms zero-order hold (the wrists are light)
KP = np.array([100.0, 200.0, 50.0, 50.0, 2.0, 2.0, 0.5])
KD = 0.1 * KP


def run_random(env: dm_env.Environment, seed: int) -> list[dm_env.TimeStep]:
    spec = env.action_spec()
    rng = np.random.default_rng(seed)
    steps = [env.reset()]
    while not steps[-1].last():
        steps.append(env.step(rng.uniform(spec.minimum, spec.maximum)))
    return steps


def test_registry() -> None:
    assert suite.ALL_TASKS == (
        "tracking", "contact", "contact_constant", "contact_slow", "press3d", "wipe"
    )  # fmt: skip
    assert set(suite.SUITE.tagged("paper")) == {"tracking", "contact"}
    assert set(suite.SUITE.tagged("benchmarking")) == set(suite.ALL_TASKS)
    assert set(suite.SUITE.tagged("contact")) == {
        "contact", "contact_constant", "contact_slow", "press3d", "wipe"
    }  # fmt: skip
    assert set(suite.SUITE.tagged("seven_joint")) == {"press3d", "wipe"}


@pytest.mark.parametrize("name", suite.ALL_TASKS)
def test_every_task_runs_within_its_specs(name: str) -> None:
    env = suite.load(name, {"random": 0, "time_limit": 0.3})
    action = env.action_spec()
    assert action.shape == (7,) and action.dtype == np.float64
    np.testing.assert_array_equal(action.maximum, URDF_EFFORT)
    np.testing.assert_array_equal(action.minimum, -URDF_EFFORT)
    obs_spec = env.observation_spec()
    steps = run_random(env, seed=1)
    assert len(steps) == 31  # 0.3 s at the default 0.01 s control period, plus the first
    assert steps[0].step_type == dm_env.StepType.FIRST
    assert steps[0].reward is None and steps[0].discount is None
    assert all(s.step_type == dm_env.StepType.MID for s in steps[1:-1])
    assert steps[-1].step_type == dm_env.StepType.LAST
    for s in steps:
        assert list(s.observation) == list(obs_spec)
        for key, spec in obs_spec.items():
            spec.validate(s.observation[key])  # shape and dtype
            assert np.all(np.isfinite(s.observation[key])), key
    for s in steps[1:]:
        assert isinstance(s.reward, float) and 0.0 <= s.reward <= 1.0
        assert s.discount == 1.0
    np.testing.assert_allclose(steps[-1].observation["time"], [0.3], atol=1e-12)
    assert env.task.episode_metrics()["steps"] == 30
    assert env.step(np.zeros(7)).step_type == dm_env.StepType.FIRST  # dm_env: restart after LAST


@pytest.mark.parametrize("legacy_step", [True, False])
def test_left_arm_is_held_while_the_right_arm_flails(legacy_step: bool) -> None:
    env = suite.load("tracking", {"time_limit": 0.5}, {"legacy_step": legacy_step})
    env.reset()
    left = list(LEFT_ARM)
    q0 = env.physics.named.data.qpos[left].copy()
    run_random(env, seed=2)
    assert np.max(np.abs(env.physics.named.data.qpos[left] - q0)) < 1e-9
    assert np.max(np.abs(env.physics.named.data.qvel[left])) < 1e-9


@pytest.mark.parametrize("name", ["tracking", "contact"])
def test_same_seed_gives_identical_observations(name: str) -> None:
    def observations(seed: int) -> list[np.ndarray]:
        env = suite.load(name, {"random": seed, "time_limit": 0.1, "init_noise_rad": 0.05})
        return [np.concatenate(list(s.observation.values())) for s in run_random(env, seed)]

    a, b, c = observations(3), observations(3), observations(4)
    assert len(a) == len(b) == 11
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    assert not np.array_equal(a[0], c[0])  # the seed draws the start pose


def test_init_noise_perturbs_the_right_arm_within_its_bound() -> None:
    env = suite.load("tracking", {"random": 5, "init_noise_rad": 0.05})
    q = env.reset().observation["q"]
    assert np.all(np.abs(q) <= 0.05) and np.any(q != 0.0)  # the `zero` keyframe is q = 0
    np.testing.assert_array_equal(env.reset().observation["q_d"], np.zeros(7))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"control_timestep": 0.0015}, "control_timestep=0.0015 is invalid: allowed is a whole "
         "multiple (>= 1) of the physics timestep 0.001 s"),
        ({"control_timestep": 0.0005}, "control_timestep=0.0005 is invalid"),
        ({"control_timestep": float("nan")}, "control_timestep=nan is invalid"),
        ({"n_sub_steps": 0}, "n_sub_steps=0 is invalid: allowed is an integer >= 1"),
        ({"n_sub_steps": 2, "control_timestep": 0.002}, "allowed is one of control_timestep and"),
        ({"control_timstep": 0.01}, "environment_kwargs='control_timstep' is invalid"),
    ],
)  # fmt: skip
def test_bad_environment_kwargs_raise_one_line(kwargs: dict, message: str) -> None:
    with pytest.raises(ConfigError) as err:
        suite.load("tracking", environment_kwargs=kwargs)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_bad_names_raise_one_line() -> None:
    for call, message in [
        (lambda: suite.load("trackin"), "task_name='trackin' is invalid: allowed is one of"),
        (lambda: suite.load("contact", {"envv": "slow"}), "task_kwargs='envv' is invalid"),
        (lambda: suite.load("contact_slow", {"env": "paper"}), "task_kwargs='env' is invalid"),
        (lambda: suite.load("contact", {"overrides": ["admittance.R=0"]}), "admittance.R=0"),
        (lambda: suite.load("tracking", {"time_limit": -1.0}), "time_limit=-1.0 is invalid"),
    ]:
        with pytest.raises(ConfigError) as err:
            call()
        assert message in str(err.value) and "\n" not in str(err.value)


BAD_SUITE_ARGUMENTS = [
    # (task, task_kwargs, environment_kwargs, what the line must name)
    ("contact", {"random": 2**32}, None, "random=4294967296 is invalid: allowed is None, an "
     "integer seed in [0, 2**32 - 1]"),
    ("tracking", {"random": -1}, None, "random=-1 is invalid"),
    ("tracking", {"random": "x"}, None, "random='x' is invalid"),
    ("tracking", {"random": np.random.default_rng(0)}, None, "numpy.random.RandomState"),
    ("contact", {"env": "nope"}, None, "env='nope' is invalid: allowed is one of "
     "['constant', 'paper', 'random_walk', 'slow', 'step']"),
    ("contact", {"overrides": ["env=nope"]}, None, "overrides: env=nope is invalid: no such "
     "option; allowed is one of ['constant', 'paper', 'random_walk', 'slow', 'step']"),
    ("contact", {"overrides": ["outer=critic_schema"]}, None, "outer=critic_schema is invalid"),
    ("tracking", {"overrides": ["scene.timestep_s=abc"]}, None, "scene.timestep_s=abc is invalid"),
    ("tracking", {"overrides": ["admittance.S=1e-320"]}, None, "admittance.S=1e-320 is invalid"),
    ("tracking", {"overrides": [1]}, None, "overrides=[1] is invalid"),
    ("tracking", {"overrides": "seed=1"}, None, "overrides='seed=1' is invalid"),
    ("tracking", [("random", 0)], None, "task_kwargs=[('random', 0)] is invalid"),
    (3, None, None, "task_name=3 is invalid"),
]  # fmt: skip


@pytest.mark.parametrize(("task", "kwargs", "env_kwargs", "message"), BAD_SUITE_ARGUMENTS)
def test_bad_suite_arguments_raise_one_line_naming_them(task, kwargs, env_kwargs, message) -> None:
    """Every argument of ``suite.load``: a ConfigError naming argument, value and what is
    allowed, never numpy's or Hydra's own exception (the options listed hold no schema)."""
    with pytest.raises(ConfigError) as err:
        suite.load(task, kwargs, env_kwargs)
    text = str(err.value)
    assert message in text and "\n" not in text and "_schema'" not in text, text


# every configuration suite/README.md documents: each registered task, contact and wipe on every env
# profile, press3d on the wall, wipe on the circle, flat observations, the legacy step,
# control_timestep or n_sub_steps, a random start
CONFORMANCE = {
    **{name: (name, {}, {}) for name in suite.ALL_TASKS},
    **{f"contact_env_{p}": ("contact", {"env": p}, {}) for p in suite.env_profiles()},
    **{f"wipe_env_{p}": ("wipe", {"env": p}, {}) for p in suite.env_profiles()},
    "press3d_wall": ("press3d", {"overrides": ["experiment.press3d.surface=wall"]}, {}),
    "wipe_circle_flat": (
        "wipe",
        {"init_noise_rad": 0.02, "overrides": ["experiment.wipe.path=circle"]},
        {"flat_observation": True},
    ),
    "contact_slow_substeps": ("contact_slow", {"init_noise_rad": 0.05}, {"n_sub_steps": 5}),
    "tracking_flat": ("tracking", {"init_noise_rad": 0.05}, {"flat_observation": True}),
    "contact_flat": ("contact", {"env": "slow"}, {"flat_observation": True, "legacy_step": False}),
    "tracking_timestep": ("tracking", {}, {"control_timestep": 0.002, "legacy_step": False}),
    "tracking_scaled": ("tracking", {"error_scale_rad": 0.1}, {}),
    # action="admittance": the agent commands the outer loop (short settling, exact inner model)
    **{
        f"{name}_admittance": (
            name,
            {
                "action": "admittance",
                "inner": "computed_torque",
                "overrides": [f"experiment.{part}.settle_s=0.05"],
            },
            {},
        )
        for name, part in (("contact", "full_stack"), ("press3d", "press3d"))
    },
    "wipe_admittance_flat": (
        "wipe",
        {"action": "admittance", "overrides": ["experiment.wipe.settle_s=0.05"]},
        {"flat_observation": True},
    ),
    "contact_overrides": (
        "contact",
        {"cost_scale": 1e-2, "overrides": ["admittance.S=2", "experiment.full_stack.depth_m=0.01"]},
        {},
    ),
}


def _conformance_case(task: str, kwargs: dict, env_kwargs: dict) -> type:
    class Case(test_utils.EnvironmentTestMixin, unittest.TestCase):
        """dm_env's own conformance test (reset, step, specs of every step, episode ends)."""

        def make_object_under_test(self) -> dm_env.Environment:
            # 10 control steps: the mixin's 20-step sequence crosses an episode's end and reset
            return suite.load(task, {"random": 0, "time_limit": 0.1, **kwargs}, env_kwargs)

    return Case


for _name, _case in CONFORMANCE.items():
    globals()[f"TestConformance_{_name}"] = _conformance_case(*_case)


def test_flat_observation_spec_is_the_flattened_observation() -> None:
    env = suite.load("contact", {"random": 0, "time_limit": 0.02}, {"flat_observation": True})
    spec = env.observation_spec()
    assert list(spec) == ["observations"] and spec["observations"].shape == (7 + 7 + 5,)
    step = env.reset()
    spec["observations"].validate(step.observation["observations"])
    nested = suite.load("contact", {"random": 0, "time_limit": 0.02}).reset().observation
    np.testing.assert_array_equal(
        step.observation["observations"], np.concatenate([v.ravel() for v in nested.values()])
    )


def test_control_timestep_sets_the_sub_steps() -> None:
    env = suite.load("tracking", {"time_limit": 0.02}, {"control_timestep": 0.002})
    assert env.control_timestep() == pytest.approx(0.002)
    steps = run_random(env, seed=0)
    assert len(steps) == 11
    assert env.physics.time() == pytest.approx(0.02, abs=1e-12)


def test_tracking_reward_and_metrics_from_the_observations() -> None:
    """Reward exp(-|e|/0.05) of right_s1 with q_d = sin(t/10); a PD + gravity agent tracks, doing
    nothing does not; the metrics are the max/RMS of e over the window from eval_start_s."""
    overrides = ["experiment.tracking.eval_start_s=0.5"]
    results = {}
    for agent in ("pd", "zero"):
        env = suite.load("tracking", {"time_limit": 1.0, "overrides": overrides})
        step = env.reset()
        times, errors = [], []
        while not step.last():
            o = step.observation
            gravity = env.physics.named.data.qfrc_bias[list(RIGHT_ARM)]
            tau = KP * (o["q_d"] - o["q"]) + KD * (o["dq_d"] - o["dq"]) + gravity
            step = env.step(tau if agent == "pd" else np.zeros(7))
            o = step.observation
            t = o["time"][0]
            np.testing.assert_allclose(o["q_d"], [0, np.sin(t / 10), 0, 0, 0, 0, 0], atol=1e-15)
            np.testing.assert_allclose(o["dq_d"][1], np.cos(t / 10) / 10, atol=1e-15)
            e = o["q_d"][1] - o["q"][1]
            assert step.reward == pytest.approx(np.exp(-abs(e) / 0.05), rel=1e-12)
            times.append(t)
            errors.append(e)
        window = np.abs(np.array(errors)[np.array(times) >= 0.5 - 1e-9])
        metrics = env.task.episode_metrics()
        assert metrics["eval_start_s"] == 0.5
        assert metrics["max_abs_error_rad"] == pytest.approx(window.max(), rel=1e-12)
        assert metrics["rms_error_rad"] == pytest.approx(np.sqrt(np.mean(window**2)), rel=1e-12)
        results[agent] = metrics
    assert results["pd"]["max_abs_error_rad"] < 0.02 and results["pd"]["reward_mean"] > 0.9
    assert results["zero"]["max_abs_error_rad"] > 0.2  # the arm falls from the horizontal pose


def paper_K_C(t: float, rate: float) -> tuple[float, float]:
    """Eq. (76) scaled by 1000 N/m: K = 1000 (1 + c(k)), C = 1000 c(k), k = t / 0.01."""
    c = 0.15 * (np.sin(0.05 * rate * round(t / 0.01)) + 1.1)
    return 1000.0 * (1.0 + c), 1000.0 * c


@pytest.mark.parametrize(
    ("name", "K_C"),
    [
        ("contact", lambda t: paper_K_C(t, 1.0)),
        ("contact_slow", lambda t: paper_K_C(t, 0.05)),
        ("contact_constant", lambda t: (1165.0, 165.0)),
    ],
)
def test_contact_push_reward_and_metrics(
    name: str, K_C: Callable[[float], tuple[float, float]]
) -> None:
    """Push 30 N along u with J^T F: the profile's K(t), C(t) (eq. (76)) act in the plugin; x is
    the penetration; the reward and the cost (57) follow from the observations."""
    env = suite.load(name, {"time_limit": 0.6})
    physics = env.physics
    model, data = physics.model.ptr, physics.data.ptr
    site = model.site("right_hand").id
    dofs = [model.jnt_dofadr[model.joint(j).id] for j in RIGHT_ARM]
    step = env.reset()
    np.testing.assert_allclose(step.observation["x"], [-0.03], atol=2e-3)  # 3 cm from the surface
    cost, forces = 0.0, []
    while not step.last():
        jac = np.zeros((3, model.nv))
        mujoco.mj_jacSite(model, data, jac, None, site)
        u = physics.interaction_direction()
        gravity = physics.named.data.qfrc_bias[list(RIGHT_ARM)]
        step = env.step(gravity + jac[:, dofs].T @ (30.0 * u) - KD * step.observation["dq"])
        o = step.observation
        t, x, x_d, f = o["time"][0], o["x"][0], o["x_d"][0], o["force"][0]
        np.testing.assert_allclose(x, o["penetration"][0], atol=1e-12)
        assert x_d == pytest.approx(0.02 * 0.98 ** round(t / 0.01), rel=1e-12)
        K, C = physics.contact()[2:4]
        np.testing.assert_allclose([K, C], K_C(t), rtol=1e-12)
        step_cost = (x - x_d) ** 2 + (f / 1000.0) ** 2
        assert step.reward == pytest.approx(np.exp(-step_cost / 1e-3), rel=1e-12)
        cost += step_cost
        forces.append(f)
    if name == "contact_constant":  # settled: the surface holds the 30 N push
        assert forces[-1] == pytest.approx(-30.0, abs=0.1)
    assert -32.0 < forces[-1] < -27.0  # else the hand moves and joint damping takes a part
    metrics = env.task.episode_metrics()
    assert metrics["cost"] == pytest.approx(cost, rel=1e-12)
    assert metrics["force_final_abs_N"] == pytest.approx(abs(forces[-1]), rel=1e-12)
    assert metrics["force_peak_abs_N"] == pytest.approx(np.max(np.abs(forces)), rel=1e-12)


def test_flat_observation() -> None:
    env = suite.load("contact", {"time_limit": 0.05}, {"flat_observation": True})
    obs = env.reset().observation
    assert list(obs) == ["observations"] and obs["observations"].shape == (7 + 7 + 5,)


README_EXAMPLES = [  # (README, what its block calls)
    (Path(suite.__file__).parent / "README.md", "suite.load("),
    (Path(suite.__file__).parent / "README.md", "gymnasium.make("),
    (Path(suite.__file__).parents[2] / "README.md", "suite.load("),
    (Path(suite.__file__).parents[2] / "README.md", "gymnasium.make("),
]


@pytest.mark.parametrize(("readme", "call"), README_EXAMPLES, ids=lambda x: str(x)[-24:])
def test_readme_examples_run_verbatim(
    readme: Path, call: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """Each README's dm_env and Gymnasium examples, exactly as printed: 200 steps of 10 ms on the
    slow profile, a return in [0, 200] (rewards in (0, 1]) and the episode's metrics."""
    blocks = [b.split("```", 1)[0] for b in readme.read_text().split("```python\n")[1:]]
    # the admittance-level example and the Stable-Baselines3 one (not a dependency) aside
    others = ('action="admittance"', "stable_baselines3")
    (code,) = [b for b in blocks if call in b and not any(o in b for o in others)]
    exec(compile(code, str(readme), "exec"), {})
    ret, metrics = capsys.readouterr().out.split(" ", 1)
    assert 0.0 <= float(ret) <= 200.0 and "'steps': 200" in metrics
