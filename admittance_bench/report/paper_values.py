"""The paper's reported numbers, with the figure each comes from: what our runs are compared to.

Only Sec. IV-A (the tracking comparison, Figs. 6-12) gives numbers, read from the text around
Figs. 7 and 10 and Sec. IV-A's node bookkeeping. Sec. IV-B (Figs. 13-16) shows curves only: its
claims are qualitative and listed in ``ADMITTANCE_CLAIMS``.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PaperValue:
    """A number the paper reports: ``relation`` is how the text qualifies it.

    ``"<="``: "within" (a bound); ``">"``: "more than"; ``"~"``: "about"; ``"="``: exact.
    """

    value: float
    relation: str
    source: str
    unit: str = ""

    def text(self) -> str:
        """The value as the paper states it, e.g. ``"≈ -0.5"`` or ``"≤ 0.037 rad"``."""
        sign = {"<=": "≤ ", ">": "> ", "~": "≈ ", "=": ""}[self.relation]
        number = f"{self.value:g}".replace("-", "−")
        return f"{sign}{number}{' ' + self.unit if self.unit else ''}"


# Sec. IV-A, per inner controller: "rbfnn" is the conventional RBFNN of [55]-[57], "prbfnn" ours.
TRACKING: dict[str, dict[str, PaperValue]] = {
    "rbfnn": {
        "max_abs_error_rad": PaperValue(0.037, "<=", "Figs. 6-7", "rad"),
        "approx_error_mean": PaperValue(1.7, ">", "Fig. 10"),
        "approx_error_at_max_abs": PaperValue(3.8, "~", "Fig. 10, around 14.8 s"),
        "nodes_initial": PaperValue(256, "=", "Sec. IV-A"),
        "nodes_added": PaperValue(0, "=", "Sec. IV-A (no learning framework)"),
        "nodes_pruned": PaperValue(0, "=", "Sec. IV-A (no learning framework)"),
        "nodes_final": PaperValue(256, "=", "Sec. IV-A"),
    },
    "prbfnn": {
        "max_abs_error_rad": PaperValue(0.016, "<=", "Figs. 6-7", "rad"),
        "approx_error_mean": PaperValue(-0.5, "~", "Fig. 10"),
        "approx_error_at_max_abs": PaperValue(-0.8, "~", "Fig. 10, around 14.8 s"),
        "nodes_initial": PaperValue(256, "=", "Sec. IV-A"),
        "nodes_added": PaperValue(30, "=", "Sec. IV-A, Fig. 12"),
        "nodes_pruned": PaperValue(123, "=", "Sec. IV-A, pi = 0.1 in (75)"),
        "nodes_final": PaperValue(163, "=", "Sec. IV-A"),
    },
}

# The time of the largest approximation error in Fig. 10 [s], for both controllers.
APPROX_ERROR_PEAK_TIME_S = PaperValue(14.8, "~", "Fig. 10", "s")

NOT_REPORTED = "not reported"

# Sec. IV-B, S = R = 1 (Figs. 13-16): the paper's qualitative claims, by figure.
ADMITTANCE_CLAIMS: dict[str, str] = {
    "Fig. 13": "the critic's x_r (Cartesian) tracks the LQR's",
    "Fig. 14": "the same in joint space (q_r from CLIK)",
    "Fig. 15": "the interaction force decreases to a neighbourhood of zero; the critic's follows "
    "the LQR's",
    "Fig. 16": "the norm of the critic's gain converges to the LQR gain's norm under the "
    "time-varying environment (76)",
}
