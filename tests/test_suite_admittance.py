"""The contact tasks with ``action="admittance"``: the step is the app's contact loop with the agent
as its outer controller, checked against the full loop itself (``run.contact_loop``)."""

from __future__ import annotations

from pathlib import Path

import gymnasium
import numpy as np
import pytest

from admittance_bench import suite
from admittance_bench.errors import ConfigError
from admittance_bench.run.contact_loop import ContactLoop
from admittance_bench.suite.admittance_level import CommandTask, loop_task
from admittance_bench.suite.environment import app_config

# a short settling with the exact-model inner loop: the hand is in contact within 0.1 s
FAST = {"inner": "computed_torque", "overrides": ["experiment.full_stack.settle_s=0.1"]}


def _drive(env, policy, step=None) -> None:
    step = env.reset() if step is None else step
    while not step.last():
        step = env.step(np.array([policy(step.observation)]))


def _full_loop(task: CommandTask, outer: list[str]) -> dict[str, np.ndarray]:
    """The app's contact loop (``ContactLoop.run``) of the task's config with the outer ``outer``,
    the same episode length and seed: its series by name."""
    cfg = app_config([*task.overrides, *outer])
    block = cfg.experiment[task.part_name]
    block.duration_s, block.eval_start_s, cfg.seed = task.samples * task.period, 0.0, task.seed
    job = loop_task(task.task_name, cfg)
    # the series are the point, not the part's metrics (a zero gain has no relative gain error)
    job.result = lambda loop, b, rows: ("finished",)  # type: ignore[method-assign]
    loop = ContactLoop(job, [cfg], "outer", "inner", lambda _: None)
    assert loop.run() == [("finished",)]
    return loop.rows_of(0)


@pytest.fixture(scope="module")
def lqr_case() -> tuple:
    """The env driven by the LQR's own f* = scale iota_k chi_k (its gains as the full loop with
    outer=lqr records them), and that full loop."""
    env = suite.load("contact", {"random": 3, "action": "admittance", "time_limit": 1.0, **FAST})
    first = env.reset()  # draws the episode's seed
    task = env.task
    assert task.seed == np.random.RandomState(3).randint(0, 2**31 - 1)
    full = _full_loop(task, ["outer=lqr"])
    gains, k = full["gain"], [0]

    def lqr(obs) -> float:  # f*_k = force_scale iota_k [x_k, x_d,k] [N], as a = f* / limit
        f = task.loop.scale * float(gains[k[0]] @ [obs["x"][0], obs["x_d"][0]])
        k[0] += 1
        return f / task.force_limit_N

    _drive(env, lqr, first)
    return env, full


def test_lqr_command_reproduces_the_full_loop_with_outer_lqr(lqr_case) -> None:
    """The same force and position at every outer sample, to 1e-12 relative: the action passes
    f* through a = f* / force_limit_N and back (f* = force_limit_N a), a rounding of about 1 ulp
    per sample (measured: x, f and q to the bit, x_r within 3e-16 relative)."""
    env, full = lqr_case
    mine = env.task.loop.rows_of(0)
    assert env.task.k == 100
    assert np.abs(full["force_N"]).max() > 1.0  # in contact, pressing
    for name in ("x", "x_d", "x_r", "force_N", "force_measured_N"):
        np.testing.assert_allclose(mine[name], full[name], rtol=1e-12, atol=1e-15, err_msg=name)
    np.testing.assert_allclose(mine["q"], full["q"], rtol=0, atol=1e-12)


def test_metrics_and_rewards_are_the_loops_cost(lqr_case) -> None:
    """``cost`` is the loop's (57) over the samples, and the rewards are −r_{k+1} / cost_scale."""
    env, full = lqr_case
    metrics, rows, task = env.task.episode_metrics(), env.task.loop.rows_of(0), env.task
    f = rows["force_N"] / task.loop.scale
    r = task.S * (rows["x"] - rows["x_d"]) ** 2 + task.R * f**2
    assert metrics["cost"] == pytest.approx(r.sum(), rel=1e-12)
    assert metrics["steps"] == 100
    # rewards 0 .. 98 are r_1 .. r_99 (the last one is the episode's end state, not logged)
    np.testing.assert_allclose(np.array(task.rewards[:-1]), -r[1:] / 1e-3, rtol=1e-12)


def test_zero_command_is_the_full_loop_of_a_zero_gain_bit_for_bit() -> None:
    """press3d with the default inner loop (prbfnn): f* = 0 every sample is outer=fixed with
    iota = 0 (f* = 0 chi), the same trajectory to the bit."""
    over = ["experiment.press3d.settle_s=0.2"]
    env = suite.load("press3d", {"random": 1, "action": "admittance", "time_limit": 0.3,
                                 "overrides": over})  # fmt: skip
    _drive(env, lambda obs: 0.0)
    full = _full_loop(env.task, ["outer=fixed", "outer.gain=[0.0,0.0]"])
    mine = env.task.loop.rows_of(0)
    assert np.abs(mine["force_N"]).min() > 1.0  # the sagged hand is inside the surface
    for name in ("x", "x_r", "force_N", "force_measured_N", "q", "hand_pos"):
        np.testing.assert_array_equal(mine[name], full[name], err_msg=name)


