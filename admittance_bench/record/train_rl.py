"""The learning curve of ``experiment=train_rl`` as a Rerun recording: one tab.

``record_train_rl(path, block, table, figure)`` writes ``recording.rrd``: on the ``env_steps``
timeline (the environment steps of training, the x axis of every plot), the greedy policy's cost
ratio to the LQR oracle per held-out seed at ``/train_rl/cost_ratio/seed_<s>`` and their mean at
``/train_rl/cost_ratio/mean`` beside the oracle's 1 (``/train_rl/cost_ratio/lqr``), its gain error
against (27) the same way under ``/train_rl/gain_rel_error/``, the Markdown summary at
``/train_rl/table`` and ``learning_curve.png`` (when given) at ``/train_rl/plot``.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from admittance_bench.record.panels import MAX_LINES, PALETTE
from admittance_bench.record.saving import saved_recording

APPLICATION_ID = "admittance_bench"
TIMELINE = "env_steps"
SCORES = {  # score -> (entity, the plot's title with its unit)
    "cost_ratio": ("cost_ratio", "greedy cost ratio to the LQR oracle [1] vs env_steps [steps]"),
    "gain_rel_error_mean": (
        "gain_rel_error", "gain error vs the LQR (27), relative [1] vs env_steps [steps]",
    ),
}  # fmt: skip


def curve_lines(block: dict[str, Any]) -> tuple[np.ndarray, dict[str, dict[str, np.ndarray]]]:
    """(the evaluated steps (E,), {score: {line: value per step (E,)}}): one line per held-out
    seed, their mean, and for the cost ratio the oracle's 1."""
    curve = block["curve"]
    steps = np.array(sorted({int(r["step"]) for r in curve}), dtype=np.int64)
    seeds = sorted({int(r["seed"]) for r in curve})
    lines: dict[str, dict[str, np.ndarray]] = {}
    for score in SCORES:
        by = {(int(r["step"]), int(r["seed"])): float(r[score]) for r in curve}
        per = {f"seed_{s}": np.array([by.get((t, s), np.nan) for t in steps]) for s in seeds}
        lines[score] = {**per, "mean": np.nanmean(np.array(list(per.values())), axis=0)}
        if score == "cost_ratio":
            lines[score]["lqr"] = np.ones(steps.size)
    return steps, lines


def _plots(names: Sequence[str], entity: str, title: str) -> list[rrb.TimeSeriesView]:
    """The lines of one score in views of at most MAX_LINES, each named with its colour."""
    views = []
    for i in range(0, len(names), MAX_LINES):
        part = list(names[i : i + MAX_LINES])
        colours = [PALETTE[(i + k) % len(PALETTE)] for k in range(len(part))]
        entities = [f"/train_rl/{entity}/{n}" for n in part]
        named = ", ".join(f"{n} ({c})" for n, (c, _) in zip(part, colours, strict=True))
        views.append(
            rrb.TimeSeriesView(
                name=f"{title}: {named}",
                origin="/",
                contents=entities,
                overrides={
                    e: rr.SeriesLines(colors=[rgb], names=[n]).visualizer()
                    for e, n, (_, rgb) in zip(entities, part, colours, strict=True)
                },
                plot_legend=rrb.PlotLegend(visible=False),
            )  # fmt: skip
        )
    return views


def train_rl_blueprint(lines: dict[str, dict[str, np.ndarray]]) -> rrb.Blueprint:
    """Per score its views (mean and the oracle first, then the seeds), beside the summary table
    and the learning curve's figure; the time panel on ``env_steps``."""
    rows = []
    for score, (entity, title) in SCORES.items():
        names = list(lines[score])
        first = [n for n in ("mean", "lqr") if n in names]
        rows.append(rrb.Horizontal(*_plots(first + [n for n in names if n not in first],
                                           entity, title)))  # fmt: skip
    side = rrb.Vertical(
        rrb.TextDocumentView(name="summary", origin="/train_rl/table"),
        rrb.Spatial2DView(name="learning curve (learning_curve.png)", origin="/train_rl/plot"),
    )
    panel = rrb.Horizontal(rrb.Vertical(*rows), side, column_shares=[3, 2], name="Learning curve")
    return rrb.Blueprint(
        panel, rrb.TimePanel(timeline=TIMELINE), auto_views=False, auto_layout=False
    )


def record_train_rl(
    path: str | os.PathLike[str], block: dict[str, Any], table: str, figure: Path | None = None
) -> Path:
    """Write the learning curve of the ``train_rl`` block (``run.train_rl``) to ``path``."""
    target = Path(path)
    steps, lines = curve_lines(block)
    with saved_recording(target, train_rl_blueprint(lines), APPLICATION_ID) as rec:
        index = rr.TimeColumn(TIMELINE, sequence=steps)
        for score, by_line in lines.items():
            for name, values in by_line.items():
                entity = f"train_rl/{SCORES[score][0]}/{name}"
                rec.send_columns(
                    entity, indexes=[index], columns=rr.Scalars.columns(scalars=values)
                )
                rec.log(entity, rr.SeriesLines(names=name), static=True)
        rec.log("train_rl/table", rr.TextDocument(table, media_type="text/markdown"), static=True)
        if figure is not None and figure.exists():
            rec.log("train_rl/plot", rr.EncodedImage(path=figure), static=True)
    return target
