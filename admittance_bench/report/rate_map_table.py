"""The table and the figure of ``experiment=rate_map``: learners' errors by rate of variation."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from admittance_bench.config.experiment import DEEP_RL_LEARNERS as DEEP_RL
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
    lines += ["### samples_used (what each learner learned from)", "", f"| learner | {head} |"]
    lines.append("|---" * (len(rates) + 1) + "|")
    for learner in summary:
        used = {float(r["rate"]): r.get("samples_used", "") for r in block["rows"]
                if r["learner"] == learner}  # fmt: skip
        lines.append(f"| {learner} | " + " | ".join(str(used.get(r, "")) for r in rates) + " |")
    lines.append("")
    if any(block["diverged"].values()):
        lines.append(f"diverged rows (left out): {block['diverged']}")
    return "\n".join(lines) + "\n"


def rate_map_plot(block: dict[str, Any], path: Path) -> None:
    """Log-log: gain_rel_error_mean (mean ± std over seeds) against the rate [rad/sample]; with
    a deep RL learner (or learners that used different numbers of samples), a second panel: the
    greedy cost ratio against the samples used, one point per (learner, rate)."""
    from matplotlib.ticker import NullFormatter

    from admittance_bench.report._plotting import plt

    used: dict[str, dict[float, int]] = {}
    for row in block["rows"]:
        if row.get("samples_used"):
            used.setdefault(row["learner"], {})[float(row["rate"])] = int(row["samples_used"])
    counts = {n for by in used.values() for n in by.values()}
    two = len(counts) > 1 or any(learner in DEEP_RL for learner in used)
    fig, axes = plt.subplots(1, 2 if two else 1, figsize=(11.0 if two else 6.0, 4.2))
    ax = axes[0] if two else axes
    for i, (learner, by_rate) in enumerate(block["summary"].items()):
        rates = sorted(by_rate, key=float)
        r = np.array([float(x) * NOMINAL_RATE for x in rates])
        m = np.array([by_rate[x]["gain_rel_error_mean"][0] for x in rates])
        s = np.array([by_rate[x]["gain_rel_error_mean"][1] for x in rates])
        ax.errorbar(r, m, yerr=s, marker="o", capsize=3, label=learner, color=f"C{i}")
        if two and learner in used:
            n = [used[learner].get(float(x), 0) for x in rates]
            c = [by_rate[x]["cost_ratio"][0] for x in rates]
            axes[1].plot(n, c, "o", color=f"C{i}", label=learner)
            for n_i, c_i, x in zip(n, c, rates, strict=True):
                axes[1].annotate(f"{float(x):g}", (n_i, c_i), fontsize=7,
                                 xytext=(3, 3), textcoords="offset points")  # fmt: skip
    if two:
        axes[1].set_xscale("log")
        axes[1].set_yscale("log")
        axes[1].set_xlabel("samples used [-] (one episode online; deep RL: many, with resets)")
        axes[1].set_ylabel("greedy cost (57) / LQR oracle's [-] (labels: env.rate)")
        axes[1].grid(True, which="both", alpha=0.3)
        axes[1].legend(fontsize=8)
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
