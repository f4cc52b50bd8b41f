"""Trajectories to numbers: the ``metrics.json`` values (README: the schema), as pure functions.

``tracking`` holds the inner-loop metrics (Sec. IV-A), ``admittance`` the outer-loop ones
(Sec. IV-B). Arrays in, numbers out; nothing here touches the simulator or the file system.
"""

from admittance_bench.metrics._checks import MetricsInputError
from admittance_bench.metrics.admittance import (
    admittance_block,
    force_metrics,
    gain_errors,
    quadratic_cost,
)
from admittance_bench.metrics.tracking import (
    approximation_error,
    joint_error_metrics,
    node_counts,
    tracking_block,
    tracking_error,
)

__all__ = [
    "MetricsInputError",
    "admittance_block",
    "approximation_error",
    "force_metrics",
    "gain_errors",
    "joint_error_metrics",
    "node_counts",
    "quadratic_cost",
    "tracking_block",
    "tracking_error",
]
