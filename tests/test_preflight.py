"""The preflight's shortcut for sweep jobs that differ only in values: the config Hydra composes."""

from __future__ import annotations

import pytest
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from omegaconf import OmegaConf

from admittance_bench.assets import config_dir
from admittance_bench.config.schema import register_schemas
from admittance_bench.errors import ConfigError
from admittance_bench.launch.preflight import _with_values, check_command_line

BASE = ["experiment=full_stack", "seed=0", "outer.forgetting=0.9", "env.period_s=0.01"]


@pytest.fixture
def hydra_repo():
    register_schemas()
    with initialize_config_dir(str(config_dir()), version_base="1.3"):
        yield GlobalHydra.instance().config_loader().repository


@pytest.mark.parametrize(
    "job",
    [
        ["experiment=full_stack", "seed=7", "outer.forgetting=0.95", "env.period_s=0.02"],
        ["experiment=full_stack", "seed=3", "outer.forgetting=0.9", "env.period_s=0.01"],
        ["experiment=full_stack", "seed=0", "outer.forgetting=1", "env.period_s=0.01"],
    ],
)
def test_a_value_only_job_is_exactly_what_hydra_composes(hydra_repo, job: list[str]) -> None:
    base = compose("config", overrides=BASE)
    shortcut = _with_values(BASE, base, job, hydra_repo)
    assert shortcut is not None
    composed = compose("config", overrides=job)
    assert OmegaConf.to_container(shortcut, resolve=True) == OmegaConf.to_container(
        composed, resolve=True
    )
    assert OmegaConf.to_container(base, resolve=True)["seed"] == 0  # the base is not changed


@pytest.mark.parametrize(
    "job",
    [
        ["experiment=tracking", "seed=0", "outer.forgetting=0.9", "env.period_s=0.01"],  # group
        ["experiment=full_stack", "seed=0", "outer.forgetting=0.9"],  # another shape
        ["experiment=full_stack", "seed=0", "outer.forgtting=0.9", "env.period_s=0.01"],  # key
        ["experiment=full_stack", "seed=0", "outer.forgetting=abc", "env.period_s=0.01"],  # type
        ["experiment=full_stack", "seed=0", "+outer.extra=1", "env.period_s=0.01"],  # an add
    ],
)
def test_anything_else_is_left_to_hydra(hydra_repo, job: list[str]) -> None:
    base = compose("config", overrides=BASE)
    assert _with_values(BASE, base, job, hydra_repo) is None


@pytest.mark.parametrize(
    ("base_overrides", "job"),
    [
        (["admittance={S:2.0}"], ["admittance={R:3.0}"]),  # a dict merges: S=2 would stay
        (["seed=1", "seed=5"], ["seed=2", "seed=5"]),  # the later override wins
        (["admittance.S=2.0", "admittance={S:4.0}"], ["admittance.S=3.0", "admittance={S:4.0}"]),
    ],
)
def test_overrides_whose_order_or_merge_matters_are_composed(
    hydra_repo, base_overrides: list[str], job: list[str]
) -> None:
    base = compose("config", overrides=base_overrides)
    assert _with_values(base_overrides, base, job, hydra_repo) is None


def test_a_bad_value_in_a_late_job_still_fails_with_its_one_line_check() -> None:
    register_schemas()
    argv = ["-m", "experiment=admittance", "seed=0,1,2", "outer.forgetting=0.9,1.5"]
    with pytest.raises(ConfigError, match="outer.forgetting=1.5"):
        check_command_line(argv)
    assert check_command_line(["-m", "experiment=admittance", "seed=0,1,2,3"]) == 4
