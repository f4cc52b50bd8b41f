"""The registry of experiment parts (``config.parts``) against the configs and the loops."""

from __future__ import annotations

import importlib
import inspect

import pytest

from admittance_bench.config.parts import PARTS, TIMED, experiments, parts_of
from admittance_bench.config.schema import ExperimentSchema
from admittance_bench.errors import ConfigError
from admittance_bench.run.compose import compose_config


def test_every_part_an_experiment_runs_is_registered_and_every_registered_part_runs() -> None:
    run = {p for parts in experiments().values() for p in parts}
    assert run - set(PARTS) == set(), "parts of configs/experiment/*.yaml missing from PARTS"
    assert set(PARTS) - run == set(), "registered parts that no experiment runs"


def test_every_experiment_block_of_the_schema_is_a_registered_part() -> None:
    """A block ``experiment.<part>`` of the schema belongs to a part of the registry."""
    blocks = {
        name
        for name, value in vars(ExperimentSchema()).items()
        if hasattr(value, "__dataclass_fields__")
    }
    assert blocks and blocks <= set(PARTS), blocks - set(PARTS)


@pytest.mark.parametrize("name", list(PARTS))
def test_each_loop_is_importable_with_the_signature_of_its_kind(name: str) -> None:
    module, function = PARTS[name].loop
    fn = getattr(importlib.import_module(module), function)
    params = list(inspect.signature(fn).parameters)
    assert len(params) == (3 if PARTS[name].over_rows else 2), params


@pytest.mark.parametrize("name", [n for n, p in PARTS.items() if p.files is not None])
def test_each_writer_of_own_files_takes_run_dir_block_and_record(name: str) -> None:
    module, function = PARTS[name].files  # type: ignore[misc]
    fn = getattr(importlib.import_module(module), function)
    assert list(inspect.signature(fn).parameters) == ["run_dir", "block", "record"]


def test_parts_run_in_registry_order_and_unknown_parts_are_refused() -> None:
    assert parts_of(["full_stack", "tracking", "admittance"]) == [
        "tracking",
        "admittance",
        "full_stack",
    ]
    assert experiments()["paper"] == ("tracking", "admittance", "full_stack")
    assert TIMED == ("full_stack", "press3d", "wipe")
    from admittance_bench.config.validate import validate

    cfg = compose_config(["experiment=tracking"])
    cfg.experiment.parts = ["tracking", "lift"]
    with pytest.raises(ConfigError, match=r"^experiment.parts=\['tracking', 'lift'\] is invalid"):
        validate(cfg)
