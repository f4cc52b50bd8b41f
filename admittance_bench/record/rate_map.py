"""The error-versus-rate map (``experiment=rate_map``) as a Rerun recording: one panel.

``record_rate_map(path, block)`` writes ``recording.rrd``: per learner and score the mean over
seeds as a plot line at ``/rate_map/<score>/<learner>`` on the ``rate_index`` timeline (0 = the
fastest rate of the map, then slower; the rates themselves [rad/sample] are in the table beside
it), the Markdown table at ``/rate_map/table`` and the log-log figure ``rate_map.png`` (when
given) at ``/rate_map/plot``.
"""

from __future__ import annotations

import os
import tempfile
import uuid
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

APPLICATION_ID = "admittance_bench"
SCORES = ("gain_rel_error_mean", "gain_rel_error_dare_mean", "cost_ratio")


def rate_map_blueprint() -> rrb.Blueprint:
    """Error vs rate (one view per score) beside the table and the log-log figure."""
    plots = [rrb.TimeSeriesView(name=s, origin=f"/rate_map/{s}") for s in SCORES]
    side = rrb.Vertical(
        rrb.TextDocumentView(name="table", origin="/rate_map/table"),
        rrb.Spatial2DView(name="log-log", origin="/rate_map/plot"),
    )
    panel = rrb.Horizontal(rrb.Vertical(*plots), side, name="Rate map")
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
        rec.save(tmp, default_blueprint=rate_map_blueprint())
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
