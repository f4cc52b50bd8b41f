"""README result tables generated from committed results files."""

#     python -m admittance_bench.report.readme_tables            # rewrite every marked table
#     python -m admittance_bench.report.readme_tables --check    # exit 1 where one differs
#     python -m admittance_bench.report.readme_tables --import RUN/rate_map.csv TARGET.csv
#
# A results file is a CSV whose first lines ``# command: ...`` say which run command wrote it
# (``--import`` copies a run folder's CSV and writes that line from the folder's
# ``.hydra/overrides.yaml``). In ``README.md``, ``experiments/*/README.md`` and the package's
# READMEs, a region
#
#     <!-- table: PATH rows=COLUMN cols=COLUMN value=COLUMN [scale=X] [mean=FMT] [std=FMT] -->
#     ...
#     <!-- /table -->
#
# is the table made from the CSV at PATH (relative to the repository): one row per value of
# ``rows``, one column per value of ``cols`` (both in order of first appearance), each cell the mean
# ± sample std (ddof = 1) of ``value`` × ``scale`` over the CSV's rows with those values (the
# seeds),
# formatted with the format specs ``mean`` and ``std`` (default ``.4g`` and ``.2g``). Values that
# are the same in every row of a cell print once, "(same for every seed)"; a single row prints its
# value; a row whose ``status`` is not ``ok`` is left out and counted. Under the table a line names
# the file, the command(s) that wrote it and the file's ``# note: ...`` lines.
#
#     <!-- table: PATH layout=wide -->
#
# is the CSV as it is, its header the table's header and each of its rows a table row, every cell
# printed as written: for a file that keeps a table's summaries (e.g. "12.2 ± 0.16", the mean ± std
# over seeds as measured) where the per-seed values of its runs were not kept.
#
# ``--collect RUN_DIR TARGET --column NAME=PATH ...`` writes such a file from a (multi)run folder:
# one row per run with its seed, status, the overrides that differ between its runs, and per
# column the value at a dotted ``metrics.json`` path; ``--append`` adds another sweep's rows.

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import re
import shlex
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from admittance_bench.errors import AdmittanceBenchError

PROG = "python -m admittance_bench.report.readme_tables"
COMMAND = "# command:"
_REGION = re.compile(r"(<!-- table: (?P<spec>[^\n]*?) -->\n)(?P<body>.*?)(<!-- /table -->)", re.S)
_KEYS = {"rows", "cols", "value", "scale", "mean", "std", "layout"}
_LAYOUTS = ("long", "wide")
NOTE = "# note:"


class ResultsError(AdmittanceBenchError):
    """A marked region or its results file is malformed: the message names which and why."""


@dataclass(frozen=True)
class Results:
    """A results file: the run command(s) that wrote it and its rows."""

    path: str
    commands: list[str]
    rows: list[dict[str, str]]
    notes: tuple[str, ...] = ()
    header: tuple[str, ...] = ()


def read_results(root: Path, path: str) -> Results:
    """The CSV at ``root / path``; raises ResultsError if it is absent or says no command."""
    file = root / path
    try:
        text = file.read_text(encoding="utf-8")
    except OSError as err:
        raise ResultsError(f"{path}: cannot be read ({err.strerror})") from None
    lines = text.splitlines()
    comments = [ln for ln in lines if ln.startswith("#")]
    commands = [ln[len(COMMAND) :].strip() for ln in comments if ln.startswith(COMMAND)]
    if not commands:
        raise ResultsError(f"{path}: no '{COMMAND} ...' line says which run wrote it")
    notes = tuple(ln[len(NOTE) :].strip() for ln in comments if ln.startswith(NOTE))
    body = "\n".join(ln for ln in lines if not ln.startswith("#"))
    reader = csv.DictReader(io.StringIO(body))
    rows = list(reader)
    return Results(path, commands, rows, notes, tuple(reader.fieldnames or ()))


