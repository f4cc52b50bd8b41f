"""Range checks on a composed config, each failing with one line naming key, value and range.

Types are checked by OmegaConf against the schemas in ``schema.py`` while Hydra composes the
config; the ranges, which dataclasses cannot express, are checked here before anything runs:
the rules below, the scene (file, keyframe, the contact plugin's acceptance of the ``env``
config: the plugin is the judge of its own values) and every controller the experiment's parts
build (checked by its class's ``check_parameters`` with the run's arguments, without building it,
so a gain it rejects fails here and not an hour in).
"""

from __future__ import annotations

import json
import math
from typing import Any

from omegaconf import DictConfig, OmegaConf

from admittance_bench.config.buildable import check_parts
from admittance_bench.config.numbers import check_numbers
from admittance_bench.config.parts import PARTS
from admittance_bench.config.rules import Rule, integer, num
from admittance_bench.env.sensor import ForceSensor
from admittance_bench.errors import invalid
from admittance_bench.robot import RIGHT_ARM

_num, _int = num, integer


# (key, predicate, what is allowed). A key absent from the config is skipped: the rule belongs to
# the experiment that has it. The parts' own rules are in their records (config.parts); the
# controllers' ranges in their classes (``RANGES``, control.ranges).
RULES: list[Rule] = [
    ("seed", lambda v: _int(v) and v >= 0, "an integer >= 0"),
    ("bounds.factor", lambda v: _num(v) and v > 0, "a number > 0"),
    ("bounds.force_N", lambda v: v is None or (_num(v) and v > 0), "null or a number > 0"),
    ("bounds.position", lambda v: v is None or (_num(v) and v > 0), "null or a number > 0"),
    ("bounds.workspace_m", lambda v: _num(v) and v > 0, "a number > 0"),
    ("bounds.cost", lambda v: v is None or (_num(v) and v > 0), "null or a number > 0"),
    ("bounds.gain", lambda v: v is None or (_num(v) and v > 0), "null or a number > 0"),
    ("bounds.amplification", lambda v: v is None or (_num(v) and v >= 1), "null or a number >= 1"),
    ("bounds.torque_hold_s", lambda v: _num(v) and v > 0, "a number > 0 [s]"),
    ("admittance.S", lambda v: _num(v) and v >= 0, "a number S >= 0"),
    ("admittance.R", lambda v: _num(v) and v > 0, "a number R > 0"),
    ("admittance.G", _num, "a finite number"),
    ("env.period_s", lambda v: _num(v) and v > 0, "a period > 0 [s]"),
    ("scene.timestep_s", lambda v: _num(v) and v > 0, "a time step > 0 [s]"),
    ("scene.max_joint_speed_rad_s", lambda v: _num(v) and v > 0, "a speed > 0 [rad/s]"),
    ("rerun", lambda v: isinstance(v, bool), "true or false"),
    ("env.force_scale", lambda v: _num(v) and v > 0, "a scale > 0 [N per normalized unit]"),
    ("env.rate", _num, "a finite number"),
    ("env.seed", lambda v: _int(v) and 0 <= v <= 2**53, "an integer in [0, 2**53]"),
    ("env.horizon_s", lambda v: _num(v) and v > 0, "a horizon > 0 [s]"),
    ("recorder.robot_rate_hz", lambda v: _num(v) and v > 0, "a rate > 0 [Hz]"),
]
for _part in PARTS.values():
    RULES += _part.rules


def _lookup(cfg: DictConfig, key: str) -> tuple[bool, Any]:
    node: Any = cfg
    for part in key.split("."):
        if not isinstance(node, DictConfig) or part not in node:
            return False, None
        node = node[part]
    return True, node


# the configs validated in this process, by content: the command line's check and the run that
# follows it validate a config once
_VALIDATED: set[str] = set()


def _content(cfg: DictConfig) -> str | None:
    """The config without Hydra's own node, as JSON (None if it does not resolve)."""
    try:
        container = OmegaConf.to_container(cfg, resolve=True)
    except Exception:  # an interpolation that fails: the checks below report it
        return None
    assert isinstance(container, dict)
    return json.dumps({str(k): v for k, v in container.items() if k != "hydra"},
                      sort_keys=True, default=repr)  # fmt: skip


def validate(cfg: DictConfig) -> None:
    """Raise ``ConfigError`` on the first out-of-range value, naming key, value and range.

    A config already validated in this process (same content) is not checked again.
    """
    content = _content(cfg)
    if content is not None and content in _VALIDATED:
        return
    _validate(cfg)
    if content is not None:
        _VALIDATED.add(content)


def _validate(cfg: DictConfig) -> None:
    for key, ok, allowed in RULES:
        present, value = _lookup(cfg, key)
        if present and not ok(value):
            raise invalid(key, value, allowed)
    _check_controller_ranges(cfg)
    _check_windows(cfg)
    _check_periods(cfg)
    _check_horizon(cfg)
    _check_sensor(cfg)
    _check_parts(cfg)
    check_numbers(cfg)  # every number, whatever its key: finite, normal, not near overflow
    check_parts(cfg)


