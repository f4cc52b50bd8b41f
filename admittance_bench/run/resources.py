"""The memory a run preallocates, estimated from its config, against the memory available.

Each part of an experiment preallocates its series (float64, one row per step or sample) for
both stacks it compares (the proposed controller and its baseline): the tracking part one row
per physics step, the admittance, full-stack and surface-task parts one per outer-loop sample. A
run whose series cannot fit is refused before it starts, naming the duration that sizes it,
instead of failing with ``MemoryError`` after the folder is made.
"""

from __future__ import annotations

import math
import os
from typing import Any

from omegaconf import DictConfig

from admittance_bench.errors import ConfigError

STACKS = 2  # every part runs the proposed stack and its baseline
BYTES = 8  # float64
# series per step of each part: tracking's time, q (7), q_d (7), joint error, F, F_hat, nodes,
# plus experiment.tracking.weights_logged and, with a sensor other than ideal, the measured force
# (3); the admittance part's time, x, x_d, force, gain (2), x_r, gain_lqr (2) and its replays
# (greedy_force, oracle_force, greedy_x_r); the full stack's and the surface tasks' ``SERIES``
# plus gain_lqr (2), as their trajectories hold, and the full stack's replays (greedy_force_N,
# oracle_force_N, greedy_x_r: a learner's stack only, so counted for both stacks as a bound)
TRACKING_SERIES = 19
SENSOR_SERIES = 3
ADMITTANCE_SERIES = 12
FULL_STACK_SERIES = 35
FULL_STACK_REPLAYS = 3
SURFACE_TASK_SERIES = 73  # press3d, wipe
PARTS = ("tracking", "admittance", "full_stack", "press3d", "wipe")  # parts that preallocate


def _rows(duration: Any, step: Any) -> float:
    try:
        rows = float(duration) / float(step)
    except (TypeError, ValueError, ZeroDivisionError):
        return 0.0
    return rows if math.isfinite(rows) and rows > 0 else 0.0


def _sensed(sensor: Any) -> bool:
    """Whether the run's sensor changes the force (``ForceSensor.ideal`` is false)."""
    try:
        values = [sensor.get(key, 0) for key in ("noise_std_N", "lowpass_hz", "delay_samples")]
        return any(float(v) != 0.0 for v in values) or any(
            float(b) != 0.0 for b in sensor.get("bias_N", ())
        )
    except (TypeError, ValueError, AttributeError):
        return False


def series_bytes(cfg: DictConfig) -> dict[str, float]:
    """Bytes of the series each part of ``cfg`` preallocates: steps x series x 8 B x 2 stacks."""
    experiment = cfg.get("experiment", {})
    parts = [p for p in PARTS if p in experiment.get("parts", ()) and p in experiment]
    dt = cfg.get("scene", {}).get("timestep_s", 0.0)
    period = cfg.get("env", {}).get("period_s", 0.0)
    out: dict[str, float] = {}
    for part in parts:
        block = experiment[part]
        if part == "tracking":
            logged = block.get("weights_logged", 0)
            logged = logged if isinstance(logged, int) and logged >= 0 else 0
            sensed = _sensed(cfg.get("sensor", {}))
            series = TRACKING_SERIES + logged + (SENSOR_SERIES if sensed else 0)
            rows = _rows(block.duration_s, dt)
        elif part == "admittance":
            rows, series = _rows(block.duration_s, period), ADMITTANCE_SERIES
        elif part == "full_stack":
            rows, series = _rows(block.duration_s, period), FULL_STACK_SERIES + FULL_STACK_REPLAYS
        else:
            rows, series = _rows(block.duration_s, period), SURFACE_TASK_SERIES
        out[part] = rows * series * BYTES * STACKS
    return out


def available_bytes() -> float:
    """Memory available to a new process [B]: ``MemAvailable`` of /proc/meminfo, else sysconf."""
    try:
        with open("/proc/meminfo", encoding="ascii") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return math.inf


def gib(n: float) -> str:
    return f"{n / 2**30:.3g} GiB"


def check_memory(cfg: DictConfig, available: float | None = None) -> None:
    """``ConfigError`` naming the part's duration when the run's series exceed ``available``."""
    need = series_bytes(cfg)
    total = sum(need.values())
    free = available_bytes() if available is None else available
    if total <= free:
        return
    part = max(need, key=lambda p: need[p])
    duration = cfg.experiment[part].duration_s
    fits = float(duration) * free / total
    raise ConfigError(
        f"experiment.{part}.duration_s={duration!r} is invalid: the run preallocates "
        f"{gib(total)} of series (steps x series x 8 B x {STACKS} stacks) and {gib(free)} is "
        f"available; allowed is a duration whose series fit (about {fits:.3g} s or less)"
    )
