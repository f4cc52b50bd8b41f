"""The error-versus-rate map (``experiment=rate_map``) as a Rerun recording: one tab.

``record_rate_map(path, block)`` writes ``recording.rrd``: per learner and score the mean over
seeds as a plot line at ``/rate_map/<score>/<learner>`` on the ``rate_index`` timeline (0 = the
fastest rate of the map, then slower; which rate each index is, and the rates themselves
[rad/sample], head the table beside it), a panel per score and family of learners (at most
four lines each), the Markdown table at ``/rate_map/table`` and the log-log figure
``rate_map.png`` (when given) at ``/rate_map/plot``.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from admittance_bench.record.panels import MAX_LINES, PALETTE, Line, Panel
from admittance_bench.record.saving import saved_recording

APPLICATION_ID = "admittance_bench"
SCORES = ("gain_rel_error_mean", "gain_rel_error_dare_mean", "cost_ratio")
WHAT = {
    "gain_rel_error_mean": "gain error vs the LQR",
    "gain_rel_error_dare_mean": "gain error vs the DARE",
    "cost_ratio": "cost ratio",
}


def _families(learners: Sequence[str]) -> list[list[str]]:
    """The learners in panels of at most MAX_LINES: the critics, then the others."""
    critics = [name for name in learners if name.startswith("critic")]
    others = [name for name in learners if not name.startswith("critic")]
    return [f[i : i + MAX_LINES] for f in (critics, others) for i in range(0, len(f), MAX_LINES)]


def _index_note(rates: Sequence[float]) -> str:
    return "rate index: " + ", ".join(f"{i} = env.rate {r:g}" for i, r in enumerate(rates))


def rate_map_blueprint(
    learners: Sequence[str] = ("critic", "dare"), rates: Sequence[float] = (1.0,),
    scores: dict[str, dict[str, np.ndarray]] | None = None,
) -> rrb.Blueprint:  # fmt: skip
    """Per score, error vs rate (one panel per family of learners; the legend in a corner the
    lines leave free, else the lines named with their colours in the title), beside the table
    and the log-log figure. ``scores``: {score: {learner: value per rate}}, for the legend."""
    index = np.arange(len(rates), dtype=float)
    columns = []
    for score in SCORES:
        plots = []
        for family in _families(learners):
            entities = [f"/rate_map/{score}/{n}" for n in family]
            colours = [PALETTE[k % len(PALETTE)] for k in range(len(family))]
            corner = None
            if scores is not None and len(family) > 1:  # where the lines leave a corner free
                lines = [
                    Line(e, score, n, np.asarray(scores[score][n], float), index)
                    for e, n in zip(entities, family, strict=True)
                ]
                corner = Panel(WHAT[score], tuple(lines)).legend_corner()
            named = ", ".join(f"{n} ({c})" for n, (c, _) in zip(family, colours, strict=True))
            title = f"{WHAT[score]} [1]" + ("" if corner is not None else f": {named}")
            plots.append(
                rrb.TimeSeriesView(
                    name=title,
                    origin="/",
                    contents=entities,
                    overrides={
                        e: rr.SeriesLines(colors=[rgb], names=[n]).visualizer()
                        for e, n, (_, rgb) in zip(entities, family, colours, strict=True)
                    },
                    plot_legend=rrb.PlotLegend(visible=False)
                    if corner is None
                    else rrb.PlotLegend(corner=rrb.components.Corner2D.auto(corner), visible=True),
                )  # fmt: skip
            )
        columns.append(rrb.Horizontal(*plots))
    side = rrb.Vertical(
        rrb.TextDocumentView(name="table", origin="/rate_map/table"),
        rrb.Spatial2DView(name="log-log: error against the rate", origin="/rate_map/plot"),
    )
    panel = rrb.Horizontal(rrb.Vertical(*columns), side, column_shares=[3, 2], name="Rate map")
    return rrb.Blueprint(
        panel, rrb.TimePanel(timeline="rate_index"), auto_views=False, auto_layout=False
    )


def rate_map_scores(
    block: dict[str, Any],
) -> tuple[list[float], dict[str, dict[str, np.ndarray]]]:
    """(rates, fastest first; {score: {learner: mean over seeds per rate}}) of a rate map."""
    summary = block["summary"]
    rates = sorted({float(r) for by in summary.values() for r in by}, reverse=True)
    scores = {
        score: {
            learner: np.array(
                [by_rate.get(repr(r), {}).get(score, [np.nan])[0] for r in rates], dtype=float
            )
            for learner, by_rate in summary.items()
        }
        for score in SCORES
    }
    return rates, scores


def record_rate_map(
    path: str | os.PathLike[str], block: dict[str, Any], table: str, figure: Path | None = None
) -> Path:
    """Write the rate map ``block`` (``run.rate_map``'s summary) to the .rrd file ``path``."""
    target = Path(path)
    summary = block["summary"]
    rates, scores = rate_map_scores(block)
    blueprint = rate_map_blueprint(list(summary), rates, scores)
    with saved_recording(target, blueprint, APPLICATION_ID) as rec:
        index = rr.TimeColumn("rate_index", sequence=np.arange(len(rates)))
        for score, by_learner in scores.items():
            for learner, values in by_learner.items():
                entity = f"rate_map/{score}/{learner}"
                rec.send_columns(
                    entity, indexes=[index], columns=rr.Scalars.columns(scalars=values)
                )
                rec.log(entity, rr.SeriesLines(names=learner), static=True)
        text = f"{_index_note(rates)} (the plots' x axis)\n\n{table}"
        rec.log("rate_map/table", rr.TextDocument(text, media_type="text/markdown"), static=True)
        if figure is not None and figure.exists():
            rec.log("rate_map/plot", rr.EncodedImage(path=figure), static=True)
    return target
