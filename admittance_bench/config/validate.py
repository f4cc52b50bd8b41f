"""Range checks on a composed config, each failing with one line naming key, value and range.

Types are checked by OmegaConf against the schemas in ``schema.py`` while Hydra composes the
config; the ranges, which dataclasses cannot express, are checked here before anything runs:
the rules below, the scene (file, keyframe, the contact plugin's acceptance of the ``env``
config: the plugin is the judge of its own values) and every controller the experiment's parts
build (constructed once, as the run will, so a gain it rejects fails here and not an hour in).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from omegaconf import DictConfig

from admittance_bench.config.buildable import check_parts
from admittance_bench.config.experiment import RATE_MAP_LEARNERS
from admittance_bench.config.numbers import check_numbers
from admittance_bench.env.sensor import ForceSensor
from admittance_bench.errors import invalid
from admittance_bench.robot import RIGHT_ARM

Rule = tuple[str, Callable[[Any], bool], str]


def _num(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


# (key, predicate, what is allowed). A key absent from the config is skipped: the rule belongs to
# the controller or experiment that has it.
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
    ("outer.forgetting", lambda v: _num(v) and 0 < v <= 1, "0 < beta <= 1"),
    ("baseline_outer.forgetting", lambda v: _num(v) and 0 < v <= 1, "0 < beta <= 1"),
    ("inner.nodes_initial", lambda v: _int(v) and v >= 1, "an integer >= 1"),
    ("baseline_inner.nodes_initial", lambda v: _int(v) and v >= 1, "an integer >= 1"),
    ("inner.gamma", lambda v: _num(v) and 0 < v < 1, "0 < gamma < 1"),
    ("inner.prune_threshold", lambda v: _num(v) and v > 0, "a number pi > 0"),
    ("env.period_s", lambda v: _num(v) and v > 0, "a period > 0 [s]"),
    ("scene.timestep_s", lambda v: _num(v) and v > 0, "a time step > 0 [s]"),
    ("scene.max_joint_speed_rad_s", lambda v: _num(v) and v > 0, "a speed > 0 [rad/s]"),
    ("rerun", lambda v: isinstance(v, bool), "true or false"),
    ("env.force_scale", lambda v: _num(v) and v > 0, "a scale > 0 [N per normalized unit]"),
    ("env.rate", _num, "a finite number"),
    ("env.seed", lambda v: _int(v) and 0 <= v <= 2**53, "an integer in [0, 2**53]"),
    ("env.horizon_s", lambda v: _num(v) and v > 0, "a horizon > 0 [s]"),
    ("recorder.robot_rate_hz", lambda v: _num(v) and v > 0, "a rate > 0 [Hz]"),
    ("experiment.tracking.amplitude_rad", _num, "a finite amplitude [rad]"),
    ("experiment.tracking.time_scale_s", lambda v: _num(v) and v > 0, "a time scale > 0 [s]"),
    ("experiment.tracking.weights_logged", lambda v: _int(v) and v >= 0, "an integer >= 0"),
    ("experiment.admittance.x0", _num, "a finite number"),
    ("experiment.admittance.xd0", _num, "a finite number"),
    ("experiment.admittance.xd_restart_s", lambda v: _num(v) and v >= 0, "a time >= 0 [s]"),
    ("experiment.admittance.xd_restart", lambda v: v in ("random", "fixed"), "random or fixed"),
    ("experiment.full_stack.reference", lambda v: v in ("integral", "solve"), "integral or solve"),
    ("experiment.full_stack.direction", lambda v: v in ("motion", "scene"), "motion or scene"),
    (
        "experiment.full_stack.exploration",
        lambda v: v in ("force", "reference", "torque"),
        "force, reference or torque",
    ),
    ("experiment.full_stack.xd_restart", lambda v: v in ("fixed", "random"), "fixed or random"),
    (
        "experiment.full_stack.transitions",
        lambda v: v in ("sampled", "averaged"),
        "sampled or averaged",
    ),
]
for _key in ("settle_s", "surface_gap_m", "reference_lowpass_s", "rate_limit_m_s",
             "smoothing_rad_s", "xd_restart_s", "iota_x_min", "exploration_reference_m",
             "exploration_torque_N", "greedy_after_s"):  # fmt: skip
    RULES.append((f"experiment.full_stack.{_key}", lambda v: _num(v) and v >= 0, "a number >= 0"))
for _key in ("length_scale_m", "integral_gain", "force_limit_N"):
    RULES.append((f"experiment.full_stack.{_key}", lambda v: _num(v) and v > 0, "a number > 0"))
for _key in ("depth_m", "max_depth_m", "min_depth_m"):
    RULES.append((f"experiment.full_stack.{_key}", _num, "a finite number [m]"))

# the seven-joint tasks (run.interaction)
for _task in ("press3d", "wipe"):
    _at = f"experiment.{_task}."
    RULES += [
        (_at + "surface", lambda v: v in ("table", "wall"), "table or wall"),
        (_at + "tilt_deg", lambda v: _num(v) and -60 <= v <= 60, "a tilt in [-60, 60] [deg]"),
        (_at + "path", lambda v: v in ("none", "line", "circle"), "none, line or circle"),
        (_at + "networks", lambda v: v in ("per_joint", "shared"), "per_joint or shared"),
        (_at + "reference", lambda v: v in ("integral", "solve"), "integral or solve"),
        (_at + "nn_joints",
         lambda v: len(v) > 0 and all(str(a) in RIGHT_ARM for a in v)
         and len(set(map(str, v))) == len(v), f"a non-empty subset of {list(RIGHT_ARM)}"),
    ]  # fmt: skip
    for _key in ("settle_s", "gap_m", "reference_lowpass_s", "rate_limit_m_s",
                 "smoothing_rad_s", "xd_restart_s", "iota_x_min", "path_speed_m_s",
                 "path_start_s", "path_ramp_s"):  # fmt: skip
        RULES.append((_at + _key, lambda v: _num(v) and v >= 0, "a number >= 0"))
    for _key in ("length_scale_m", "integral_gain", "force_limit_N", "path_size_m",
                 "workspace_m"):  # fmt: skip
        RULES.append((_at + _key, lambda v: _num(v) and v > 0, "a number > 0"))
    for _key in ("depth_m", "max_depth_m", "min_depth_m"):
        RULES.append((_at + _key, _num, "a finite number [m]"))

# experiment=train_rl (run.train_rl; rl.algo and the environment's options are checked there)
for _key in ("total_steps", "history", "episode_samples", "eval_every", "batch_size",
             "rollouts", "learning_epochs", "mini_batches"):  # fmt: skip
    RULES.append((f"rl.{_key}", lambda v: _int(v) and v >= 1, "an integer >= 1"))
for _key in ("action_scale", "reward_scale", "learning_rate"):
    RULES.append((f"rl.{_key}", lambda v: _num(v) and v > 0, "a number > 0"))
RULES += [
    ("rl.learning_starts", lambda v: _int(v) and v >= 0, "an integer >= 0"),
    ("rl.discount", lambda v: _num(v) and 0 <= v <= 1, "a number in [0, 1]"),
    ("rl.eval_seeds", lambda v: len(v) > 0 and all(_int(s) and s >= 0 for s in v),
     "a non-empty list of integers >= 0"),
]  # fmt: skip

# the rate map (run.rate_map)
RULES += [
    ("experiment.rate_map.rates",
     lambda v: len(v) > 0 and all(_num(r) and r > 0 for r in v), "a non-empty list of numbers > 0"),
    ("experiment.rate_map.learners",
     lambda v: len(v) > 0 and all(str(x) in RATE_MAP_LEARNERS for x in v),
     f"a non-empty list of {', '.join(RATE_MAP_LEARNERS)}"),
    ("experiment.rate_map.seeds", lambda v: isinstance(v, int) and v >= 1, "an integer >= 1"),
    ("experiment.rate_map.x0", _num, "a finite number"),
    ("experiment.rate_map.xd0", _num, "a finite number"),
    ("experiment.rate_map.xd_restart_s", lambda v: _num(v) and v >= 0, "a time >= 0 [s]"),
    ("experiment.rate_map.xd_restart", lambda v: v in ("random", "fixed"), "random or fixed"),
]  # fmt: skip

# experiment durations and windows
for _part in ("tracking", "admittance", "full_stack", "rate_map", "press3d", "wipe"):
    RULES.append(
        (f"experiment.{_part}.duration_s", lambda v: _num(v) and v > 0, "a duration > 0 [s]")
    )
    RULES.append(
        (f"experiment.{_part}.eval_start_s", lambda v: _num(v) and v >= 0, "a time >= 0 [s]")
    )

# the benchmark's keys (numbers the numerics cannot serve, e.g. a forgetting factor of 1e-320,
# are refused for every key by config/numbers.py)
RULES += [
    ("experiment.benchmark.episode_s", lambda v: _num(v) and v > 0, "a duration > 0 [s]"),
    ("experiment.benchmark.settle_s", lambda v: _num(v) and v >= 0, "a duration >= 0 [s]"),
    ("experiment.benchmark.steps", lambda v: _int(v) and v >= 1, "an integer >= 1"),
    ("experiment.benchmark.repeats", lambda v: _int(v) and v >= 1, "an integer >= 1"),
    ("experiment.benchmark.full_episode_repeats", lambda v: _int(v) and v >= 0, "an integer >= 0"),
    (
        "experiment.benchmark.task",
        lambda v: v in ("full_stack", "press3d", "wipe"),
        "full_stack, press3d or wipe",
    ),
]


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
            raise invalid(key, value, allowed)
    _check_windows(cfg)
    _check_periods(cfg)
    _check_horizon(cfg)
    _check_sensor(cfg)
    _check_parts(cfg)
    check_numbers(cfg)  # every number, whatever its key: finite, normal, not near overflow
    check_parts(cfg)


def _check_windows(cfg: DictConfig) -> None:
    for part in ("tracking", "admittance", "full_stack", "rate_map", "press3d", "wipe"):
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
    for part in ("admittance", "full_stack", "rate_map", "press3d", "wipe"):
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
    known = ("tracking", "admittance", "full_stack", "benchmark", "rate_map", "press3d", "wipe",
             "train_rl")  # fmt: skip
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
