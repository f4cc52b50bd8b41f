"""The learning curve and the summary table of ``experiment=train_rl``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np


def cost_ratio_axes(ax: Any, title: str) -> None:
    """A learning curve's axes: the LQR oracle's line at 1, log cost ratio against steps."""
    ax.axhline(1.0, color="k", ls="--", lw=0.8, label="LQR oracle (27)")
    ax.set_yscale("log")
    ax.set_xlabel("environment steps")
    ax.set_ylabel("greedy cost (57) / LQR oracle's [-]")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)


def curve_plot(block: dict[str, Any], path: Path) -> None:
    """Env steps against the greedy cost ratio to LQR (mean and each held-out seed)."""
    from admittance_bench.report._plotting import plt

    steps = sorted({int(r["step"]) for r in block["curve"]})
    by_seed: dict[int, list[float]] = {}
    for r in block["curve"]:
        by_seed.setdefault(int(r["seed"]), []).append(float(r["cost_ratio"]))
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    for seed, ratios in by_seed.items():
        ax.plot(steps, ratios, color="0.7", lw=0.8, label=f"seed {seed}")
    mean = np.mean(np.array(list(by_seed.values())), axis=0)
    ax.plot(steps, mean, marker="o", color="C0", label="mean")
    cost_ratio_axes(ax, f"{block['algo']}, observe={block['observe']} (held-out seeds)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def train_rl_table(block: dict[str, Any]) -> str:
    """Markdown summary of a ``train_rl`` block."""
    wall = block["train_time_s"]
    return (
        f"## train_rl: {block['algo']}, observe={block['observe']}, "
        f"{block['samples_used']} env steps\n\n"
        "| greedy cost ratio to LQR | gain error vs (27) [%] | samples | training time [s] |\n"
        "|---|---|---|---|\n"
        f"| {block['cost_ratio']:.4f} ± {block['cost_ratio_std']:.4f} | "
        f"{100 * block['gain_rel_error_mean']:.3g} | {block['samples_used']} | "
        f"{'-' if wall is None else f'{wall:.0f}'} |\n"
    )
