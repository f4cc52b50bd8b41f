"""Two or more runs side by side in one recording."""

# ``record_comparison(path, {"a": episode_a, "b": episode_b})`` prefixes every series of each run
# with its name (``/a/tracking/prbfnn/q/right_s1``, ``/b/...``) and writes one recording whose
# default blueprint puts each run's views beside the other's, and overlays the runs in the shared
# views (approximation error, nodes, force, gain norms). The 3D view is left out (two robots would
# overlap); open each run's own ``recording.rrd`` for it.
#
# From the command line, on run directories holding ``trajectories.npz``::
#
#     python -m admittance_bench.record.compare RUN_A RUN_B [-o compare.rrd]
#     rerun compare.rrd
#
# A run folder whose ``trajectories.npz`` cannot be read is named with the reason and left out; an
# output that cannot be written, or no readable run, is one line on stderr and exit code 2.

from __future__ import annotations

import argparse
import os
import sys
import zipfile
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from admittance_bench.episode import FILENAME, load
from admittance_bench.errors import AdmittanceBenchError, ConfigError
from admittance_bench.outputs import check_writable, check_writable_file
from admittance_bench.record.layout import ROBOT_GROUP, RecordingError
from admittance_bench.record.recorder import record_episode


def merge_runs(runs: Mapping[str, Mapping[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """One episode with every run's series under ``<run name>/``, body poses left out."""
    merged: dict[str, np.ndarray] = {}
    for name, episode in runs.items():
        if not name or "/" in name:
            raise RecordingError(f"run name: {name!r}, expected a non-empty name without '/'")
        for key, values in episode.items():
            if not key.startswith(ROBOT_GROUP + "/"):
                merged[f"{name}/{key}"] = values
    return merged


def record_comparison(
    path: str | os.PathLike[str],
    runs: Mapping[str, Mapping[str, np.ndarray]],
    *,
    tested_joint: str = "right_s1",
) -> Path:
    """Write the runs side by side to ``path`` (a .rrd file or a directory); return its path."""
    return record_episode(
        path, merge_runs(runs), None, recording_name="compare: " + ", ".join(runs),
        tested_joint=tested_joint,
    )  # fmt: skip


PROG = "python -m admittance_bench.record.compare"


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Record two or more runs side by side in one Rerun recording (every series "
        "of each run under its folder's name; open it with `rerun FILE`).",
    )
    parser.add_argument(
        "runs", nargs="+", type=Path, metavar="RUN",
        help=f"run folder holding {FILENAME} (a folder that cannot be read is named and left out)",
    )  # fmt: skip
    parser.add_argument(
        "-o", "--output", type=Path, default=Path("compare.rrd"), metavar="FILE",
        help="the recording to write: a .rrd file, or a folder for recording.rrd in it "
        "(default: ./compare.rrd; an existing file is replaced)",
    )  # fmt: skip
    return parser


def _say(message: str) -> None:
    print(f"{PROG}: {message}", file=sys.stderr, flush=True)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: returns the exit code (0 written, 2 user error: one line on stderr)."""
    try:
        args = _parser().parse_args(argv)
    except SystemExit as exit_:  # argparse has printed its usage line
        return int(exit_.code or 0)
    try:
        output = args.output
        if output.suffix == ".rrd" or not output.is_dir():
            if output.suffix != ".rrd":
                raise ConfigError(
                    f"-o={output} is invalid: allowed is a .rrd file or an existing folder"
                )
            check_writable_file("-o", output)
        else:
            check_writable("-o", output)
        names = [p.resolve().name for p in args.runs]
        if len(set(names)) != len(names):  # same folder name in different places: number them
            names = [f"run{i}_{n}" for i, n in enumerate(names)]
        episodes = {}
        for name, folder in zip(names, args.runs, strict=True):
            try:
                episodes[name] = load(folder)
            except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError) as err:
                why = " ".join(str(err).split()) or type(err).__name__
                _say(f"{folder}: {FILENAME} cannot be read ({why}); left out")
        if not episodes:
            given = " ".join(str(p) for p in args.runs)
            raise ConfigError(f"RUN={given} is invalid: allowed is run folders holding {FILENAME}")
        output.parent.mkdir(parents=True, exist_ok=True)  # checked above: it can be made
        out = record_comparison(output, episodes)
    except AdmittanceBenchError as err:
        _say(f"error: {err}")
        return 2
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
