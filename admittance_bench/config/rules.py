"""Range rules: (key, predicate, what is allowed), checked by ``validate`` before a run starts."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from typing import Any

Rule = tuple[str, Callable[[Any], bool], str]


def num(v: Any) -> bool:
    """A finite number (not a bool)."""
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def integer(v: Any) -> bool:
    """An int (not a bool)."""
    return isinstance(v, int) and not isinstance(v, bool)


def one_of(key: str, options: Iterable[str]) -> Rule:
    """``key`` is one of ``options``: "a, b or c"."""
    names = tuple(options)
    allowed = names[0] if len(names) == 1 else f"{', '.join(names[:-1])} or {names[-1]}"
    return (key, lambda v: v in names, allowed)


def nonnegative(prefix: str, keys: Iterable[str]) -> list[Rule]:
    return [(prefix + k, lambda v: num(v) and v >= 0, "a number >= 0") for k in keys]


def positive(prefix: str, keys: Iterable[str]) -> list[Rule]:
    return [(prefix + k, lambda v: num(v) and v > 0, "a number > 0") for k in keys]


def finite_m(prefix: str, keys: Iterable[str]) -> list[Rule]:
    return [(prefix + k, num, "a finite number [m]") for k in keys]


def episode(prefix: str) -> list[Rule]:
    """``duration_s`` > 0 and ``eval_start_s`` >= 0 of an experiment part."""
    return [
        (prefix + "duration_s", lambda v: num(v) and v > 0, "a duration > 0 [s]"),
        (prefix + "eval_start_s", lambda v: num(v) and v >= 0, "a time >= 0 [s]"),
    ]
