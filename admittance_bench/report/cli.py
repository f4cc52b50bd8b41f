"""``admittance-bench-report DIR [DIR ...] [--out OUTDIR]``: run folders -> tables and plots.

Prints, for every task in the runs, its inner-loop and outer-loop tables and the suite table across
tasks × controllers (``report/suite_tables.py``). Writes into OUTDIR (default ``./report``):
``report.md`` (those tables first, then every metric per experiment), ``report.csv``,
``tasks.csv``, ``leaderboard.csv``, ``failed_runs.csv``, ``report.tex`` and
``plots/<group>/*.png`` (Figs. 6-16 of one run per group: the lowest seed with status ok and a
``trajectories.npz``). A DIR that does not exist or holds no run is a user error:
one line on stderr and exit code 2, no traceback.
"""

from __future__ import annotations

import argparse
import re
import sys
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from admittance_bench import episode
from admittance_bench.errors import AdmittanceBenchError
from admittance_bench.outputs import check_writable
from admittance_bench.report import suite_tables, tables
from admittance_bench.report.aggregate import Group, group_runs
from admittance_bench.report.runs import METRICS, Run, find_run_folders, read_run
from admittance_bench.report.tasks import TaskRow, task_rows

PROG = "admittance-bench-report"
PROGRESS_EVERY = 50  # runs between progress lines


@dataclass
class ReportResult:
    """What :func:`write_report` read and wrote."""

    groups: list[Group]
    rows: list[TaskRow] = field(default_factory=list)  # the per-task and suite tables' rows
    files: list[Path] = field(default_factory=list)
    plots: list[Path] = field(default_factory=list)


def _say(message: str) -> None:
    print(f"{PROG}: {message}", file=sys.stderr, flush=True)


def read_runs(dirs: list[str | Path], progress: bool = True) -> list[Run]:
    """Every run folder under ``dirs`` (each folder once), read; raises ReportInputError.

    A folder whose ``metrics.json`` cannot be read is kept (status "unreadable", in the failed
    runs' table) and named on stderr with the reason (also without ``progress``)."""
    folders: dict[Path, None] = {}
    for d in dirs:
        folders.update(dict.fromkeys(p.resolve() for p in find_run_folders(d)))
    runs = []
    for i, folder in enumerate(folders, start=1):
        run = read_run(folder)
        runs.append(run)
        if run.status in ("unreadable", "missing"):
            why = run.reason.removeprefix(f"{METRICS}: ")
            what = f"{METRICS} cannot be read ({why})" if run.status == "unreadable" else why
            _say(f"{folder}: {what}; listed with the failed runs")
        if progress and len(folders) > PROGRESS_EVERY and i % PROGRESS_EVERY == 0:
            _say(f"read {i}/{len(folders)} runs")
    return runs


def _readable_episode(folder: Path) -> episode.Episode | None:
    """The run's ``trajectories.npz``, or None (named on stderr with the reason) if damaged."""
    try:
        return episode.load(folder)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError) as err:
        why = " ".join(str(err).split()) or type(err).__name__
        _say(f"{folder}: {episode.FILENAME} cannot be read ({why}); not plotted")
        return None


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9.=_-]+", "_", text).strip("_")[:60]


def _plot_groups(groups: list[Group], out: Path, progress: bool) -> list[Path]:
    from admittance_bench.report.plots import plot_seeds  # matplotlib only when plotting

    written = []
    for i, g in enumerate(groups, start=1):
        candidates = [r for r in g.ok_runs if (r.path / episode.FILENAME).is_file()]
        # every seed whose trajectories can be read; a damaged one is named and skipped
        ordered = sorted(candidates, key=lambda r: (r.seed is None, r.seed or 0))
        readable = [(r, _readable_episode(r.path)) for r in ordered]
        runs = [r for r, series in readable if series is not None]
        episodes = [series for _, series in readable if series is not None]
        if not runs:
            continue
        seeds = ", ".join(str(r.seed) for r in runs)
        title = f"{g.id}: {g.label}, seed{'s' * (len(runs) > 1)} {seeds}"
        written += plot_seeds(episodes, out / f"{g.id}_{_slug(g.label)}", title)
        if progress and len(groups) > 1:
            _say(f"plotted group {i}/{len(groups)}")
    return written


def write_report(
    dirs: list[str | Path], out_dir: str | Path, plots: bool = True, progress: bool = True
) -> ReportResult:
    """Aggregate the run folders under ``dirs`` and write the tables (and plots) to ``out_dir``.

    ``out_dir`` is checked before any run is read (``ConfigError`` naming ``--out``)."""
    check_writable("--out", out_dir)
    runs = read_runs(dirs, progress)
    groups = group_runs(runs)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows = task_rows(groups)
    result = ReportResult(groups=groups, rows=rows)
    texts = {
        "report.md": tables.markdown(groups, [str(d) for d in dirs], suite_tables.markdown(rows)),
        "report.csv": tables.csv_table(groups),
        "tasks.csv": suite_tables.tasks_csv(rows),
        "leaderboard.csv": suite_tables.leaderboard_csv(rows),
        "failed_runs.csv": tables.failed_csv(groups),
        "report.tex": tables.latex(groups) + suite_tables.latex(rows),
    }
    for name, text in texts.items():
        (out / name).write_text(text, encoding="utf-8")
        result.files.append(out / name)
    if plots:
        result.plots = _plot_groups(groups, out / "plots", progress)
    n_failed = sum(len(g.failed_runs) for g in groups)
    if progress:
        _say(
            f"{len(runs)} runs ({len(runs) - n_failed} ok, {n_failed} not ok) in "
            f"{len(groups)} groups -> {out}/report.md, {len(result.plots)} plots"
        )
    return result


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Aggregate admittance-bench run and multirun folders into tables "
        "(mean ± std over seeds: Markdown, CSV, LaTeX) and PNG plots of the paper's Figs. 6-16.",
    )
    parser.add_argument(
        "dirs",
        nargs="+",
        metavar="DIR",
        help="run or multirun folder, searched recursively for metrics.json",
    )
    parser.add_argument(
        "--out", default="report", metavar="OUTDIR", help="output folder (default: ./report)"
    )
    parser.add_argument("--no-plots", action="store_true", help="write the tables only")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point: returns the exit code (0 done, 2 user error)."""
    try:
        args = _parser().parse_args(argv)
    except SystemExit as exit_:  # argparse has printed its usage line
        return int(exit_.code or 0)
    try:
        result = write_report(args.dirs, args.out, plots=not args.no_plots, progress=not args.quiet)
    except AdmittanceBenchError as err:
        print(f"{PROG}: error: {err}", file=sys.stderr)
        return 2
    print(suite_tables.markdown(result.rows), end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
