"""Every rejected input of the README's table of bad inputs, run as the table writes it.

The table (under "What `tests/test_reliability.py` tries") lists each input with its exit code.
Every example of a row with exit 2 is run through the command it names and must end with exit
2 and one line, leaving no run folder; every example of the dm_control row must raise one
one-line ``ConfigError``. An example that is a description rather than a command line maps to
its command in ``WRITTEN_AS`` (or, for the one that needs a second process, to the test that
runs it), so that a new row or example fails here until it is run.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import signal
import sys
from pathlib import Path

import numpy as np
import pytest

from admittance_bench import cli
from admittance_bench.errors import ConfigError

README = Path(__file__).resolve().parents[1] / "README.md"
HEADING = "What `tests/test_reliability.py` tries"

# an example the table describes in words -> the command line it stands for
WRITTEN_AS: dict[str, list[str]] = {
    "`seed=0,1` without `-m`": ["seed=0,1"],
    "arguments after a misplaced `-m`": ["seed=0", "-m", "seed=1,2"],
    "`scene.file=/path/broken.xml`": ["experiment=full_stack", "scene.file={broken}"],
    "`scene.file=scene.xml` for `full_stack`": ["experiment=full_stack", "scene.file=scene.xml"],
    "`hydra.run.dir=afile/run` (through a file)": ["hydra.run.dir=afile/run"],
    "`hydra/launcher=submitit_slurm` without SLURM": [
        "-m", "hydra/launcher=submitit_slurm", "seed=0,1",
    ],
    "`-m … --cfg job`": ["-m", "seed=0,1", "--cfg", "job"],
    "`-m hydra.launcher.n_jobs=0`": ["-m", "hydra.launcher.n_jobs=0", "seed=0,1"],
    "`hydra/launcher=joblib hydra.launcher.n_jobs=1.5`": [
        "-m", "hydra/launcher=joblib", "hydra.launcher.n_jobs=1.5", "seed=0,1",
    ],
}  # fmt: skip
# examples run elsewhere, because they need a second process or Hydra's own job
RUN_ELSEWHERE = {
    "`--config-name config admittance.R=0`": (
        "test_reliability.py::test_a_range_error_found_in_the_job_leaves_only_hydras_record"
    ),
    "the same `hydra.run.dir` while the first runs": (
        "test_reliability.py (the run-folder lock, two processes)"
    ),
}


def _rows() -> list[list[str]]:
    text = README.read_text(encoding="utf-8")
    block = text.split(HEADING, 1)[1].split("\n\n", 2)[1]
    rows = [line for line in block.splitlines() if line.startswith("|")][2:]  # no header
    return [[c.strip() for c in re.split(r"(?<!\\)\|", row)[1:-1]] for row in rows]


def _examples(cell: str) -> list[str]:
    """The comma-separated examples of a cell (commas inside backticks kept)."""
    parts, depth, current = [], False, ""
    for ch in cell:
        if ch == "`":
            depth = not depth
        if ch == "," and not depth:
            parts.append(current.strip())
            current = ""
        else:
            current += ch
    return [p for p in [*parts, current.strip()] if p]


ROWS = _rows()
REJECTED = [(row[0], ex) for row in ROWS if row[2] == "2" for ex in _examples(row[1])]
SUITE_ROW = next(row for row in ROWS if row[0] == "the dm_control entry point")


def test_the_table_is_found_and_has_the_rows_it_promises() -> None:
    names = [row[0] for row in ROWS]
    assert "value out of range" in names and "an internal name" in names
    assert len(REJECTED) >= 40, len(REJECTED)
    assert all(len(row) == 4 for row in ROWS)


def _argv(example: str, tmp_path: Path) -> list[str]:
    if example in WRITTEN_AS:
        args = WRITTEN_AS[example]
    else:
        assert re.fullmatch(r"`[^`]+`", example), f"add {example!r} to WRITTEN_AS"
        args = shlex.split(example.strip("`"))
    return [a.format(broken=tmp_path / "broken.xml") for a in args]


def _main(argv: list[str], monkeypatch: pytest.MonkeyPatch) -> int:
    """The command the example names, in this process: its exit code."""
    if argv[:1] == ["admittance-bench-report"]:
        from admittance_bench.report.cli import main as report

        return report(argv[1:])
    if argv[:3] == ["python", "-m", "admittance_bench.record.compare"]:
        from admittance_bench.record.compare import main as compare

        return compare(argv[3:])
    monkeypatch.setattr(sys, "argv", ["admittance-bench", *argv])
    try:
        cli.main()
    except SystemExit as exit_:
        return int(exit_.code or 0)
    finally:
        os.environ.pop("HYDRA_FULL_ERROR", None)
    return 0


@pytest.mark.parametrize(("row", "example"), REJECTED, ids=[e for _, e in REJECTED])
def test_every_rejected_example_exits_2_with_one_line_and_leaves_nothing(
    row: str, example: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:  # fmt: skip
    if example in RUN_ELSEWHERE:
        pytest.skip(f"run by {RUN_ELSEWHERE[example]}")
    if "submitit_slurm" in example and shutil.which("sbatch"):
        pytest.skip("SLURM is installed here")
    from admittance_bench.episode import save

    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("HYDRA_FULL_ERROR", raising=False)
    (tmp_path / "afile").write_text("a file, not a folder\n")
    (tmp_path / "broken.xml").write_text("<mujoco><worldbody><body name='a'></worldbody></mujoco>")
    (tmp_path / "RUN").mkdir()
    (tmp_path / "RUN" / "metrics.json").write_text('{"status": "ok", "experiment": "tracking"}')
    save({"g/time": np.arange(3.0), "g/y": np.zeros(3)}, tmp_path / "RUN")
    before = {p: (p.read_bytes() if p.is_file() else None) for p in tmp_path.rglob("*")}
    argv = _argv(example, tmp_path)
    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    capsys.readouterr()
    try:
        code = _main(argv, monkeypatch)
    finally:
        for sig, handler in handlers.items():
            signal.signal(sig, handler)
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1, (code, err)
    assert ": error: " in lines[0] and "Traceback" not in err, err
    after = {p: (p.read_bytes() if p.is_file() else None) for p in tmp_path.rglob("*")}
    assert after == before, f"{row}: left {set(after) - set(before)}"


def _call(expression: str):
    from admittance_bench import suite

    return eval(expression, {"suite": suite, "np": np})  # an example of the table, as written


@pytest.mark.parametrize("example", _examples(SUITE_ROW[1]))
def test_every_suite_example_raises_one_line_config_error(example: str) -> None:
    inner = example.strip("`")
    if inner.startswith("{"):  # `{"env": "nope"}`: task_kwargs of the first call's task
        inner = f'suite.load("contact", {inner})'
    if inner == "task_kwargs=[…]":
        inner = 'suite.load("contact", task_kwargs=[1])'
    with pytest.raises(ConfigError) as err:
        _call(inner)
    assert "\n" not in str(err.value) and " is invalid: " in str(err.value), str(err.value)
