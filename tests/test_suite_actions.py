"""The agents' entry points: a bad action is one ``ValueError`` naming it before MuJoCo sees it
(dm_env and Gymnasium), and unstable physics from legal actions ends the episode."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

from admittance_bench import suite
from admittance_bench.errors import ActionError
from admittance_bench.suite.actions import check_action

ALLOWED = "allowed is 7 finite torques [N m] of shape (7,)"
BAD_ACTIONS = [
    (np.full(7, np.nan), "7 of 7 entries not finite, first action[0]=nan"),
    (np.array([0, 0, 0, np.inf, 0, 0, 0.0]), "1 of 7 entries not finite, first action[3]=inf"),
    (np.zeros(6), "its shape is (6,)"),
    (np.zeros((1, 7)), "its shape is (1, 7)"),
    (0.0, "its shape is ()"),
    (np.zeros(7, dtype=bool), "its dtype is bool"),
    (np.zeros(7, dtype=complex), "its dtype is complex128"),
    (["a"] * 7, "its dtype is <U1"),
    (None, "its dtype is object"),
    ([[1.0, 2.0], [3.0]], "a ragged sequence"),
]


@pytest.mark.parametrize(("action", "why"), BAD_ACTIONS)
def test_check_action_names_the_action_and_what_is_wrong(action, why: str) -> None:
    with pytest.raises(ActionError) as err:
        check_action(action, (7,))
    line = str(err.value)
    assert line.startswith("action=") and ALLOWED in line and f"({why}" in line, line
    assert "\n" not in line and isinstance(err.value, ValueError)


def test_check_action_returns_a_float64_copy_of_a_real_action() -> None:
    given = np.arange(7, dtype=np.int32)
    out = check_action(given, (7,))
    assert out.dtype == np.float64 and out.shape == (7,)
    np.testing.assert_array_equal(out, given)
    out[0] = 5.0
    assert given[0] == 0  # a copy: the caller's array is not the environment's
    np.testing.assert_array_equal(check_action([1, 2.5], (2,), name="u"), [1.0, 2.5])
    with pytest.raises(ActionError, match=r"^u=\[1\. nan\] is invalid: allowed is 2 finite"):
        check_action([1.0, np.nan], (2,), name="u")


def _gym() -> gymnasium.Env:
    return gymnasium.make("admittance_bench/Contact-v0", time_limit=0.05).unwrapped


def _dm():
    return suite.load("contact", {"random": 0, "time_limit": 0.05})


@pytest.mark.parametrize(("action", "why"), [BAD_ACTIONS[0], BAD_ACTIONS[2]])
def test_a_bad_action_is_one_value_error_in_gymnasium_and_the_env_goes_on(action, why) -> None:
    env = _gym()
    env.reset(seed=0)
    time_before = env.dm_env.physics.data.time
    with pytest.raises(ValueError, match=r"^action=.*is invalid") as err:
        env.step(action)
    assert why in str(err.value)
    assert env.dm_env.physics.data.time == time_before  # MuJoCo never stepped
    assert np.all(env.dm_env.physics.data.warning.number == 0)  # and never warned
    env.reset(seed=0)
    obs, reward, terminated, truncated, _ = env.step(np.zeros(7))
    assert obs in env.observation_space and not terminated and np.isfinite(reward)


@pytest.mark.parametrize(("action", "why"), [BAD_ACTIONS[0], BAD_ACTIONS[2]])
def test_a_bad_action_is_one_value_error_in_dm_env_and_the_env_goes_on(action, why) -> None:
    env = _dm()
    env.reset()
    with pytest.raises(ValueError, match=r"^action=.*is invalid") as err:
        env.step(action)
    assert why in str(err.value)
    assert env.physics.data.time == 0.0 and np.all(env.physics.data.warning.number == 0)
    env.reset()
    step = env.step(np.zeros(7))
    assert step.mid() and np.isfinite(step.reward)


# legal torques on a legal but far too coarse physics step (50 ms): the held left arm's PD and the
# bang-bang right arm diverge within a second, and MuJoCo flags the accelerations (mjWARN_BADQACC)
UNSTABLE = {
    "time_limit": 5.0, "overrides": ["scene.timestep_s=0.05", "env.period_s=0.05"],
    "environment_kwargs": {"n_sub_steps": 1},
}  # fmt: skip


def _bang_bang(n: int) -> np.ndarray:
    effort = np.array([50.0, 100.0, 50.0, 50.0, 15.0, 15.0, 15.0])
    return effort if (n // 2) % 2 else -effort


def test_unstable_physics_terminates_the_gymnasium_episode_with_the_reason() -> None:
    env = gymnasium.make("admittance_bench/Tracking-v0", **UNSTABLE)
    env.reset(seed=0)
    for n in range(100):  # 5 s
        obs, reward, terminated, truncated, info = env.step(_bang_bang(n))
        if terminated or truncated:
            break
    assert terminated and not truncated, n
    assert 0 < n < 99  # well before the time limit
    assert info["reason"].startswith("unstable physics in the control step from t=")
    assert "mjWARN_BADQACC" in info["reason"] and "\n" not in info["reason"]
    assert reward == 0.0 and obs in env.observation_space  # the state MuJoCo reset to
    assert info["episode_metrics"]["steps"] == n
    obs, _ = env.reset(seed=0)  # a new episode, from the same start as the first
    _, _, terminated, _, info = env.step(np.zeros(7))
    assert not terminated and "reason" not in info


def test_unstable_physics_is_dm_env_termination_with_the_reason() -> None:
    """dm_env has no ``terminated``: the step is its termination (LAST, discount 0), the reason
    is ``env.termination_reason``, and the next step starts a new episode."""
    kwargs = {k: v for k, v in UNSTABLE.items() if k != "environment_kwargs"}
    env = suite.load("tracking", {"random": 0, **kwargs}, UNSTABLE["environment_kwargs"])
    step, n = env.reset(), 0
    while not step.last():
        step, n = env.step(_bang_bang(n)), n + 1
    assert n < 100 and step.discount == 0.0 and step.reward == 0.0
    assert all(np.all(np.isfinite(v)) for v in step.observation.values())
    assert "mjWARN_BADQACC" in env.termination_reason
    assert env.step(np.zeros(7)).first()  # dm_control: a step after the last one resets
    assert env.termination_reason is None
