"""The table and the figure of ``experiment=rate_map``: learners' errors by rate of variation."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from admittance_bench.control.outer.critic_bank import NOMINAL_RATE


def rate_map_table(block: dict[str, Any]) -> str:
    """Markdown: one table per score, learners by rate, mean ± std over seeds."""
    summary = block["summary"]
    rates = sorted({float(r) for by in summary.values() for r in by}, reverse=True)
    n_seeds = len({r["seed"] for r in block["rows"]})
    lines = [f"## Error versus rate of variation (eq. (76), model level, {n_seeds} seeds)", ""]
    head = " | ".join(f"{r:g} ({r * NOMINAL_RATE:g} rad/sample)" for r in rates)
    scores = dict.fromkeys(s for by in summary.values() for sc in by.values() for s in sc)
    for score in scores:
        pct = score != "cost_ratio"
        lines += [f"### {score}" + (" [%]" if pct else ""), "", f"| learner | {head} |"]
        lines.append("|---" * (len(rates) + 1) + "|")
        for learner, by_rate in summary.items():
            cells = []
            for r in rates:
                m, s = by_rate.get(repr(r), {}).get(score, [float("nan")] * 2)
                k = 100.0 if pct else 1.0
                cells.append(f"{k * m:.3g} ± {k * s:.2g}" if pct else f"{m:.4f} ± {s:.4f}")
            lines.append(f"| {learner} | " + " | ".join(cells) + " |")
        lines.append("")
    if any(block["diverged"].values()):
        lines.append(f"diverged rows (left out): {block['diverged']}")
    return "\n".join(lines) + "\n"


def rate_map_plot(block: dict[str, Any], path: Path) -> None:
    """Log-log: gain_rel_error_mean (mean ± std over seeds) against the rate [rad/sample]."""
    from matplotlib.ticker import NullFormatter

    from admittance_bench.report._plotting import plt

    fig, ax = plt.subplots(figsize=(6.0, 4.2))
    for learner, by_rate in block["summary"].items():
        rates = sorted(by_rate, key=float)
        r = np.array([float(x) * NOMINAL_RATE for x in rates])
        m = np.array([by_rate[x]["gain_rel_error_mean"][0] for x in rates])
        s = np.array([by_rate[x]["gain_rel_error_mean"][1] for x in rates])
        ax.errorbar(r, m, yerr=s, marker="o", capsize=3, label=learner)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("rate of variation of eq. (76) [rad/sample]")
    ax.set_ylabel("mean relative gain error vs recursion (27) [-]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
