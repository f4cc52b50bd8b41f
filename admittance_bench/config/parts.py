"""The registry of experiment parts: one ``Part`` record each, read by every layer that lists them.

The runner (``run.app``), the batch planner, the memory estimate, the config checks and the
benchmark read the parts from ``PARTS``; ``experiments()`` reads which parts each experiment
runs from its yaml file (``configs/experiment/*.yaml``, key ``parts``).
"""

from __future__ import annotations

import functools
from collections.abc import Iterable
from dataclasses import dataclass, replace
from typing import Any

from admittance_bench.config.experiment import RATE_MAP_LEARNERS
from admittance_bench.config.rules import (
    Rule,
    episode,
    finite_m,
    integer,
    nonnegative,
    num,
    one_of,
    positive,
)
from admittance_bench.robot import RIGHT_ARM

# the controller keys of a stack in contact: the outer loops, CLIK, the inner loops
_STACK = ("baseline_outer", "outer", "clik", "baseline_inner", "inner")


@dataclass(frozen=True)
class Part:
    """One experiment part.

    ``loop`` (module, function) is imported when the part runs. A part ``over_rows`` takes
    ``(cfgs, progress, nthread)`` and returns one outcome per run (the runs of a batch share one
    physics); the others take ``(cfg, progress)``. ``controllers``: the config keys it builds.
    ``scene``: "free" (``experiment.tracking.scene``), "contact" (``scene.file`` with the contact
    plugin), "task" (``experiment.<part>.scene`` with the plugin) or "" (no MuJoCo model).
    ``env``: it uses the environment model. ``episode``: its block has ``duration_s`` and
    ``eval_start_s``; ``sampled``: at the outer-loop period. ``series``: the float64 series it
    preallocates per row and stack (one row per physics step if ``per_step``, else per outer
    sample; 0: none counted). ``timed``: ``experiment.benchmark.task`` may time its loop.
    ``rules``: the range rules of its keys. ``files`` (module, function): writes the part's own
    files into the run folder, ``(run_dir, block, record) -> str``, returning its Markdown table.
    """

    loop: tuple[str, str]
    over_rows: bool = False
    controllers: tuple[str, ...] = ()
    scene: str = ""
    env: bool = False
    episode: bool = False
    sampled: bool = False
    series: int = 0
    per_step: bool = False
    timed: bool = False
    rules: tuple[Rule, ...] = ()
    files: tuple[str, str] | None = None


def _task_rules(part: str) -> tuple[Rule, ...]:
    """The keys of a seven-joint surface task (``run.interaction``)."""
    at = f"experiment.{part}."
    return (
        one_of(at + "surface", ("table", "wall")),
        (at + "tilt_deg", lambda v: num(v) and -60 <= v <= 60, "a tilt in [-60, 60] [deg]"),
        one_of(at + "path", ("none", "line", "circle")),
        one_of(at + "networks", ("per_joint", "shared")),
        one_of(at + "reference", ("integral", "solve")),
        (at + "nn_joints",
         lambda v: len(v) > 0 and all(str(a) in RIGHT_ARM for a in v)
         and len(set(map(str, v))) == len(v), f"a non-empty subset of {list(RIGHT_ARM)}"),
        *nonnegative(at, ("settle_s", "gap_m", "reference_lowpass_s", "rate_limit_m_s",
                          "smoothing_rad_s", "xd_restart_s", "iota_x_min", "path_speed_m_s",
                          "path_start_s", "path_ramp_s")),
        *positive(at, ("length_scale_m", "integral_gain", "force_limit_N", "path_size_m",
                       "workspace_m")),
        *finite_m(at, ("depth_m", "max_depth_m", "min_depth_m")),
        *episode(at),
    )  # fmt: skip


def _task(part: str) -> Part:
    return Part(
        loop=("admittance_bench.run.interaction", part), over_rows=True, controllers=_STACK,
        scene="task", env=True, episode=True, sampled=True, series=73, timed=True,
        rules=_task_rules(part),
    )  # fmt: skip


