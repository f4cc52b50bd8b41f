"""The error-versus-rate map (``experiment=rate_map``) as a Rerun recording: one tab.

``record_rate_map(path, block)`` writes ``recording.rrd``: per learner and score the mean over
seeds as a plot line at ``/rate_map/<score>/<learner>`` on the ``rate_index`` timeline (0 = the
fastest rate of the map, then slower; the rates themselves [rad/sample] are in the tab's name and
the table beside it), a panel per score and family of learners (at most four lines each), the
Markdown table at ``/rate_map/table`` and the log-log figure ``rate_map.png`` (when given) at
``/rate_map/plot``.
"""

from __future__ import annotations

import os
import tempfile
import uuid
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from admittance_bench.record.panels import MAX_LINES, PALETTE

APPLICATION_ID = "admittance_bench"
SCORES = ("gain_rel_error_mean", "gain_rel_error_dare_mean", "cost_ratio")
WHAT = {
    "gain_rel_error_mean": "gain error against the LQR, ||iota - iota_lqr|| / ||iota_lqr||",
    "gain_rel_error_dare_mean": "gain error against the frozen-time DARE",
    "cost_ratio": "cost of the greedy gains over the oracle LQR's",
}


def _families(learners: Sequence[str]) -> list[list[str]]:
    """The learners in panels of at most MAX_LINES: the critics, then the others."""
    critics = [name for name in learners if name.startswith("critic")]
    others = [name for name in learners if not name.startswith("critic")]
    return [f[i : i + MAX_LINES] for f in (critics, others) for i in range(0, len(f), MAX_LINES)]


def rate_map_blueprint(
    learners: Sequence[str] = ("critic", "dare"), rates: Sequence[float] = (1.0,)
) -> rrb.Blueprint:
    """Per score, error vs rate (one panel per family of learners, each line named with its
    colour in the title, the legend hidden), beside the table and the log-log figure."""
    index = ", ".join(f"{i}: {r:g}" for i, r in enumerate(rates))
    columns = []
    for score in SCORES:
        plots = []
        for family in _families(learners):
            colours = [PALETTE[i % len(PALETTE)] for i in range(len(family))]
            named = ", ".join(f"{n} ({c})" for n, (c, _) in zip(family, colours, strict=True))
            entities = [f"/rate_map/{score}/{n}" for n in family]
            plots.append(
                rrb.TimeSeriesView(
                    name=f"{WHAT[score]} [1]: {named}",
                    origin="/",
                    contents=entities,
                    overrides={
                        e: rr.SeriesLines(colors=[rgb], names=[n]).visualizer()
                        for e, n, (_, rgb) in zip(entities, family, colours, strict=True)
                    },
                    plot_legend=rrb.PlotLegend(visible=False),
                )  # fmt: skip
            )
        columns.append(rrb.Horizontal(*plots))
    side = rrb.Vertical(
        rrb.TextDocumentView(name="table", origin="/rate_map/table"),
        rrb.Spatial2DView(name="log-log: error against the rate", origin="/rate_map/plot"),
    )
    panel = rrb.Horizontal(
        rrb.Vertical(*columns), side, column_shares=[3, 2],
        name=f"Rate map (x: rate index, env.rate {index})",
    )  # fmt: skip
    return rrb.Blueprint(
        panel, rrb.TimePanel(timeline="rate_index"), auto_views=False, auto_layout=False
    )


def record_rate_map(
    path: str | os.PathLike[str], block: dict[str, Any], table: str, figure: Path | None = None
) -> Path:
    """Write the rate map ``block`` (``run.rate_map``'s summary) to the .rrd file ``path``."""
    target = Path(path)
    summary = block["summary"]
    rates = sorted({float(r) for by in summary.values() for r in by}, reverse=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=".recording.", suffix=".rrd.tmp")
    os.close(fd)
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=uuid.uuid4())
    try:
        rec.save(tmp, default_blueprint=rate_map_blueprint(list(summary), rates))
        rec.send_recording_name(target.parent.resolve().name)
        index = rr.TimeColumn("rate_index", sequence=np.arange(len(rates)))
        for learner, by_rate in summary.items():
            for score in SCORES:
                values = np.array(
                    [by_rate.get(repr(r), {}).get(score, [np.nan])[0] for r in rates], dtype=float
                )
                entity = f"rate_map/{score}/{learner}"
                rec.send_columns(
                    entity, indexes=[index], columns=rr.Scalars.columns(scalars=values)
                )
                rec.log(entity, rr.SeriesLines(names=learner), static=True)
        rec.log("rate_map/table", rr.TextDocument(table, media_type="text/markdown"), static=True)
        if figure is not None and figure.exists():
            rec.log("rate_map/plot", rr.EncodedImage(path=figure), static=True)
        rec.flush()
        rec.disconnect()
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)
        os.replace(tmp, target)
    except BaseException:
        rec.disconnect()
        Path(tmp).unlink(missing_ok=True)
        raise
    return target
