"""Range checks on a composed config, each failing with one line naming key, value and range.

Types are checked by OmegaConf against the schemas in ``schema.py`` while Hydra composes the
config; the ranges, which dataclasses cannot express, are checked here before anything runs.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from omegaconf import DictConfig

from admittance_bench.errors import ConfigError

Rule = tuple[str, Callable[[Any], bool], str]


def _num(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


# (key, predicate, what is allowed). A key absent from the config is skipped: the rule belongs to
# the controller or experiment that has it.
RULES: list[Rule] = [
    ("seed", lambda v: _int(v) and v >= 0, "an integer >= 0"),
    ("admittance.S", lambda v: _num(v) and v >= 0, "a number S >= 0"),
    ("admittance.R", lambda v: _num(v) and v > 0, "a number R > 0"),
    ("admittance.G", _num, "a finite number"),
    ("outer.forgetting", lambda v: _num(v) and 0 < v <= 1, "0 < beta <= 1"),
    ("baseline_outer.forgetting", lambda v: _num(v) and 0 < v <= 1, "0 < beta <= 1"),
    ("inner.nodes_initial", lambda v: _int(v) and v >= 1, "an integer >= 1"),
    ("baseline_inner.nodes_initial", lambda v: _int(v) and v >= 1, "an integer >= 1"),
    ("inner.gamma", lambda v: _num(v) and 0 < v < 1, "0 < gamma < 1"),
    ("inner.prune_threshold", lambda v: _num(v) and v > 0, "a number pi > 0"),
    ("env.period_s", lambda v: _num(v) and v > 0, "a period > 0 [s]"),
    ("scene.timestep_s", lambda v: _num(v) and v > 0, "a time step > 0 [s]"),
]

# experiment durations and windows
for _part in ("tracking", "admittance", "full_stack"):
    RULES.append(
        (f"experiment.{_part}.duration_s", lambda v: _num(v) and v > 0, "a duration > 0 [s]")
    )
    RULES.append(
        (f"experiment.{_part}.eval_start_s", lambda v: _num(v) and v >= 0, "a time >= 0 [s]")
    )


def _lookup(cfg: DictConfig, key: str) -> tuple[bool, Any]:
    node: Any = cfg
    for part in key.split("."):
        if not isinstance(node, DictConfig) or part not in node:
            return False, None
        node = node[part]
    return True, node


def validate(cfg: DictConfig) -> None:
    """Raise ``ConfigError`` on the first out-of-range value, naming key, value and range."""
    for key, ok, allowed in RULES:
        present, value = _lookup(cfg, key)
        if present and not ok(value):
            raise ConfigError(f"{key}={value!r} is invalid: allowed is {allowed}")
    _check_windows(cfg)
    _check_periods(cfg)


def _check_windows(cfg: DictConfig) -> None:
    for part in ("tracking", "admittance", "full_stack"):
        present, block = _lookup(cfg, f"experiment.{part}")
        if present and "eval_start_s" in block and block.eval_start_s >= block.duration_s:
            raise ConfigError(
                f"experiment.{part}.eval_start_s={block.eval_start_s!r} is invalid: allowed is "
                f"a time before experiment.{part}.duration_s={block.duration_s!r}"
            )


def _check_periods(cfg: DictConfig) -> None:
    """The outer-loop period must be a whole number of physics steps (dm_control's rule)."""
    has_env, period = _lookup(cfg, "env.period_s")
    has_dt, dt = _lookup(cfg, "scene.timestep_s")
    if has_env and has_dt:
        steps = period / dt
        if abs(steps - round(steps)) > 1e-9 * max(1.0, steps) or round(steps) < 1:
            raise ConfigError(
                f"env.period_s={period!r} is invalid: allowed is a whole multiple of "
                f"scene.timestep_s={dt!r}"
            )
