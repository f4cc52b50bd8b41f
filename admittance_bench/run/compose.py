"""Compose the app's config in-process (tests, notebooks, the dm_control tasks), as the CLI does."""

from __future__ import annotations

from collections.abc import Sequence

from hydra import compose, initialize_config_dir
from omegaconf import DictConfig

from admittance_bench.assets import config_dir
from admittance_bench.config.schema import register_schemas


def compose_config(overrides: Sequence[str] = ()) -> DictConfig:
    """The config ``admittance-bench`` would run with these command-line overrides."""
    register_schemas()
    with initialize_config_dir(str(config_dir()), version_base="1.3"):
        return compose("config", overrides=list(overrides))
