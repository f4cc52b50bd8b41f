"""The paper's qualitative Sec. IV-A result over a whole period of q_d (marked slow).

``experiment=paper`` runs the tracking comparison for 20 s, a third of the period 2 pi 10 s of
the paper's q_d = sin(t/10). Here it runs for one whole period (63 s of simulated time, 4-8
minutes on a busy 2-core machine): PRBFNN's tracking error bound must stay below the
fixed-lattice RBFNN's, as in the paper's Figs. 6-7 (0.016 vs 0.037 rad), and pruning and adding
must both have acted.

Known to fail: the PRBFNN run diverges near the end of the period (joint right_e0 turns faster
than the 20 rad/s limit at t = 62.585 s; the RBFNN run ends ok with a bound of 0.061 rad). The
test is a strict xfail until that is fixed: once it passes, the marker must go.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from admittance_bench.report.runs import controller_view
from admittance_bench.run.app import run
from admittance_bench.run.compose import compose_config

pytestmark = pytest.mark.slow


@pytest.mark.xfail(
    strict=True,
    raises=AssertionError,
    reason="PRBFNN diverges at t = 62.585 s (right_e0 beyond 20 rad/s)",
)
def test_prbfnn_tracks_better_than_rbfnn_over_a_whole_period(tmp_path: Path) -> None:
    cfg = compose_config(
        ["experiment=tracking", "experiment.tracking.duration_s=63", "recorder=off", "seed=0"]
    )
    run(cfg, tmp_path)
    metrics = controller_view(json.loads((tmp_path / "metrics.json").read_text()))
    assert metrics["status"] == "ok", metrics.get("reason")
    rbfnn, prbfnn = metrics["tracking"]["rbfnn"], metrics["tracking"]["prbfnn"]
    assert prbfnn["max_abs_error_rad"] < rbfnn["max_abs_error_rad"]
    assert prbfnn["rms_error_rad"] < rbfnn["rms_error_rad"]
    assert prbfnn["nodes_pruned"] > 0 and prbfnn["nodes_added"] > 0
    assert rbfnn["nodes_final"] == rbfnn["nodes_initial"]  # the fixed lattice stays as it is
