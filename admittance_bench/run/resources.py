"""The memory a run preallocates, estimated from its config, against the memory available.

Each part preallocates its series (float64, ``config.parts.Part.series`` per row, one row per
physics step or outer-loop sample) for both stacks it compares. A run whose series cannot fit
is refused before it starts, naming the duration that sizes it.
"""

from __future__ import annotations

import math
import os
from typing import Any

from omegaconf import DictConfig

from admittance_bench.config.parts import PARTS
from admittance_bench.errors import ConfigError

STACKS = 2  # every part runs the proposed stack and its baseline
BYTES = 8  # float64
SENSOR_SERIES = 3  # the measured force a part logged per step adds with a non-ideal sensor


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
    chosen = experiment.get("parts", ())
    parts = [p for p, rec in PARTS.items() if rec.series and p in chosen and p in experiment]
    dt = cfg.get("scene", {}).get("timestep_s", 0.0)
    period = cfg.get("env", {}).get("period_s", 0.0)
    out: dict[str, float] = {}
    for part in parts:
        block, series = experiment[part], PARTS[part].series
        if PARTS[part].per_step:  # the weights it logs and the measured force, per step
            logged = block.get("weights_logged", 0)
            series += logged if isinstance(logged, int) and logged >= 0 else 0
            series += SENSOR_SERIES if _sensed(cfg.get("sensor", {})) else 0
        rows = _rows(block.duration_s, dt if PARTS[part].per_step else period)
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