_FS = "experiment.full_stack."
_RM = "experiment.rate_map."
_BM = "experiment.benchmark."

# In the order the parts of an experiment run. Series per row: tracking's time, q (7), q_d (7),
# joint error, F, F_hat, nodes (19; plus experiment.tracking.weights_logged and, with a sensor
# other than ideal, the measured force: 3, counted by ``run.resources``); the admittance part's
# time, x, x_d, force, gain (2), x_r, gain_lqr (2) and its replays (greedy_force, oracle_force,
# greedy_x_r); the full stack's ``SERIES`` plus gain_lqr (2) and its replays (greedy_force_N,
# oracle_force_N, greedy_x_r: a learner's stack only, counted for both stacks as a bound); the
# surface tasks' ``SERIES`` plus gain_lqr (2).
PARTS: dict[str, Part] = {
    "tracking": Part(
        loop=("admittance_bench.run.tracking", "tracking"), over_rows=True,
        controllers=("baseline_inner", "inner"), scene="free", episode=True, series=19,
        per_step=True,
        rules=(
            ("experiment.tracking.amplitude_rad", num, "a finite amplitude [rad]"),
            ("experiment.tracking.time_scale_s", lambda v: num(v) and v > 0,
             "a time scale > 0 [s]"),
            ("experiment.tracking.weights_logged", lambda v: integer(v) and v >= 0,
             "an integer >= 0"),
            *episode("experiment.tracking."),
        ),
    ),
    "admittance": Part(
        loop=("admittance_bench.run.admittance", "run_admittance"),
        controllers=("baseline_outer", "outer"), env=True, episode=True, sampled=True,
        series=12,
        rules=(
            ("experiment.admittance.x0", num, "a finite number"),
            ("experiment.admittance.xd0", num, "a finite number"),
            ("experiment.admittance.xd_restart_s", lambda v: num(v) and v >= 0,
             "a time >= 0 [s]"),
            one_of("experiment.admittance.xd_restart", ("random", "fixed")),
            *episode("experiment.admittance."),
        ),
    ),
    "full_stack": Part(
        loop=("admittance_bench.run.full_stack", "full_stack"), over_rows=True,
        controllers=_STACK, scene="contact", env=True, episode=True, sampled=True,
        series=35 + 3, timed=True,
        rules=(
            one_of(_FS + "reference", ("integral", "solve")),
            one_of(_FS + "direction", ("motion", "scene")),
            one_of(_FS + "exploration", ("force", "reference", "torque")),
            one_of(_FS + "xd_restart", ("fixed", "random")),
            one_of(_FS + "transitions", ("sampled", "averaged")),
            *nonnegative(_FS, ("settle_s", "surface_gap_m", "reference_lowpass_s",
                               "rate_limit_m_s", "smoothing_rad_s", "xd_restart_s",
                               "iota_x_min", "exploration_reference_m", "exploration_torque_N",
                               "greedy_after_s")),
            *positive(_FS, ("length_scale_m", "integral_gain", "force_limit_N")),
            *finite_m(_FS, ("depth_m", "max_depth_m", "min_depth_m")),
            *episode(_FS),
        ),
    ),
    "benchmark": Part(
        loop=("admittance_bench.run.benchmark", "run_benchmark"),
        files=("admittance_bench.run.benchmark", "write_benchmark"),
        controllers=("outer", "clik", "inner"), scene="contact", env=True,
        rules=(
            (_BM + "episode_s", lambda v: num(v) and v > 0, "a duration > 0 [s]"),
            (_BM + "settle_s", lambda v: num(v) and v >= 0, "a duration >= 0 [s]"),
            (_BM + "steps", lambda v: integer(v) and v >= 1, "an integer >= 1"),
            (_BM + "repeats", lambda v: integer(v) and v >= 1, "an integer >= 1"),
            (_BM + "full_episode_repeats", lambda v: integer(v) and v >= 0, "an integer >= 0"),
            (_BM + "batch_sizes", lambda v: len(v) > 0 and all(integer(b) and b >= 1 for b in v),
             "a non-empty list of integers >= 1"),
        ),
    ),
    "rate_map": Part(
        loop=("admittance_bench.run.rate_map", "run_rate_map"),  # it builds its own learners
        files=("admittance_bench.run.rate_map", "write_rate_map"),
        env=True, episode=True, sampled=True,
        rules=(
            (_RM + "rates", lambda v: len(v) > 0 and all(num(r) and r > 0 for r in v),
             "a non-empty list of numbers > 0"),
            (_RM + "learners",
             lambda v: len(v) > 0 and all(str(x) in RATE_MAP_LEARNERS for x in v),
             f"a non-empty list of {', '.join(RATE_MAP_LEARNERS)}"),
            (_RM + "seeds", lambda v: isinstance(v, int) and v >= 1, "an integer >= 1"),
            (_RM + "x0", num, "a finite number"),
            (_RM + "xd0", num, "a finite number"),
            (_RM + "xd_restart_s", lambda v: num(v) and v >= 0, "a time >= 0 [s]"),
            one_of(_RM + "xd_restart", ("random", "fixed")),
            *episode(_RM),
        ),
    ),
    "press3d": _task("press3d"),
    "wipe": _task("wipe"),
    "train_rl": Part(
        loop=("admittance_bench.run.train_rl", "run_train_rl"),  # it builds its own agent
        files=("admittance_bench.run.train_rl", "write_train_rl"),
        env=True,
        rules=(  # rl.algo and the environment's options are checked by rl.skrl_agents
            *[(f"rl.{k}", lambda v: integer(v) and v >= 1, "an integer >= 1")
              for k in ("total_steps", "history", "episode_samples", "eval_every",
                        "batch_size", "rollouts", "learning_epochs", "mini_batches")],
            *positive("rl.", ("action_scale", "reward_scale", "learning_rate")),
            ("rl.learning_starts", lambda v: integer(v) and v >= 0, "an integer >= 0"),
            ("rl.discount", lambda v: num(v) and 0 <= v <= 1, "a number in [0, 1]"),
            ("rl.eval_seeds", lambda v: len(v) > 0 and all(integer(s) and s >= 0 for s in v),
             "a non-empty list of integers >= 0"),
        ),
    ),
}  # fmt: skip