def _spec(text: str, where: str) -> tuple[str, dict[str, str]]:
    words = shlex.split(text)
    if not words:
        raise ResultsError(f"{where}: a table marker names no results file")
    options = {}
    for word in words[1:]:
        key, sep, value = word.partition("=")
        if not sep or key not in _KEYS:
            raise ResultsError(
                f"{where}: {word!r} in a table marker: allowed are {', '.join(sorted(_KEYS))}"
            )
        options[key] = value
    layout = options.get("layout", "long")
    if layout not in _LAYOUTS:
        raise ResultsError(
            f"{where}: layout={layout} in a table marker: allowed are {', '.join(_LAYOUTS)}"
        )
    if layout == "wide":
        return words[0], options
    for key in ("rows", "cols", "value"):
        if key not in options:
            raise ResultsError(f"{where}: the table marker for {words[0]} needs {key}=COLUMN")
    return words[0], options


def cell(values: list[float], mean_fmt: str = ".4g", std_fmt: str = ".2g") -> str:
    """``mean ± std`` (ddof = 1); one value, or equal values, print once."""
    if not values:
        return "—"
    arr = np.asarray(values, dtype=float)
    mean = format(float(arr[0]) if np.all(arr == arr[0]) else float(np.mean(arr)), mean_fmt)
    if arr.size == 1:
        return mean
    if np.all(arr == arr[0]):
        return f"{mean} (same for every seed)"
    return f"{mean} ± {format(float(np.std(arr, ddof=1)), std_fmt)}"


def _source(results: Results, left: str = "") -> list[str]:
    """The line under a table: the file, the command(s) that wrote it, its notes."""
    commands = "; ".join(f"`{c}`" for c in results.commands)
    notes = "".join(f" {n}" for n in results.notes)
    return [
        "",
        f"*Generated by `{PROG}` from `{results.path}`, written by {commands}.{left}{notes}*",
    ]


def wide_table(results: Results, where: str = "") -> str:
    """The Markdown table of a wide results file: its header and rows, cells as written."""
    if not results.header:
        raise ResultsError(f"{where}: {results.path} has no header row")
    lines = [
        "| " + " | ".join(results.header) + " |",
        "|" + "---|" * len(results.header),
    ]
    for row in results.rows:
        if None in row or any(row[k] is None for k in results.header):
            raise ResultsError(
                f"{where}: {results.path}: a row has not {len(results.header)} cells"
            )
        lines.append("| " + " | ".join(row[k] for k in results.header) + " |")
    return "\n".join([*lines, *_source(results)]) + "\n"


def table(results: Results, options: dict[str, str], where: str = "") -> str:
    """The Markdown table of ``results`` as the marker's ``options`` ask, with its source line."""
    if options.get("layout") == "wide":
        return wide_table(results, where)
    rows_key, cols_key, value_key = options["rows"], options["cols"], options["value"]
    for key in (rows_key, cols_key, value_key):
        if results.rows and key not in results.rows[0]:
            have = ", ".join(results.rows[0])
            raise ResultsError(f"{where}: {results.path} has no column {key!r} (it has {have})")
    mean_fmt, std_fmt = options.get("mean", ".4g"), options.get("std", ".2g")
    try:
        scale = float(options.get("scale", "1"))
        format(1.0, mean_fmt), format(1.0, std_fmt)
        cells: dict[tuple[str, str], list[float]] = {}
        not_ok = [r for r in results.rows if r.get("status", "ok") != "ok"]
        for line in results.rows:
            if line.get("status", "ok") != "ok":  # never averaged: counted under the table
                continue
            value = float(line[value_key]) if line[value_key] != "" else math.nan
            cells.setdefault((line[rows_key], line[cols_key]), []).append(scale * value)
    except ValueError as err:
        raise ResultsError(f"{where}: the table of {results.path}: {err}") from None
    names = list(dict.fromkeys(r for r, _ in cells))
    columns = list(dict.fromkeys(c for _, c in cells))
    lines = [
        "| " + " | ".join([rows_key, *columns]) + " |",
        "|" + "---|" * (len(columns) + 1),
    ]
    for name in names:
        row = [cell(cells.get((name, c), []), mean_fmt, std_fmt) for c in columns]
        lines.append("| " + " | ".join([name, *row]) + " |")
    left = f" {len(not_ok)} runs not ok are left out." if not_ok else ""
    lines += _source(results, left)
    return "\n".join(lines) + "\n"


