"""Two or more runs side by side in one recording.

``record_comparison(path, {"a": episode_a, "b": episode_b})`` prefixes every series of each run
with its name (``/a/tracking/prbfnn/q/right_s1``, ``/b/...``) and writes one recording whose
default blueprint puts each run's views beside the other's, and overlays the runs in the shared
views (approximation error, nodes, force, gain norms). The 3D view is left out (two robots would
overlap); open each run's own ``recording.rrd`` for it.

From the command line, on run directories holding ``trajectories.npz``::

    python -m admittance_bench.record.compare RUN_A RUN_B [-o compare.rrd]
    rerun compare.rrd
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from admittance_bench.episode import load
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


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="Record runs side by side for the Rerun viewer.")
    parser.add_argument("runs", nargs="+", type=Path, help="run directories (trajectories.npz)")
    parser.add_argument("-o", "--output", type=Path, default=Path("compare.rrd"))
    args = parser.parse_args(argv)
    names = [p.resolve().name for p in args.runs]
    if len(set(names)) != len(names):  # same folder name in different places: number them
        names = [f"run{i}_{n}" for i, n in enumerate(names)]
    out = record_comparison(
        args.output, {n: load(p) for n, p in zip(names, args.runs, strict=True)}
    )
    print(out)


if __name__ == "__main__":
    main()
