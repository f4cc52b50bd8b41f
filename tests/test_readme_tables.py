"""README result tables are generated from committed results files, and checked against them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from admittance_bench.report import readme_tables as rt

ROOT = Path(__file__).resolve().parents[1]


def test_every_readme_table_is_what_its_results_file_generates() -> None:
    """The check CI runs: a README table edited by hand, or a results file changed without
    regenerating, fails here. Regenerate: python -m admittance_bench.report.readme_tables."""
    assert rt.differences(ROOT) == []
    marked = [p for p in rt.readmes(ROOT) if any(rt.regions(p.read_text(encoding="utf-8")))]
    assert ROOT / "README.md" in marked  # the rate map's tables
    for name in ("paper", "full_stack", "suite", "press3d", "wipe", "outer_loop"):
        assert ROOT / "experiments" / name / "README.md" in marked, name


# tables of choices and options, not of results: written by hand
NOT_RESULTS = ("| choice | value | reason |", "| knob | default | meaning |")


@pytest.mark.parametrize("name", ["full_stack", "suite", "press3d", "wipe", "outer_loop"])
def test_the_result_tables_of_the_experiments_are_generated(name: str) -> None:
    """Every Markdown table of these READMEs is inside a marked region, apart from the tables of
    choices and options."""
    text = (ROOT / "experiments" / name / "README.md").read_text(encoding="utf-8")
    outside = rt._REGION.sub("", text)
    headers = [
        ln for i, ln in enumerate(outside.splitlines())
        if ln.startswith("|") and not outside.splitlines()[i - 1].startswith("|")
    ]  # fmt: skip
    assert [h for h in headers if not h.startswith(NOT_RESULTS)] == []


def test_every_results_file_says_which_run_wrote_it() -> None:
    for readme in rt.readmes(ROOT):
        for match in rt.regions(readme.read_text(encoding="utf-8")):
            path = match["spec"].split()[0]
            results = rt.read_results(ROOT, path)
            assert results.commands and all(_runs_here(c) for c in results.commands), path
            assert results.rows


def _runs_here(command: str) -> bool:
    """The project's CLI (admittance-bench, admittance-bench-report) or a Python script that is in
    the repository."""
    words = command.split()
    if words[0] in ("admittance-bench", "admittance-bench-report"):
        return True
    if words[0] == "PYTHONPATH=.":
        words = words[1:]
    return words[0] == "python" and words[1].endswith(".py") and (ROOT / words[1]).is_file()


def _repo(tmp_path: Path, csv: str, marker: str, body: str = "") -> Path:
    (tmp_path / "experiments" / "x").mkdir(parents=True)
    (tmp_path / "experiments" / "x" / "r.csv").write_text(csv)
    (tmp_path / "README.md").write_text(
        f"intro\n\n<!-- table: {marker} -->\n{body}<!-- /table -->\nend\n"
    )
    return tmp_path


CSV = """# command: admittance-bench experiment=rate_map recorder=off
learner,rate,seed,err
a,1.0,0,0.5
a,1.0,1,0.7
a,1.0,2,0.6
a,0.4,0,0.2
a,0.4,1,0.2
b,1.0,0,0.01
b,0.4,0,0.03
b,0.4,1,0.05
"""


def test_cells_are_mean_and_sample_std_over_the_rows_of_a_cell(tmp_path: Path) -> None:
    root = _repo(tmp_path, CSV, "experiments/x/r.csv rows=learner cols=rate value=err scale=100")
    assert rt.differences(root) == ["README.md"]  # the empty region is not what it generates
    assert rt.write(root) == ["README.md"]
    text = (root / "README.md").read_text()
    lines = text.splitlines()
    assert lines[:3] == [
        "intro",
        "",
        "<!-- table: experiments/x/r.csv rows=learner cols=rate value=err scale=100 -->",
    ]
    assert lines[3] == "| learner | 1.0 | 0.4 |"
    a_std = np.std([50.0, 70.0, 60.0], ddof=1)  # 10
    b_std = np.std([3.0, 5.0], ddof=1)
    assert lines[5] == f"| a | {60.0:.4g} ± {a_std:.2g} | 20 (same for every seed) |"
    assert lines[6] == f"| b | 1 | {4.0:.4g} ± {b_std:.2g} |"  # one row: its value
    assert "written by `admittance-bench experiment=rate_map recorder=off`" in text
    assert text.endswith("<!-- /table -->\nend\n")
    assert rt.differences(root) == [] and rt.write(root) == []  # idempotent
    # a hand edit of a cell is found
    (root / "README.md").write_text(text.replace("| b | 1 |", "| b | 2 |"))
    assert rt.differences(root) == ["README.md"]
    assert rt.main(["--check", "--root", str(root)]) == 1


@pytest.mark.parametrize(
    ("csv", "marker", "message"),
    [
        (CSV.split("\n", 1)[1], "experiments/x/r.csv rows=learner cols=rate value=err",
         "no '# command: ...' line"),
        (CSV, "experiments/x/r.csv rows=learner cols=rate value=nope", "has no column 'nope'"),
        (CSV, "experiments/x/r.csv rows=learner cols=rate", "needs value=COLUMN"),
        (CSV, "experiments/x/r.csv rows=learner cols=rate value=err colour=red", "'colour=red'"),
        (CSV, "experiments/x/no.csv rows=learner cols=rate value=err", "no.csv: cannot be read"),
    ],
)  # fmt: skip
def test_a_bad_marker_or_file_is_one_line_exit_2(tmp_path, capsys, csv, marker, message) -> None:
    root = _repo(tmp_path, csv, marker)
    assert rt.main(["--check", "--root", str(root)]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_import_writes_the_run_command_from_the_run_folder(tmp_path: Path) -> None:
    run = tmp_path / "run"
    (run / ".hydra").mkdir(parents=True)
    (run / ".hydra" / "overrides.yaml").write_text("- experiment=rate_map\n- recorder=off\n")
    (run / "rate_map.csv").write_text("learner,rate\na,1.0\n")
    target = tmp_path / "repo" / "experiments" / "x" / "rate_map.csv"
    assert rt.main(["--root", str(tmp_path / "repo"), "--import", str(run / "rate_map.csv"),
                    "experiments/x/rate_map.csv"]) == 0  # fmt: skip
    assert target.read_text() == (
        "# command: admittance-bench experiment=rate_map recorder=off\nlearner,rate\na,1.0\n"
    )


def _job(folder: Path, overrides: list[str], metrics: dict) -> None:
    import json

    (folder / ".hydra").mkdir(parents=True)
    (folder / ".hydra" / "overrides.yaml").write_text("\n".join(f"- {o}" for o in overrides))
    (folder / "metrics.json").write_text(json.dumps(metrics))


def test_collect_writes_a_row_per_run_and_the_sweep_command(tmp_path: Path) -> None:
    sweep = tmp_path / "sweep"
    sweep.mkdir()
    (sweep / "multirun.yaml").write_text(
        "hydra:\n  overrides:\n    task:\n    - experiment=admittance\n"
        "    - outer=critic,identified\n    - seed=0,1\n"
    )
    values = {}
    for j, (outer, seed) in enumerate([("critic", 0), ("critic", 1), ("identified", 0),
                                       ("identified", 1)]):  # fmt: skip
        err = 0.1 * (j + 1)
        values[(outer, seed)] = err
        status = "diverged" if (outer, seed) == ("identified", 1) else "ok"
        metrics = {"seed": seed, "status": status, "admittance": {"proposed": {"err": err}}}
        _job(sweep / str(j), ["experiment=admittance", f"outer={outer}", f"seed={seed}"], metrics)
    repo = tmp_path / "repo"
    collect = ["--root", str(repo), "--collect", str(sweep), "r.csv"]
    first = "err=nope.err|admittance.proposed.err"  # the first path a run has
    assert rt.main([*collect, "--column", first, "--set", "level=model"]) == 0
    results = rt.read_results(repo, "r.csv")
    assert results.commands == [
        "admittance-bench -m experiment=admittance outer=critic,identified seed=0,1"
    ]
    assert [(r["outer"], r["seed"], r["status"], r["level"]) for r in results.rows] == [
        ("critic", "0", "ok", "model"), ("critic", "1", "ok", "model"),
        ("identified", "0", "ok", "model"), ("identified", "1", "diverged", "model"),
    ]  # fmt: skip
    assert [float(r["err"]) for r in results.rows] == [values[k] for k in sorted(values)]
    text = rt.table(results, {"rows": "outer", "cols": "level", "value": "err"})
    assert f"| critic | {np.mean([0.1, 0.2]):.4g} ± {np.std([0.1, 0.2], ddof=1):.2g} |" in text
    assert "| identified | 0.3 |" in text  # the diverged run is not averaged
    assert "1 runs not ok are left out." in text
    # a second sweep with the same columns appends its rows and its command
    second = ["--column", "err=admittance.proposed.err", "--set", "level=loop", "--append"]
    assert rt.main([*collect, *second]) == 0
    again = rt.read_results(repo, "r.csv")
    assert len(again.commands) == 2 and len(again.rows) == 8
    assert [r["level"] for r in again.rows] == ["model"] * 4 + ["loop"] * 4


WIDE = """# command: admittance-bench -m experiment=press3d seed=0,1,2 recorder=off
# command: python experiments/press3d/tables.py --tables outer DIR
# note: Summaries as measured.
outer,seeds,force_rms_N
critic,3,12.17 ± 0.16
lqr,3,"11.83 ± 0, as run"
"""


def test_a_wide_file_is_printed_as_written_with_its_commands_and_notes(tmp_path: Path) -> None:
    root = _repo(tmp_path, WIDE, "experiments/x/r.csv layout=wide")
    assert rt.write(root) == ["README.md"]
    lines = (root / "README.md").read_text().splitlines()
    assert lines[3:8] == [
        "| outer | seeds | force_rms_N |",
        "|---|---|---|",
        "| critic | 3 | 12.17 ± 0.16 |",
        "| lqr | 3 | 11.83 ± 0, as run |",
        "",
    ]
    assert lines[8] == (
        f"*Generated by `{rt.PROG}` from `experiments/x/r.csv`, written by "
        "`admittance-bench -m experiment=press3d seed=0,1,2 recorder=off`; "
        "`python experiments/press3d/tables.py --tables outer DIR`. Summaries as measured.*"
    )
    assert lines[9:] == ["<!-- /table -->", "end"]
    assert rt.differences(root) == []
    text = (root / "README.md").read_text()
    (root / "README.md").write_text(text.replace("12.17 ± 0.16", "12.2 ± 0.16"))  # by hand
    assert rt.main(["--check", "--root", str(root)]) == 1
    (root / "experiments" / "x" / "r.csv").write_text(WIDE.replace("12.17 ± 0.16", "12.2 ± 0.16"))
    assert rt.differences(root) == []  # the file changed with it


@pytest.mark.parametrize(
    ("csv", "marker", "message"),
    [
        (WIDE + "pd,3\n", "experiments/x/r.csv layout=wide", "a row has not 3 cells"),
        (WIDE + "pd,3,1,2\n", "experiments/x/r.csv layout=wide", "a row has not 3 cells"),
        (WIDE, "experiments/x/r.csv layout=tall", "layout=tall in a table marker"),
    ],
)  # fmt: skip
def test_a_bad_wide_file_or_layout_is_one_line_exit_2(tmp_path, capsys, csv, marker, message):
    root = _repo(tmp_path, csv, marker)
    assert rt.main(["--check", "--root", str(root)]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