def readmes(root: Path) -> list[Path]:
    """The READMEs whose tables are generated: the top one, experiments' and the package's."""
    found = [root / "README.md", *sorted((root / "experiments").glob("*/README.md"))]
    found += sorted((root / "admittance_bench").glob("**/README.md"))
    return [p for p in found if p.is_file()]


def regions(text: str) -> Iterator[re.Match[str]]:
    return _REGION.finditer(text)


def render(text: str, root: Path, where: str) -> str:
    """``text`` with every marked region's body replaced by its generated table."""

    def fill(match: re.Match[str]) -> str:
        path, options = _spec(match["spec"], where)
        generated = table(read_results(root, path), options, where)
        return match.group(1) + generated + match.group(4)

    return _REGION.sub(fill, text)


def differences(root: Path) -> list[str]:
    """The READMEs (relative paths) whose marked tables differ from what their files make."""
    out = []
    for readme in readmes(root):
        text = readme.read_text(encoding="utf-8")
        where = str(readme.relative_to(root))
        if render(text, root, where) != text:
            out.append(where)
    return out


def write(root: Path) -> list[str]:
    """Rewrite every README whose marked tables differ; return the ones rewritten."""
    changed = differences(root)
    for where in changed:
        readme = root / where
        readme.write_text(render(readme.read_text(encoding="utf-8"), root, where), "utf-8")
    return changed


def run_command(run_dir: Path) -> str:
    """``admittance-bench OVERRIDES`` of a run folder, from its ``.hydra/overrides.yaml``."""
    try:
        overrides = yaml.safe_load((run_dir / ".hydra" / "overrides.yaml").read_text("utf-8"))
    except (OSError, yaml.YAMLError):
        raise ResultsError(f"{run_dir}: no readable .hydra/overrides.yaml") from None
    if not isinstance(overrides, list):
        raise ResultsError(f"{run_dir}/.hydra/overrides.yaml is not a list of overrides")
    return " ".join(["admittance-bench", *(shlex.quote(str(o)) for o in overrides)])


def import_results(source: Path, target: Path) -> str:
    """Copy a run folder's CSV to ``target`` with the command that wrote it first."""
    try:
        body = source.read_text(encoding="utf-8")
    except OSError as err:
        raise ResultsError(f"{source}: cannot be read ({err.strerror})") from None
    command = run_command(source.parent)
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(f"{COMMAND} {command}\n{body}", encoding="utf-8")
    return command


def sweep_command(folder: Path) -> str:
    """The command that made a run folder, or a multirun folder (its ``multirun.yaml``)."""
    multirun = folder / "multirun.yaml"
    if not multirun.is_file():
        return run_command(folder)
    try:
        task = yaml.safe_load(multirun.read_text("utf-8"))["hydra"]["overrides"]["task"]
    except (OSError, yaml.YAMLError, KeyError, TypeError):
        raise ResultsError(f"{multirun}: no hydra.overrides.task") from None
    return " ".join(["admittance-bench", "-m", *(shlex.quote(str(o)) for o in task)])


