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
