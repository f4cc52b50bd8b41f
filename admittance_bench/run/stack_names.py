"""The series group of one stack in ``trajectories.npz``: ``<part>/<its controllers>``.

Each stack of a part writes its series under ``<part>/<outer>+<inner>/`` (``tracking`` and
``admittance``: one name). When both stacks of a run use the same controllers (e.g.
``outer=lqr inner=rbfnn`` against the baseline lqr + rbfnn), each group also names its stack's
role (``full_stack/lqr+rbfnn (baseline)`` and ``(proposed)``), so that neither replaces the other.
Runs whose stacks differ keep the plain names, as folders written before read.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from admittance_bench.metrics.layout import ROLE_OF_KEY


def stack_group(part: str, cfg: Any, keys: Sequence[str], other: Sequence[str]) -> str:
    """The group of the stack of config keys ``keys`` (e.g. ("outer", "inner")) of ``cfg``;
    ``other``: the other stack's keys."""
    names = [str(cfg[key].name) for key in keys]
    group = f"{part}/{'+'.join(names)}"
    if names == [str(cfg[key].name) for key in other]:
        group += f" ({ROLE_OF_KEY[keys[0]]})"
    return group
