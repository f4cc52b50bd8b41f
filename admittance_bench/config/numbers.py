"""Every number of a config within what float64 arithmetic can serve, whatever its key.

A range rule (``validate.RULES``) says what a key means; this says what any number must be for
the arithmetic on it to mean anything: finite, and 0 or of magnitude in [1e-12, 1e12]. The keys
are SI values of one robot arm's benchmark (a 1 ms step, 20 rad/s, a 1e8 covariance bound): twelve
decades either side of 1 hold every meaningful one, and keep the products of a few of them
(gains times errors times steps) normal floats, far from overflow and underflow.
``outer.forgetting=1e-320`` is in 0 < beta <= 1 but subnormal (1 / beta overflows);
``clik.gain=1e300`` overflows within a step. Integers must fit int64 (numpy's counters and
seeds). Lists are checked element by element; ``hydra`` is not the runs' config.
"""

from __future__ import annotations

import math
from typing import Any

from omegaconf import DictConfig, OmegaConf

from admittance_bench.errors import ConfigError

TINY, HUGE = 1e-12, 1e12  # [SI]: the nonzero magnitudes a key may have
INT64 = 2**63
ALLOWED_FLOAT = f"a finite number, 0 or of magnitude in [{TINY:g}, {HUGE:g}]"
ALLOWED_INT = "an integer of magnitude < 2**63"


def _bad(value: Any) -> str | None:
    if isinstance(value, bool):
        return None
    if isinstance(value, int):
        return None if abs(value) < INT64 else ALLOWED_INT
    if isinstance(value, float):
        if not math.isfinite(value):
            return ALLOWED_FLOAT
        return None if value == 0 or TINY <= abs(value) <= HUGE else ALLOWED_FLOAT
    return None


def check_numbers(cfg: DictConfig, under_hydra: bool = False) -> None:
    """``ConfigError`` naming the first number outside what the arithmetic can serve (in the
    runs' config; only in ``hydra`` with ``under_hydra``: the launcher's values)."""
    try:
        tree = OmegaConf.to_container(cfg, resolve=True, throw_on_missing=False)
    except Exception:
        return  # a broken interpolation: composing and the range checks report it
    assert isinstance(tree, dict)
    stack: list[tuple[str, Any]] = [
        (str(k), v) for k, v in tree.items() if (k == "hydra") == under_hydra
    ]
    while stack:
        name, value = stack.pop(0)
        if isinstance(value, dict):
            stack[:0] = [(f"{name}.{k}", v) for k, v in value.items()]
        elif isinstance(value, list):
            if any(isinstance(v, dict | list) for v in value):
                stack[:0] = [(f"{name}[{i}]", v) for i, v in enumerate(value)]
            else:
                reasons = [r for r in map(_bad, value) if r is not None]
                if reasons:
                    allowed = f"a list of {reasons[0]}"
                    raise ConfigError(f"{name}={value!r} is invalid: allowed is {allowed}")
        else:
            reason = _bad(value)
            if reason is not None:
                raise ConfigError(f"{name}={value!r} is invalid: allowed is {reason}")
