"""The ``env`` group's keys as the contact plugin takes them: mapping and one-line rejections."""

from __future__ import annotations

import pytest

from admittance_bench.config.validate import validate
from admittance_bench.env.presets import plugin_config
from admittance_bench.errors import ConfigError
from admittance_bench.run.compose import compose_config


def test_friction_keys_reach_the_plugin_unscaled_and_only_when_set() -> None:
    plain = plugin_config(compose_config(["experiment=full_stack"]).env)
    assert not {"friction_viscous", "friction_coulomb", "slip_velocity"} & set(plain)
    cfg = compose_config(
        ["env.friction_viscous=3.5", "env.friction_coulomb=0.3", "env.slip_velocity=0.01"]
    )
    config = plugin_config(cfg.env)
    assert (config["friction_viscous"], config["friction_coulomb"]) == ("3.5", "0.3")
    assert config["slip_velocity"] == "0.01"
    assert {k: v for k, v in config.items() if "friction" not in k and "slip" not in k} == plain


@pytest.mark.parametrize(
    ("override", "line"),
    [
        ("env.friction_viscous=-1",
         "env.friction_viscous=-1.0 is invalid: allowed is a number >= 0 [N s/m]"),
        ("env.friction_coulomb=-0.2",
         "env.friction_coulomb=-0.2 is invalid: allowed is a number >= 0"),
        ("env.slip_velocity=0", "env.slip_velocity=0.0 is invalid: allowed is a number > 0 [m/s]"),
    ],
)  # fmt: skip
def test_bad_friction_is_one_line_naming_the_env_key(override: str, line: str) -> None:
    cfg = compose_config(["experiment=full_stack", override])
    with pytest.raises(ConfigError) as err:
        validate(cfg)
    assert str(err.value).startswith(line) and "\n" not in str(err.value), str(err.value)


@pytest.mark.parametrize(
    ("overrides", "line"),
    [
        (["experiment=full_stack", "env=random_walk", "env.horizon_s=10"],
         "env.horizon_s=10.0 is invalid: allowed is a horizon >= experiment.full_stack's episode "
         "(18 s with its settling)"),
        (["env=random_walk", "env.seed=-1"], "env.seed=-1 is invalid: allowed is an integer in"),
        (["experiment=full_stack", "env=random_walk", "env.walk_step=1"],
         "env.walk_step=1.0 is invalid: allowed is a number in [0, walk_bound]"),
        (["experiment=full_stack", "env=step", "env.step_end_s=1"],
         "env.step_end_s=1.0 is invalid: allowed is a time after step_start [s]"),
        (["experiment=admittance", "env=step", "env.step_stiffness=-1"],
         "env.step_stiffness=-1.0 is invalid: allowed is a number >= 0"),
    ],
)  # fmt: skip
def test_bad_step_and_walk_values_are_one_line(overrides: list[str], line: str) -> None:
    with pytest.raises(ConfigError) as err:
        validate(compose_config(overrides))
    assert str(err.value).startswith(line), str(err.value)


@pytest.mark.parametrize("name", ["step", "random_walk"])
def test_env_options_validate_for_every_env_part(name: str) -> None:
    for experiment in ("full_stack", "admittance", "rate_map", "paper"):
        validate(compose_config([f"experiment={experiment}", f"env={name}"]))
