"""``admittance_bench/Admittance-v0``: Gymnasium's checker, the app's model-level episode as
ground truth (the LQR oracle's cost equals experiment=admittance's, the x_d restarts equal the
rate map's), the observations, the action's scale and one-line errors."""

from __future__ import annotations

import math
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import admittance_bench.suite  # noqa: F401 (registers the ids)
from admittance_bench.errors import ConfigError
from admittance_bench.report.runs import controller_view
from admittance_bench.run.admittance import run_admittance
from admittance_bench.run.compose import compose_config
from admittance_bench.run.rate_map import _desired_only
from admittance_bench.suite.admittance_env import (
    AdmittanceEnv,
    cost_ratio,
    episode_cost,
    lqr_policy,
)

ID = "admittance_bench/Admittance-v0"
ADVICE = ("is probably too",)  # unbounded observations, as in the suite's other tasks


@pytest.mark.parametrize("observe", ["none", "phase", "transitions"])
@pytest.mark.parametrize("start", ["zero", "random"])
def test_gymnasium_checker_passes(observe: str, start: str) -> None:
    env = gymnasium.make(ID, observe=observe, start=start, episode_samples=60)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    other = [str(w.message) for w in caught if not any(a in str(w.message) for a in ADVICE)]
    assert other == [] or all("DISPLAY" in m for m in other), other
    assert env.action_space.low.tolist() == [-1.0] and env.action_space.high.tolist() == [1.0]


@pytest.mark.parametrize("rate", [1.0, 0.1])
def test_lqr_as_a_policy_costs_what_the_apps_lqr_costs(rate: float) -> None:
    """The recursion (27)'s gain applied through the env: the cost (57) of experiment=admittance's
    LQR row (same seed, x0, xd0, restarts, duration), to rounding."""
    seed = 3
    cfg = compose_config(["experiment=admittance", "outer=fixed", f"env.rate={rate}",
                          f"seed={seed}", "recorder=off"])  # fmt: skip
    block, _ = run_admittance(cfg, lambda _: None)
    env = AdmittanceEnv(rate=rate)
    assert env.samples == 2000
    cost = episode_cost(env, lqr_policy(env), seed)
    assert cost == pytest.approx(controller_view(block)["admittance"]["lqr"]["cost"], rel=1e-12)
    # the fixed gain of outer=fixed, applied through the env: its cost too
    gain = np.array(cfg.outer.gain, dtype=float)
    fixed = episode_cost(env, lambda obs, k: float(gain @ obs[:2]) / env.action_scale, seed)
    assert fixed == pytest.approx(controller_view(block)["admittance"]["fixed"]["cost"], rel=1e-12)
    assert cost_ratio(env, lqr_policy(env), [seed]) == [1.0]


def test_restarts_are_the_rate_maps_and_the_seed_fixes_the_episode() -> None:
    env = AdmittanceEnv(episode_samples=400)
    seeds = [0, 7]
    expected = _desired_only(400, env.G, env.x0, env.xd0, seeds, env.restart_every, True)
    for b, seed in enumerate(seeds):
        rng = np.random.default_rng(seed)
        actions = rng.uniform(-1, 1, 400)
        runs = []
        for _ in range(2):
            obs, _ = env.reset(seed=seed)
            xd, xs = [obs[1]], [obs[0]]
            for a in actions[:-1]:
                obs, *_ = env.step(np.array([a]))
                xd.append(obs[1])
                xs.append(obs[0])
            runs.append(np.array(xs))
            np.testing.assert_array_equal(np.array(xd), expected[:, b])
        np.testing.assert_array_equal(runs[0], runs[1])


def test_dynamics_reward_and_action_scale() -> None:
    env = AdmittanceEnv(episode_samples=5, action_scale=2.0, reward_scale=0.5)
    obs, _ = env.reset(seed=0)
    x, xd = obs
    obs, reward, terminated, truncated, info = env.step(np.array([3.0]))  # clipped to 1
    assert info["force"] == 2.0 and info["k"] == 0
    assert info["cost"] == pytest.approx(env.S * (x - xd) ** 2 + env.R * 4.0)
    assert reward == pytest.approx(-0.5 * info["cost"])
    assert obs[0] == pytest.approx(env.A_e[0] * x + env.B_e[0] * 2.0)
    assert obs[1] == pytest.approx(env.G * xd)
    assert not terminated and not truncated
    for _ in range(4):
        *_, truncated, _ = env.step(np.zeros(1))
    assert truncated
    with pytest.raises(ConfigError, match="reset"):
        env.step(np.zeros(1))


def test_phase_and_transition_observations() -> None:
    env = AdmittanceEnv(rate=0.1, observe="phase", start="random", episode_samples=10)
    obs, info = env.reset(seed=1)
    k0 = info["k"]
    assert 0 <= k0 < math.ceil(2 * math.pi / 0.005)
    for j in range(3):
        theta = 0.005 * (k0 + j)
        assert obs[2:] == pytest.approx([math.sin(theta), math.cos(theta)], abs=1e-12)
        obs, *_ = env.step(np.array([0.1]))
    env = AdmittanceEnv(observe="transitions", history=2, episode_samples=10)
    obs, _ = env.reset(seed=0)
    assert obs[2:].tolist() == [0.0] * 4
    x0 = obs[0]
    obs, *_ = env.step(np.array([0.25]))
    assert obs[2:].tolist() == [x0, 1.0, 0.0, 0.0]
    x1 = obs[0]
    obs, *_ = env.step(np.array([-0.5]))
    assert obs[2:].tolist() == [x1, -2.0, x0, 1.0]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"observe": "velocity"}, "observe='velocity' is invalid"),
        ({"history": 0}, "history=0 is invalid"),
        ({"env": "nope"}, "env='nope' is invalid"),
        ({"env": "constant", "observe": "phase"}, "observe='phase' is invalid"),
        ({"start": "middle"}, "start='middle' is invalid"),
        ({"action_scale": 0.0}, "action_scale=0.0 is invalid"),
        ({"overrides": ["admittance.R=-1"]}, "admittance.R"),
    ],
)
def test_bad_options_are_one_line(kwargs: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match) as err:
        AdmittanceEnv(**kwargs)
    assert "\n" not in str(err.value)


def test_bad_actions_are_refused() -> None:
    env = AdmittanceEnv(episode_samples=3)
    env.reset(seed=0)
    for bad in (np.array([np.nan]), np.zeros(2)):
        with pytest.raises(ConfigError, match="action="):
            env.step(bad)
