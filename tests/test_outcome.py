"""A loop's stop as one typed value (``run.outcome.Stopped``) and the exception the app reads."""

from __future__ import annotations

import numpy as np

from admittance_bench.errors import DivergenceError
from admittance_bench.run import status
from admittance_bench.run.outcome import Stopped, diverged
from admittance_bench.run.status import RunInterrupted


def test_each_run_gets_its_own_error_with_its_own_record() -> None:
    err = RunInterrupted("SIGTERM")
    a = Stopped(err, "full_stack/lqr+rbfnn", {"g/x": np.arange(3.0)}, 3, 0.04)
    b = Stopped(err, "full_stack/lqr+rbfnn", {"g/x": np.arange(5.0)}, 5, 0.06)
    ea, eb = a.as_error(), b.as_error({"earlier/x": np.ones(2)}, {"full_stack": {"n": 1}})
    assert ea is not eb and ea is not err and not hasattr(err, "partial_series")
    assert isinstance(ea, RunInterrupted) and ea.signal_name == "SIGTERM" and ea.exit_code == 143
    assert status.status_of(ea) == a.status == "interrupted"
    assert list(status.partial(ea)) == ["g/x"] and status.partial(ea)["g/x"].size == 3
    assert sorted(status.partial(eb)) == ["earlier/x", "g/x"]
    assert status.partial_metrics(eb) == {"full_stack": {"n": 1}} and not status.partial_metrics(ea)
    assert status.stopped_at(ea) == {"episode": "full_stack/lqr+rbfnn", "step": 3, "time_s": 0.04}


def test_a_divergence_is_diverged_with_its_reason_and_a_settling_stop_has_no_step() -> None:
    stop = diverged("force 3 N beyond the bound 2 N (bounds.force_N)", "press3d/lqr+pd (settling)")
    assert stop.status == "diverged" and stop.reason.startswith("force 3 N")
    err = stop.as_error()
    assert isinstance(err, DivergenceError) and str(err) == stop.reason
    assert status.stopped_at(err) == {"episode": "press3d/lqr+pd (settling)"}
    assert status.partial(err) == {}