def test_same_seed_same_episode_and_gymnasium_equals_dm_env() -> None:
    kwargs = {"action": "admittance", "time_limit": 0.2, **FAST}
    actions = np.random.default_rng(0).uniform(-1, 1, size=(20, 1))

    def gym_run(seed: int) -> list[np.ndarray]:
        env = gymnasium.make("admittance_bench/Contact-v0", **kwargs).unwrapped
        obs, _ = env.reset(seed=seed)
        seen = [np.concatenate(list(obs.values()))]
        for a in actions:
            obs, *_ = env.step(a)
            seen.append(np.concatenate(list(obs.values())))
        return seen

    dm = suite.load("contact", {"random": 5, **kwargs})
    step = dm.reset()
    seen = [np.concatenate(list(step.observation.values()))]
    for a in actions:
        seen.append(np.concatenate(list(dm.step(a).observation.values())))
    np.testing.assert_array_equal(np.array(gym_run(5)), np.array(seen))


def test_a_crossed_bound_ends_the_episode_with_the_reason() -> None:
    """The app's bounds (here |f| <= 5 N) end the episode as MuJoCo's instability does in the
    torque tasks: terminated, reward 0, the reason in info; reset starts again."""
    over = [*FAST["overrides"], "bounds.force_N=5.0"]
    env = gymnasium.make("admittance_bench/Contact-v0", action="admittance", time_limit=2.0,
                         inner="computed_torque", overrides=over)  # fmt: skip
    env.reset(seed=0)
    n = 0
    for n in range(200):  # noqa: B007 (n is the step count at the end)
        obs, reward, terminated, truncated, info = env.step(np.array([-1.0]))  # f* = -30 N
        if terminated or truncated:
            break
    assert terminated and not truncated and 0 < n < 199
    assert reward == 0.0 and obs in env.observation_space
    assert "force" in info["reason"] and "sample" in info["reason"] and "\n" not in info["reason"]
    assert info["episode_metrics"]["steps"] == n + 1
    env.reset(seed=0)
    _, _, terminated, _, info = env.step(np.array([0.0]))
    assert not terminated and "reason" not in info


@pytest.mark.parametrize(
    ("action", "why"),
    [(np.array([np.nan]), "1 of 1 entries not finite"), (np.zeros(7), "its shape is (7,)")],
)
def test_a_bad_action_is_one_value_error_and_the_episode_goes_on(action, why) -> None:
    env = suite.load("contact", {"random": 0, "action": "admittance", "time_limit": 0.05, **FAST})
    env.reset()
    with pytest.raises(ValueError, match=r"^action=.*is invalid: allowed is 1 finite force") as e:
        env.step(action)
    assert why in str(e.value) and env.task.k == 0
    assert env.step(np.array([0.5])).mid() and env.task.k == 1


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"action": "force"}, "action='force' is invalid: allowed is one of ['torque', 'admit"),
        ({"inner": "pd"}, "inner='pd' is invalid: allowed is 'prbfnn' (unused) with action='tor"),
        ({"action": "admittance", "init_noise_rad": 0.1}, "init_noise_rad=0.1 is invalid"),
        ({"action": "admittance", "inner": "nope"}, "inner"),
        ({"action": "admittance", "time_limit": float("inf")}, "time_limit=inf is invalid"),
        ({"action": "admittance", "overrides": ["experiment.full_stack.reference=solve"]},
         "experiment.full_stack.reference='solve' is invalid"),
    ],
)  # fmt: skip
def test_bad_options_raise_one_line(kwargs: dict, message: str) -> None:
    with pytest.raises(ConfigError) as err:
        suite.load("contact", kwargs)
    assert message in str(err.value) and "\n" not in str(err.value), str(err.value)


def test_only_flat_observation_among_the_environment_kwargs() -> None:
    with pytest.raises(ConfigError, match="environment_kwargs='n_sub_steps' is invalid"):
        suite.load("wipe", {"action": "admittance"}, {"n_sub_steps": 2})


def test_the_readme_example_runs_verbatim(capsys: pytest.CaptureFixture[str]) -> None:
    """The suite README's example, as printed: the default settling and inner loop (prbfnn), 1 s
    of constant f* = -9 N; it ends truncated with the metrics of its 100 samples."""
    readme = Path(suite.__file__).parent / "README.md"
    blocks = [b.split("```", 1)[0] for b in readme.read_text().split("```python\n")[1:]]
    (code,) = [b for b in blocks if 'action="admittance"' in b]
    exec(compile(code, str(readme), "exec"), {})
    assert "'steps': 100" in capsys.readouterr().out
