"""The paper's claims as checks: each one number of our run against a threshold, with a verdict.

This is the one place where the thresholds live (``admittance_bench/report/README.md`` gives
the reasons). A claim's verdict is ``holds`` when the number meets the threshold, ``does not
hold`` when it does not, and ``not measured`` when the run has no such number (e.g. the paper's
Fig. 13 compares x_r curves, which no metric summarizes).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from admittance_bench.report import paper_values as paper

Blocks = Mapping[str, Mapping[str, Any]]  # controller name -> its metrics block

# "converges" and "follows": within 10 % of the LQR's (our reading; the paper gives no number)
WITHIN = 0.10


@dataclass(frozen=True)
class Claim:
    """One claim of the paper: ``number(blocks)`` against ``threshold`` (``relation`` "<=" or
    "<"), shown as ``quantity``."""

    figure: str
    text: str
    quantity: str
    relation: str
    threshold: float | None  # None: not measured by any metric
    number: Callable[[Blocks], float | None]

    def verdict(self, blocks: Blocks) -> tuple[float | None, str]:
        """(our number, "holds" | "does not hold" | "not measured")."""
        if self.threshold is None:
            return None, "not measured"
        value = self.number(blocks)
        if value is None or not math.isfinite(value):
            return value, "not measured"
        ok = value <= self.threshold if self.relation == "<=" else value < self.threshold
        return value, "holds" if ok else "does not hold"


def _get(blocks: Blocks, controller: str, key: str) -> float | None:
    value = blocks.get(controller, {}).get(key)
    value = getattr(value, "mean", value)  # a report's group mean over seeds (a Summary)
    return float(value) if isinstance(value, int | float) and not isinstance(value, bool) else None


def _ratio(a: float | None, b: float | None) -> float | None:
    return None if a is None or b is None or b == 0 else a / b


def _none(_: Blocks) -> float | None:
    return None


TRACKING_CLAIMS = (
    Claim("Figs. 6–7", "PRBFNN's tracking error stays within 0.016 rad",
          "PRBFNN max abs(q_d − q) [rad]", "<=", 0.016,
          lambda b: _get(b, "prbfnn", "max_abs_error_rad")),
    Claim("Figs. 6–7", "the conventional RBFNN's stays within 0.037 rad",
          "RBFNN max abs(q_d − q) [rad]", "<=", 0.037,
          lambda b: _get(b, "rbfnn", "max_abs_error_rad")),
    Claim("Figs. 6–7", "PRBFNN tracks better than the conventional RBFNN",
          "max error, PRBFNN / RBFNN", "<", 1.0,
          lambda b: _ratio(_get(b, "prbfnn", "max_abs_error_rad"),
                           _get(b, "rbfnn", "max_abs_error_rad"))),
    Claim("Fig. 10", "PRBFNN approximates F better than the conventional RBFNN",
          "abs(mean F − F̂), PRBFNN / RBFNN", "<", 1.0,
          lambda b: _ratio(_abs(_get(b, "prbfnn", "approx_error_mean")),
                           _abs(_get(b, "rbfnn", "approx_error_mean")))),
    Claim("Sec. IV-A, Fig. 12", "PRBFNN prunes its network (163 of 256 nodes left)",
          "PRBFNN nodes, final / initial", "<", 1.0,
          lambda b: _ratio(_get(b, "prbfnn", "nodes_final"), _get(b, "prbfnn", "nodes_initial"))),
)  # fmt: skip


def _abs(value: float | None) -> float | None:
    return None if value is None else abs(value)


ADMITTANCE_CLAIMS = (
    Claim("Fig. 13", paper.ADMITTANCE_CLAIMS["Fig. 13"], "—", "<=", None, _none),
    Claim("Fig. 14", paper.ADMITTANCE_CLAIMS["Fig. 14"], "—", "<=", None, _none),
    Claim("Fig. 15", paper.ADMITTANCE_CLAIMS["Fig. 15"],
          "abs(greedy force RMS / LQR's − 1)", "<=", WITHIN,
          lambda b: _less_one(_ratio(_get(b, "critic", "greedy_force_rms_N"),
                                     _get(b, "lqr", "force_rms_N")))),
    Claim("Fig. 16", paper.ADMITTANCE_CLAIMS["Fig. 16"],
          "abs(‖ι‖ − ‖ι_lqr‖)/‖ι_lqr‖, mean", "<=", WITHIN,
          lambda b: _get(b, "critic", "gain_norm_rel_error_mean")),
)  # fmt: skip


def _less_one(value: float | None) -> float | None:
    return None if value is None else abs(value - 1.0)
