"""Ranges of controller parameters, declared once by the controller that owns them.

A controller class lists its ranges in ``RANGES`` (parameter -> ``Range``); its
``check_parameters`` (which its constructor calls) checks its arguments with them, and
``config.validate`` applies the same ranges to the controllers of a config the experiment does not
build, before anything runs.
"""

from __future__ import annotations

import inspect
import math
import numbers
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from admittance_bench.errors import invalid


def real(v: Any) -> bool:
    """A finite real number (not a bool)."""
    return isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v)


def whole(v: Any) -> bool:
    """An integer (not a bool)."""
    return isinstance(v, numbers.Integral) and not isinstance(v, bool)


@dataclass(frozen=True)
class Range:
    """What a parameter may be: ``ok(value)``, and ``allowed`` in words for the error."""

    ok: Callable[[Any], bool]
    allowed: str

    def check(self, key: str, value: Any) -> Any:
        """``value`` if it is in range, else a ``ConfigError`` naming ``key``."""
        if not self.ok(value):
            raise invalid(key, value, self.allowed)
        return value


FORGETTING = Range(lambda v: real(v) and 0 < v <= 1, "0 < beta <= 1")


def arguments(cls: type, params: dict[str, Any]) -> dict[str, Any]:
    """The constructor arguments of ``cls`` given by keyword in ``params``, with its defaults for
    the others (the ``TypeError`` of a call for a parameter it does not take): what a class's
    ``check_parameters`` reads, so each default is the constructor's own."""
    bound = inspect.signature(cls).bind(**params)
    bound.apply_defaults()
    return dict(bound.arguments)