def _check_controller_ranges(cfg: DictConfig) -> None:
    """The ranges each configured controller's class declares (``RANGES``), on its keys, for the
    controllers the experiment does not check otherwise: one it builds whose class has
    ``check_parameters`` has its ranges checked there (``check_parts``), once."""
    import hydra.utils

    parts = [str(p) for p in cfg.get("experiment", {}).get("parts", []) if str(p) in PARTS]
    built = {k for p in parts for k in PARTS[p].controllers}
    for key in ("outer", "baseline_outer", "inner", "baseline_inner"):
        node = cfg.get(key)
        if not isinstance(node, DictConfig) or not node.get("_target_"):
            continue
        try:
            cls = hydra.utils.get_class(str(node._target_))
        except Exception:  # reported with its key when the controllers are checked (buildable)
            continue
        if key in built and hasattr(cls, "check_parameters"):
            continue
        for name, rng in getattr(cls, "RANGES", {}).items():
            if name in node:
                rng.check(f"{key}.{name}", node[name])


def _check_windows(cfg: DictConfig) -> None:
    for part in (name for name, p in PARTS.items() if p.episode):
        present, block = _lookup(cfg, f"experiment.{part}")
        if present and "eval_start_s" in block and block.eval_start_s >= block.duration_s:
            raise invalid(
                f"experiment.{part}.eval_start_s", block.eval_start_s,
                f"a time before experiment.{part}.duration_s={block.duration_s!r}",
            )  # fmt: skip


def _check_periods(cfg: DictConfig) -> None:
    """The outer-loop period must be a whole number of physics steps (dm_control's rule), and
    the evaluation window of each outer-loop part must hold a sample of it."""
    has_env, period = _lookup(cfg, "env.period_s")
    has_dt, dt = _lookup(cfg, "scene.timestep_s")
    if has_env and has_dt:  # first: it also rejects periods far below a step (1e-300 s)
        steps = period / dt
        if (
            not math.isfinite(steps)
            or abs(steps - round(steps)) > 1e-9 * max(1.0, steps)
            or round(steps) < 1
        ):
            raise invalid("env.period_s", period, f"a whole multiple of scene.timestep_s={dt!r}")
    for part in (name for name, p in PARTS.items() if p.sampled):
        present, block = _lookup(cfg, f"experiment.{part}")
        if has_env and present and "duration_s" in block and "eval_start_s" in block:
            last = (round(block.duration_s / period) - 1) * period  # time of the last sample
            if last < block.eval_start_s:
                raise invalid(
                    "env.period_s", period,
                    "a period that leaves a sample in the evaluation window",
                    f"its last sample of experiment.{part}.duration_s={block.duration_s!r} "
                    f"(t={last:.6g} s) is before eval_start_s={block.eval_start_s!r}",
                )  # fmt: skip


def _check_horizon(cfg: DictConfig) -> None:
    """A random walk's horizon covers every episode of the experiment's parts in contact (their
    settling included; ``tracking`` moves freely): the
    walk is held at its last value after it, which no experiment should meet unawares."""
    present, profile = _lookup(cfg, "env.profile")
    has_horizon, horizon = _lookup(cfg, "env.horizon_s")
    has_exp, experiment = _lookup(cfg, "experiment")
    if not (present and profile == "random_walk" and has_horizon and has_exp):
        return
    for part in experiment.get("parts", []):
        block = experiment.get(str(part))
        if part != "tracking" and isinstance(block, DictConfig) and _num(block.get("duration_s")):
            settle = block.get("settle_s", 0.0)
            need = float(block.duration_s) + (float(settle) if _num(settle) else 0.0)
            if horizon < need:
                raise invalid(
                    "env.horizon_s", horizon,
                    f"a horizon >= experiment.{part}'s episode ({need:g} s with its settling)",
                )  # fmt: skip


def _check_sensor(cfg: DictConfig) -> None:
    """The force sensor's keys, as ``ForceSensor`` checks them: noise >= 0, 3 bias values, a
    cutoff below the physics step's Nyquist frequency, a whole delay in steps."""
    present, sensor = _lookup(cfg, "sensor")
    has_dt, dt = _lookup(cfg, "scene.timestep_s")
    if present and has_dt:
        ForceSensor.from_config(sensor, 1, [0], float(dt))


def _check_parts(cfg: DictConfig) -> None:
    known = tuple(PARTS)
    present, parts = _lookup(cfg, "experiment.parts")
    if present and not all(str(p) in known for p in parts):
        raise invalid("experiment.parts", list(parts), f"a subset of {list(known)}")
    present, joint = _lookup(cfg, "experiment.tracking.joint")
    if present and joint not in RIGHT_ARM:
        raise invalid("experiment.tracking.joint", joint, f"one of {list(RIGHT_ARM)}")
    present, active = _lookup(cfg, "experiment.full_stack.active_joints")
    if present:
        names = [str(a) for a in active]
        if not names or any(a not in RIGHT_ARM for a in names) or len(set(names)) < len(names):
            raise invalid(
                "experiment.full_stack.active_joints",
                names,
                f"a non-empty subset of {list(RIGHT_ARM)}",
            )
        if cfg.experiment.full_stack.get("direction") == "motion" and len(names) != 1:
            raise invalid(
                "experiment.full_stack.active_joints", names,
                "one joint with experiment.full_stack.direction=motion (or direction=scene)",
            )  # fmt: skip