TIMED = tuple(name for name, part in PARTS.items() if part.timed)  # experiment.benchmark.task
# the parts that run the whole stack of Fig. 1 in contact (outer loop, CLIK, inner loop)
CONTACT_STACKS = tuple(name for name, part in PARTS.items() if part.controllers == _STACK)
PARTS["benchmark"] = replace(
    PARTS["benchmark"], rules=(*PARTS["benchmark"].rules, one_of(_BM + "task", TIMED))
)


def parts_of(names: Iterable[Any]) -> list[str]:
    """The registered parts among ``names`` (an experiment's ``parts``), in running order."""
    chosen = {str(n) for n in names}
    return [name for name in PARTS if name in chosen]


@functools.lru_cache(maxsize=1)
def experiments() -> dict[str, tuple[str, ...]]:
    """Experiment name -> its parts, as its yaml file in ``configs/experiment/`` lists them."""
    from omegaconf import DictConfig, OmegaConf

    from admittance_bench.assets import config_dir

    out: dict[str, tuple[str, ...]] = {}
    for path in sorted((config_dir() / "experiment").glob("*.yaml")):
        node = OmegaConf.load(path)
        assert isinstance(node, DictConfig)
        block = node.get("experiment", node)
        out[str(block.name)] = tuple(str(p) for p in block.parts)
    return out
