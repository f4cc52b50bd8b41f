"""Compose the app's config in-process (tests, notebooks, the dm_control tasks), as the CLI does."""

from __future__ import annotations

import copy
from collections.abc import Sequence

from hydra import compose, initialize_config_dir
from omegaconf import DictConfig

from admittance_bench.assets import config_dir
from admittance_bench.config.schema import register_schemas

# Composition reads and merges every YAML file and schema (about 1 s); a copy of a composed config
# costs a twentieth of that. The config files do not change while a process runs, so the same
# overrides give the same config: each is composed once and handed out as a fresh copy.
_COMPOSED: dict[tuple[str, ...], DictConfig] = {}


def compose_config(overrides: Sequence[str] = ()) -> DictConfig:
    """The config ``admittance-bench`` would run with these command-line overrides (a fresh copy:
    changing it changes no other caller's)."""
    key = tuple(overrides)
    if key not in _COMPOSED:
        register_schemas()
        with initialize_config_dir(str(config_dir()), version_base="1.3"):
            _COMPOSED[key] = compose("config", overrides=list(overrides))
    return copy.deepcopy(_COMPOSED[key])
