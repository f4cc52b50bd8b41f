"""Where a controller's block goes in ``metrics.json``: keyed by its stack's role, naming it.

Every part runs two stacks, the baseline (``baseline_outer`` / ``baseline_inner``) and the
proposed one (``outer`` / ``inner``). A loop block holds one block per role, each naming its
controller (``admittance.proposed.controller = "critic"``); a task block per role names both
(``task.proposed.outer``, ``task.proposed.inner``). Two stacks on one controller thus keep both
blocks. Layout 1 (no ``metrics_version``) keyed the blocks by controller name, so the second
stack's block replaced the first's when both used one controller.
"""

from __future__ import annotations

from typing import Any

METRICS_VERSION = 2
ROLES = ("baseline", "proposed")
# config key of a controller -> its stack's role
ROLE_OF_KEY = {
    "baseline_outer": "baseline",
    "baseline_inner": "baseline",
    "outer": "proposed",
    "inner": "proposed",
}


def named(controller: str, block: dict[str, Any]) -> dict[str, Any]:
    """A loop's block for one stack: the controller's name first, then its metrics."""
    return {"controller": controller, **block}


def named_stack(outer: str, inner: str, block: dict[str, Any]) -> dict[str, Any]:
    """A task's block for one stack: its outer and inner controllers, then its metrics."""
    return {"outer": outer, "inner": inner, **block}
