"""The paper's two comparison tables for one run, ours beside the paper's reported numbers.

``comparison_tables(metrics)`` is what ``admittance-bench`` prints and writes as ``table.md``. The
report calls it with group means ± std (values given as :class:`Summary`) instead of one run's.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from admittance_bench.report import paper_values as paper
from admittance_bench.report.aggregate import Summary
from admittance_bench.report.runs import controller_view

# (metrics key, row title, where the paper shows it)
_TRACKING_ROWS = [
    ("max_abs_error_rad", "tracking error bound, max abs(q_d − q) [rad]", "Figs. 6–7"),
    ("rms_error_rad", "tracking error, RMS [rad]", "—"),
    ("approx_error_mean", "approximation error F − F̂, mean [N m]", "Fig. 10"),
    ("approx_error_at_max_abs", "approximation error, largest (signed) [N m]", "Fig. 10"),
    ("approx_error_time_at_max_abs_s", "time of the largest approximation error [s]", "Fig. 10"),
    ("nodes_final", "NN nodes, final", "Sec. IV-A"),
    ("nodes_pruned", "NN nodes pruned", "Sec. IV-A"),
    ("nodes_added", "NN nodes added", "Sec. IV-A, Fig. 12"),
    ("controller_us_per_step", "controller time per step [µs]", "—"),
]
_ADMITTANCE_ROWS = [
    ("gain_rel_error_mean", "gain error ‖ι − ι_lqr‖/‖ι_lqr‖, mean", "Fig. 16"),
    ("gain_rel_error_final", "gain error ‖ι − ι_lqr‖/‖ι_lqr‖, final", "Fig. 16"),
    ("gain_norm_rel_error_mean", "gain norm error abs(‖ι‖ − ‖ι_lqr‖)/‖ι_lqr‖, mean", "Fig. 16"),
    ("gain_final", "gain ι, final", "Fig. 16"),
    ("force_rms_N", "force, RMS [N]", "Fig. 15"),
    ("force_peak_abs_N", "force, peak abs [N]", "Fig. 15"),
    ("force_final_abs_N", "force, final abs [N]", "Fig. 15"),
    ("cost", "cost (57), Σ χᵀS̄χ + fᵀRf", "—"),
]
_TRACKING_ORDER = ["rbfnn", "prbfnn"]
_ADMITTANCE_ORDER = ["critic", "lqr"]
_NAMES = {"rbfnn": "RBFNN", "prbfnn": "PRBFNN", "critic": "critic", "lqr": "LQR"}
# a heading names the controllers its table compares, the proposed one first
_TITLE_NAMES = {
    "prbfnn": "PRBFNN",
    "rbfnn": "conventional RBFNN",
    "critic": "critic learning",
    "lqr": "LQR",
}


def _versus(block: Mapping[str, Any], baseline: str) -> str:
    """``A vs B``: the controllers of a block, the baseline last (``critic learning vs LQR``)."""
    names = [c for c in block if c != baseline] + [c for c in block if c == baseline]
    return " vs ".join(_TITLE_NAMES.get(c, c) for c in names)


def format_value(value: Any) -> str:
    """A number to 4 significant digits; a Summary as ``mean ± std``; a list as ``[a, b]``."""
    if value is None:
        return "n/a"
    if isinstance(value, Summary):
        if math.isnan(value.std):
            return format_value(value.mean)
        if value.same_every_seed:
            return f"{format_value(value.mean)} (same for every seed)"
        return f"{format_value(value.mean)} ± {value.std:.2g}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    if isinstance(value, bool) or not isinstance(value, int | float):
        return str(value)
    if isinstance(value, int):
        return str(value)
    return f"{value:.4g}"


def _ordered(names: list[str], preferred: list[str]) -> list[str]:
    return [n for n in preferred if n in names] + [n for n in names if n not in preferred]


def _row(cells: list[str]) -> str:
    return "| " + " | ".join(cells) + " |"


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    return [_row(header), _row(["---"] * len(header)), *(_row(r) for r in rows)]


def _tracking_table(block: Mapping[str, Mapping[str, Any]]) -> list[str]:
    controllers = _ordered(list(block), _TRACKING_ORDER)
    header = ["quantity", "paper figure"]
    for c in controllers:
        name = _NAMES.get(c, c)
        header += [f"{name} (paper)", f"{name} (ours)"] if c in paper.TRACKING else [f"{c} (ours)"]
    rows = []
    for key, title, where in _TRACKING_ROWS:
        cells = [title, where]
        for c in controllers:
            if c in paper.TRACKING:
                reported = paper.TRACKING[c].get(key)
                if key == "approx_error_time_at_max_abs_s":
                    reported = paper.APPROX_ERROR_PEAK_TIME_S
                cells.append(reported.text() if reported else paper.NOT_REPORTED)
            cells.append(format_value(block[c].get(key)))
        rows.append(cells)
    return _table(header, rows)


def _admittance_table(block: Mapping[str, Mapping[str, Any]]) -> list[str]:
    controllers = _ordered(list(block), _ADMITTANCE_ORDER)
    header = [
        "quantity",
        "paper figure",
        "paper",
        *(f"{_NAMES.get(c, c)} (ours)" for c in controllers),
    ]
    rows = []
    for key, title, where in _ADMITTANCE_ROWS:
        cells = [title, where, paper.NOT_REPORTED]
        for c in controllers:
            value = block[c].get(key)
            cells.append(
                "— (reference)"
                if value is None and c == "lqr" and "gain" in key
                else format_value(value)
            )
        rows.append(cells)
    return _table(header, rows)


def comparison_tables(
    metrics: Mapping[str, Any], heading_level: int = 3, run_label: str = ""
) -> str:
    """Markdown: the Sec. IV-A and Sec. IV-B comparisons of one run beside the paper's numbers.

    Args:
        metrics: a ``metrics.json`` dict (schema in the README); values may also be :class:`Summary`
            (mean ± std over seeds). Blocks that are absent are skipped.
        heading_level: Markdown level of the two section headings (3: ``###``).
        run_label: what tells this run apart from the others of its sweep (``env=slow``), put
            in the status line after the experiment.

    Returns:
        Markdown text: a status line, then one table per present block (``tracking``,
        ``admittance``), each followed by the paper's claim for the figures concerned.
    """
    label = f"  {run_label}" if run_label else ""
    metrics = controller_view(metrics)
    lines = [
        f"experiment={metrics.get('experiment', '?')}{label}  seed={metrics.get('seed', '?')}  "
        f"status={metrics.get('status', '?')}"
    ]
    if metrics.get("status", "ok") != "ok" and metrics.get("reason"):
        lines[0] += f"  reason: {metrics['reason']}"
    hashes = "#" * heading_level
    tracking = metrics.get("tracking")
    if isinstance(tracking, Mapping) and tracking:
        start = next(iter(tracking.values())).get("eval_start_s")
        lines += [
            "",
            f"{hashes} Sec. IV-A: inner loop, {_versus(tracking, 'rbfnn')} "
            "(joint s1 tracks q_d = sin(t/10))",
            "",
        ]
        lines += _tracking_table(tracking)
        lines += [
            "",
            f"Errors over the evaluation window [{format_value(start)} s, end]; "
            "the paper does not state its window.",
        ]
    admittance = metrics.get("admittance")
    if isinstance(admittance, Mapping) and admittance:
        title = f"Sec. IV-B: outer loop, {_versus(admittance, 'lqr')}"
        lines += ["", f"{hashes} {title}", ""]
        lines += _admittance_table(admittance)
        lines += ["", "The paper gives no numbers for Sec. IV-B, only these claims (S = R = 1):"]
        lines += [f"- {fig}: {claim}" for fig, claim in paper.ADMITTANCE_CLAIMS.items()]
    if len(lines) == 1:
        lines += ["", "(no tracking or admittance block in these metrics)"]
    return "\n".join(lines) + "\n"
