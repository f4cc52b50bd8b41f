"""A loop's stop as one typed value (``run.outcome.Stopped``): its status, location and record."""

from __future__ import annotations

import numpy as np

from admittance_bench.errors import DivergenceError
from admittance_bench.run.outcome import Stopped, diverged
from admittance_bench.run.status import RunInterrupted


def test_a_stop_adds_the_earlier_record_without_touching_the_error_or_itself() -> None:
    err = RunInterrupted("SIGTERM")
    a = Stopped(err, "full_stack/lqr+rbfnn", {"g/x": np.arange(3.0)}, 3, 0.04)
    b = Stopped(err, "full_stack/lqr+rbfnn", {"g/x": np.arange(5.0)}, 5, 0.06)
    later = b.after({"earlier/x": np.ones(2), "g/x": np.zeros(1)}, {"full_stack": {"n": 1}})
    assert set(vars(err)) == {"signal_name"}  # nothing attached to the error
    assert later.error is err and err.exit_code == 143 and later.status == "interrupted"
    assert list(a.series) == ["g/x"] and a.series["g/x"].size == 3 and not a.metrics
    assert list(later.series) == ["earlier/x", "g/x"] and later.series["g/x"].size == 5  # own wins
    assert later.metrics == {"full_stack": {"n": 1}} and not b.metrics and list(b.series) == ["g/x"]
    assert a.location == {"episode": "full_stack/lqr+rbfnn", "step": 3, "time_s": 0.04}
    assert later.location == b.location


def test_a_divergence_is_diverged_with_its_reason_and_a_settling_stop_has_no_step() -> None:
    stop = diverged("force 3 N beyond the bound 2 N (bounds.force_N)", "press3d/lqr+pd (settling)")
    assert stop.status == "diverged" and stop.reason.startswith("force 3 N")
    assert isinstance(stop.error, DivergenceError) and str(stop.error) == stop.reason
    assert stop.location == {"episode": "press3d/lqr+pd (settling)"}
    assert stop.series == {} and stop.metrics == {}
    assert Stopped(ValueError("bug")).status == "failed" and Stopped(ValueError()).location == {}
