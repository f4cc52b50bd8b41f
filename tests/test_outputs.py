"""Output locations checked before work starts, and damaged run folders named: the report's
``--out``, ``compare -o``; a truncated ``metrics.json`` or ``trajectories.npz``."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from test_report import _write_run

from admittance_bench import episode
from admittance_bench.errors import ConfigError
from admittance_bench.outputs import check_writable, check_writable_file
from admittance_bench.record import compare
from admittance_bench.report.cli import main as report

REPO = Path(__file__).resolve().parents[1]


def _bad_places(tmp_path: Path) -> dict[str, tuple[Path, str]]:
    """name -> (a path that cannot be a writable folder, what the message says)."""
    (tmp_path / "file").write_text("x")
    return {
        "a file": (tmp_path / "file", "is a file, not a folder"),
        "through a file": (tmp_path / "file" / "sub", "is a file, not a folder"),
        "into /proc": (Path("/proc/self/no_such_place/out"), "cannot be written"),
    }


def test_check_writable_refuses_in_one_line_and_creates_nothing(tmp_path: Path) -> None:
    for path, why in _bad_places(tmp_path).values():
        with pytest.raises(ConfigError) as err:
            check_writable("--out", path)
        line = str(err.value)
        assert line.startswith(f"--out={path} is invalid:") and why in line and "\n" not in line
    check_writable("--out", tmp_path / "new" / "deeper")
    assert not (tmp_path / "new").exists()  # checked, not made
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]  # no temp folder left


def test_check_writable_file_refuses_a_folder_and_a_file_as_folder(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("x")
    with pytest.raises(ConfigError, match=r"-o=.* is invalid: it is a folder; allowed is a file"):
        check_writable_file("-o", tmp_path)
    with pytest.raises(ConfigError, match=r"is a file, not a folder; allowed is a file path"):
        check_writable_file("-o", tmp_path / "file" / "c.rrd")
    check_writable_file("-o", tmp_path / "file")  # an existing file is replaced
    check_writable_file("-o", tmp_path / "new" / "c.rrd")


def _one_run(tmp_path: Path) -> Path:
    return _write_run(tmp_path / "runs" / "0", "gamma05", 0)


@pytest.mark.parametrize("place", ["a file", "through a file", "into /proc"])
def test_report_out_that_cannot_be_written_is_one_line_exit_2_before_reading(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], place: str
) -> None:
    run = _one_run(tmp_path)
    out, why = _bad_places(tmp_path)[place]
    assert report([str(run), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"admittance-bench-report: error: --out={out} is invalid") and why in err
    assert sorted(p.name for p in run.iterdir()) == [".hydra", "metrics.json", episode.FILENAME]


def test_the_default_report_folder_is_ignored_by_git() -> None:
    """``./report`` at the repository's top (not the package's ``admittance_bench/report``)."""
    if not (REPO / ".git").exists():
        pytest.skip("not a git checkout")
    ignored = subprocess.run(
        ["git", "-C", str(REPO), "check-ignore", "-q", "report/report.md"], check=False
    )
    assert ignored.returncode == 0
    tracked = subprocess.run(
        ["git", "-C", str(REPO), "check-ignore", "-q", "admittance_bench/report/cli.py"],
        check=False,
    )
    assert tracked.returncode == 1


def _damage(tmp_path: Path) -> tuple[Path, Path, Path]:
    """A sweep of three runs: job 1's metrics.json truncated, job 2's trajectories.npz."""
    root = tmp_path / "sweep"
    jobs = [_write_run(root / str(i), "gamma05", i) for i in range(3)]
    text = (jobs[1] / "metrics.json").read_text()
    (jobs[1] / "metrics.json").write_text(text[: len(text) // 2])
    data = (jobs[2] / episode.FILENAME).read_bytes()
    (jobs[2] / episode.FILENAME).write_bytes(data[: len(data) // 3])
    return jobs[0], jobs[1], jobs[2]


def test_report_names_each_damaged_folder_and_reports_the_rest(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    good, bad_metrics, bad_npz = _damage(tmp_path)
    # job 2 is the lowest-seed run with trajectories once job 0's are gone: plotting it must
    # name it and fall back to none rather than crash
    (good / episode.FILENAME).unlink()
    before = {p: p.read_bytes() for p in (bad_metrics / "metrics.json", bad_npz / episode.FILENAME)}
    out = tmp_path / "out"
    assert report([str(tmp_path / "sweep"), "--out", str(out), "--quiet"]) == 0
    err = capsys.readouterr().err.splitlines()
    (metrics_line,) = [line for line in err if str(bad_metrics) in line]
    assert "metrics.json cannot be read (" in metrics_line and "listed with the failed runs" in (
        metrics_line
    )
    (npz_line,) = [line for line in err if str(bad_npz) in line]
    assert f"{episode.FILENAME} cannot be read (" in npz_line and "not plotted" in npz_line
    assert "Traceback" not in "\n".join(err)
    failed = (out / "failed_runs.csv").read_text()
    assert "unreadable" in failed and str(bad_metrics.name) in failed
    csv_text = (out / "report.csv").read_text()
    assert "inner.gamma=0.5" in csv_text and ",0 2\n" in csv_text  # seeds 0, 2 aggregated
    assert {p: p.read_bytes() for p in before} == before  # nothing overwritten


def test_compare_names_a_damaged_run_and_records_the_rest(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    good, other, bad_npz = _damage(tmp_path)
    out = tmp_path / "c.rrd"
    assert compare.main([str(good), str(bad_npz), str(other), "-o", str(out)]) == 0
    err = capsys.readouterr().err
    assert (
        err.count("\n") == 1 and str(bad_npz) in err and "trajectories.npz cannot be read (" in err
    )
    assert out.is_file()


@pytest.mark.parametrize("place", ["a folder path of a file", "through a file", "into /proc"])
def test_compare_output_that_cannot_be_written_is_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], place: str
) -> None:
    run = tmp_path / "run"
    run.mkdir()
    episode.save({"g/time": np.arange(3.0), "g/y": np.zeros(3)}, run)
    (tmp_path / "file").write_text("x")
    output = {
        "a folder path of a file": tmp_path / "file",  # neither .rrd nor a folder
        "through a file": tmp_path / "file" / "c.rrd",
        "into /proc": Path("/proc/self/no_such_place/c.rrd"),
    }[place]
    assert compare.main([str(run), "-o", str(output)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"{compare.PROG}: error: -o={output}") and "is invalid" in err
    assert (tmp_path / "file").read_text() == "x"


def test_compare_with_no_readable_run_is_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "empty").mkdir()
    assert compare.main([str(tmp_path / "empty"), "-o", str(tmp_path / "c.rrd")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2 and "cannot be read" in err[0] and "is invalid" in err[1], err
    assert not (tmp_path / "c.rrd").exists()


def test_compare_help_names_its_command_and_describes_every_option() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "admittance_bench.record.compare", "--help"],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    assert done.stdout.startswith(f"usage: {compare.PROG} ") and "compare.py" not in done.stdout
    for action in compare._parser()._actions:
        assert action.help and len(action.help) > 10, action.dest
        assert " ".join(action.help.split()[:3]) in " ".join(done.stdout.split()), action.dest


def test_json_of_a_damaged_run_is_really_unreadable(tmp_path: Path) -> None:
    """Ground truth for the tests above: the truncated files do not parse."""
    _, bad_metrics, bad_npz = _damage(tmp_path)
    with pytest.raises(json.JSONDecodeError):
        json.loads((bad_metrics / "metrics.json").read_text())
    with pytest.raises(Exception):  # noqa: B017  (zipfile's or numpy's error, either)
        episode.load(bad_npz)
