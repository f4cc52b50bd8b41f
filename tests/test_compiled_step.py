"""The contact loop's two physics-step paths give the same bits.

``run.contact_step.physics_step`` runs the built-in controllers as one compiled call
(``CompiledStep``: "compiled") or stage by stage in Python ("python": CLIK, the sensor and the
inner controller called as objects). Each case runs a short benchmark episode of the timed loop
both ways and compares every metric and series bit for bit (the timing keys aside), and checks
which path each took.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from admittance_bench.control import loop_table
from admittance_bench.run import contact_step
from admittance_bench.run.benchmark import closed_loop_pass, stack_config
from admittance_bench.run.compose import compose_config
from admittance_bench.run.outcome import Stopped

SHORT = ["experiment.benchmark.settle_s=0.1", "experiment.benchmark.episode_s=0.3"]
TASK_SHORT = ["experiment.press3d.settle_s=0.1", "experiment.wipe.settle_s=0.1"]
TIMING = ("controller_us_per_step", "physics_path")  # timing, and the path itself


def _flat(x: Any, key: str = "") -> Iterator[tuple[str, Any]]:
    if isinstance(x, dict):
        for k, v in x.items():
            yield from _flat(v, f"{key}/{k}")
    elif isinstance(x, (list, tuple)):
        for i, v in enumerate(x):
            yield from _flat(v, f"{key}[{i}]")
    else:
        yield key, x


def _passes(overrides: list[str], runs: int) -> dict[bool, tuple[list[Any], list[str]]]:
    cfg = stack_config(compose_config(["experiment=benchmark", *SHORT, *overrides]), True)
    cfgs = []
    for b in range(runs):
        run = cfg.copy()
        run.seed = b
        cfgs.append(run)
    paths: list[str] = []
    prepare = contact_step.Stages.prepare

    def noted(stages: contact_step.Stages, a: contact_step.StepArrays) -> None:
        prepare(stages, a)
        paths.append(stages.path)

    out = {}
    for compiled in (False, True):
        contact_step.Stages.prepare = noted  # type: ignore[method-assign]
        contact_step.COMPILED = compiled
        try:
            paths.clear()
            out[compiled] = (closed_loop_pass(cfgs, lambda message: None), list(paths))
        finally:
            contact_step.COMPILED = True
            contact_step.Stages.prepare = prepare  # type: ignore[method-assign]
    return out


def _same(python: list[Any], compiled: list[Any]) -> None:
    for run_p, run_c in zip(python, compiled, strict=True):
        assert not isinstance(run_p, Stopped), run_p
        assert not isinstance(run_c, Stopped), run_c
        flat_p, flat_c = dict(_flat(run_p)), dict(_flat(run_c))
        assert flat_p.keys() == flat_c.keys()
        for key, value in flat_p.items():
            if key.endswith(TIMING):
                continue
            other = flat_c[key]
            if isinstance(value, np.ndarray):
                assert value.dtype == other.dtype and value.shape == other.shape, key
                assert value.tobytes() == other.tobytes(), key
            else:
                assert repr(value) == repr(other), key


CASES = {
    "full_stack prbfnn transpose": ([], 1),
    "full_stack batched": ([], 2),
    "full_stack rbfnn": (["inner=rbfnn"], 1),
    "full_stack dls": (["clik=dls"], 1),
    "full_stack sampled, force exploration": (
        ["experiment.full_stack.transitions=sampled", "experiment.full_stack.exploration=force"],
        1,
    ),
    "press3d per-joint": (["experiment.benchmark.task=press3d", *TASK_SHORT], 1),
    "wipe line, batched": (
        [
            "experiment.benchmark.task=wipe",
            "experiment.wipe.path=line",
            "experiment.wipe.path_start_s=0.0",
            *TASK_SHORT,
        ],
        2,
    ),  # fmt: skip
}


@pytest.mark.parametrize("case", list(CASES))
def test_compiled_step_gives_the_python_steps_bits(case: str) -> None:
    overrides, runs = CASES[case]
    out = _passes(overrides, runs)
    assert out[False][1] == ["python"]
    assert out[True][1] == ["compiled"]
    _same(out[False][0], out[True][0])


def test_a_sensor_with_noise_takes_the_python_path() -> None:
    out = _passes(["sensor=wrist_ft"], 1)
    assert out[True][1] == ["python"]
    _same(out[False][0], out[True][0])


def test_the_path_is_recorded_in_the_tracking_block_with_the_timings() -> None:
    for timings, path in (("true", "compiled"), ("false", None)):
        overrides = ["experiment=benchmark", *SHORT, f"experiment.record_timings={timings}"]
        cfg = stack_config(compose_config(overrides), False)
        (result,) = closed_loop_pass([cfg], lambda message: None)
        assert not isinstance(result, Stopped)
        assert result[1]["physics_path"] == path


def test_an_array_the_table_cannot_take_sends_the_step_down_the_python_path(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    cfg = stack_config(compose_config(["experiment=benchmark", *SHORT]), False)
    (compiled,) = closed_loop_pass([cfg], lambda message: None)
    monkeypatch.setattr(loop_table.Table, "set", lambda self, arrays, adr, site: False)
    (python,) = closed_loop_pass([cfg], lambda message: None)
    assert compiled[1]["physics_path"] == "compiled"
    assert python[1]["physics_path"] == "python"
    _same([python], [compiled])