def _lookup(metrics: Any, path: str) -> Any:
    node = metrics
    for part in path.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def collect(
    folder: Path, target: Path, columns: dict[str, list[str]], constants: dict[str, str],
    append: bool = False,
) -> str:  # fmt: skip
    """One CSV row per run folder under ``folder``: ``seed``, ``status``, the overrides whose
    values differ between the runs, ``constants``, and per column of ``columns`` the first of its
    dotted ``metrics.json`` paths that a run has. ``append`` adds the rows (and the command) to
    an existing file with the same columns. Returns the command recorded."""
    from admittance_bench.report import sweep
    from admittance_bench.report.runs import find_run_folders

    command = sweep_command(folder)
    runs = []
    for run in find_run_folders(folder):
        try:
            metrics = json.loads((run / "metrics.json").read_text("utf-8"))
        except (OSError, ValueError):
            metrics = {"status": "missing"}
        overrides = yaml.safe_load((run / ".hydra" / "overrides.yaml").read_text("utf-8"))
        runs.append((metrics, [str(o) for o in overrides or []]))
    keys = sweep.swept_keys([o for _, o in runs])
    rows = []
    for metrics, overrides in runs:
        row = {"seed": str(metrics.get("seed", "")), "status": str(metrics.get("status", ""))}
        row |= {
            o.split("=", 1)[0]: o.split("=", 1)[1] for o in overrides if o.split("=")[0] in keys
        }
        row |= constants
        for name, paths in columns.items():
            value = next((v for v in (_lookup(metrics, p) for p in paths) if v is not None), "")
            row[name] = repr(value) if isinstance(value, float) else str(value)
        rows.append(row)
    header = list(dict.fromkeys(k for r in rows for k in r))
    buf = io.StringIO()
    writer = csv.DictWriter(buf, header, lineterminator="\n", restval="")
    writer.writeheader()
    writer.writerows(rows)
    table_lines = buf.getvalue().splitlines()
    comments, data = [], table_lines[1:]
    if append and target.is_file():
        old = target.read_text("utf-8").splitlines()
        comments = [ln for ln in old if ln.startswith("#")]
        previous = [ln for ln in old if not ln.startswith("#")]
        if previous and previous[0] != table_lines[0]:
            raise ResultsError(f"{target}: its columns {previous[0]} are not {table_lines[0]}")
        data = previous[1:] + data
    lines = [*comments, f"{COMMAND} {command}", table_lines[0], *data]
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return command


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n")[0])
    parser.add_argument("--check", action="store_true", help="exit 1 where a table differs")
    parser.add_argument("--root", default=".", help="the repository (default: .)")
    parser.add_argument(
        "--import", dest="imports", nargs=2, metavar=("RUN_CSV", "TARGET"),
        help="copy a run folder's CSV into the repository, its command first",
    )  # fmt: skip
    parser.add_argument(
        "--collect", nargs=2, metavar=("RUN_DIR", "TARGET"),
        help="one row per run under RUN_DIR (a multirun folder) into TARGET",
    )  # fmt: skip
    parser.add_argument(
        "--column", action="append", default=[], metavar="NAME=PATH[|PATH]",
        help="--collect: a column from the first dotted metrics.json path a run has",
    )  # fmt: skip
    parser.add_argument(
        "--set", action="append", default=[], metavar="NAME=VALUE",
        help="--collect: a column with one value for every row",
    )  # fmt: skip
    parser.add_argument("--append", action="store_true", help="--collect: add to TARGET")
    args = parser.parse_args(argv)
    root = Path(args.root)
    try:
        if args.collect:
            columns = dict(_pair(c, "--column") for c in args.column)
            command = collect(
                Path(args.collect[0]), root / args.collect[1],
                {k: v.split("|") for k, v in columns.items()},
                dict(_pair(c, "--set") for c in args.set), args.append,
            )  # fmt: skip
            print(f"{args.collect[1]}: written by {command}")
        if args.imports:
            command = import_results(Path(args.imports[0]), root / args.imports[1])
            print(f"{args.imports[1]}: written by {command}")
        if args.check:
            stale = differences(root)
            for where in stale:
                print(f"{PROG}: {where}: a table differs from its results file", file=sys.stderr)
            return 1 if stale else 0
        for where in write(root):
            print(f"rewrote {where}")
    except AdmittanceBenchError as err:
        print(f"{PROG}: error: {err}", file=sys.stderr)
        return 2
    return 0


def _pair(text: str, option: str) -> tuple[str, str]:
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise ResultsError(f"{option} {text!r}: allowed is NAME=VALUE")
    return name, value


if __name__ == "__main__":
    sys.exit(main())
