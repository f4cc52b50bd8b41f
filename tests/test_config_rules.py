"""The range checks of config/: one copy of each rule, each failing with its one-line message.

The checks run on a composed config before any model is loaded (``validate`` checks the ranges
first), so each case here costs a composition.
"""

from __future__ import annotations

import pytest

from admittance_bench.config.validate import RULES, validate
from admittance_bench.errors import ConfigError, invalid
from admittance_bench.robot import RIGHT_ARM
from admittance_bench.run.compose import compose_config

FS = "experiment.full_stack"


def test_invalid_is_the_one_format() -> None:
    err = invalid("outer.forgetting", 1.5, "0 < beta <= 1")
    assert isinstance(err, ConfigError)
    assert str(err) == "outer.forgetting=1.5 is invalid: allowed is 0 < beta <= 1"
    err = invalid("env.period_s", 0.1, "a whole\n multiple", "why")
    assert str(err) == "env.period_s=0.1 is invalid: allowed is a whole multiple (why)"


SUBSET = f"a non-empty subset of {list(RIGHT_ARM)}"


@pytest.mark.parametrize(
    ("key", "given", "shown", "allowed"),
    [
        (f"{FS}.reference", "exact", "'exact'", "integral or solve"),
        (f"{FS}.direction", "up", "'up'", "motion or scene"),
        (f"{FS}.length_scale_m", "0", "0.0", "a number > 0"),
        (f"{FS}.integral_gain", "-0.1", "-0.1", "a number > 0"),
        (f"{FS}.settle_s", "-1", "-1.0", "a number >= 0"),
        (f"{FS}.surface_gap_m", "-0.01", "-0.01", "a number >= 0"),
        (f"{FS}.reference_lowpass_s", "-1", "-1.0", "a number >= 0"),
        (f"{FS}.rate_limit_m_s", "-0.5", "-0.5", "a number >= 0"),
        (f"{FS}.smoothing_rad_s", "-1", "-1.0", "a number >= 0"),
        (f"{FS}.active_joints", "[]", "[]", SUBSET),
        (f"{FS}.active_joints", "[right_s1,right_s1]", "['right_s1', 'right_s1']", SUBSET),
        (f"{FS}.active_joints", "[right_s1,left_s0]", "['right_s1', 'left_s0']", SUBSET),
        (f"{FS}.active_joints", "[right_s0,right_s1]", "['right_s0', 'right_s1']",
         f"one joint with {FS}.direction=motion (or direction=scene)"),
        ("experiment.tracking.joint", "left_s1", "'left_s1'", f"one of {list(RIGHT_ARM)}"),
    ],
)  # fmt: skip
def test_full_stack_checks_name_key_value_and_range(
    key: str, given: str, shown: str, allowed: str
) -> None:
    cfg = compose_config(["experiment=full_stack", f"{key}={given}"])
    with pytest.raises(ConfigError) as err:
        validate(cfg)
    assert str(err.value) == f"{key}={shown} is invalid: allowed is {allowed}"


def test_two_active_joints_are_valid_with_the_scene_direction() -> None:
    """The rule is on the pair (active_joints, direction): with direction=scene the same joints
    pass the range checks, and the failure above is the pair's, not the joints'."""
    cfg = compose_config([
        "experiment=full_stack", f"{FS}.active_joints=[right_s0,right_s1]", f"{FS}.direction=scene",
        "experiment.parts=[]",
    ])  # fmt: skip
    validate(cfg)  # no part: no model is loaded


def test_each_key_has_one_rule() -> None:
    keys = [key for key, _, _ in RULES]
    assert len(keys) == len(set(keys))
