"""The episode record every experiment produces: named time series (``trajectories.npz``)."""

# An ``Episode`` is a flat mapping from slash-separated series names to numpy arrays, with the
# first axis of every series being time. Each group of series (e.g. ``tracking/prbfnn``) has its own
# time axis stored under ``<group>/time`` [s]. The recorder (Rerun) and the report (tables, plots)
# read only this, so both work from arrays, after the fact, and never from the simulator.
#
# Series names used by the experiments (``<c>`` is a controller name):
#
# - ``tracking/<c>/time`` (T,), ``q`` (T, 7), ``q_d`` (T, 7) [rad] of the arm; ``joint_error`` (T,)
#   [rad] = q_d - q of the tested joint; ``F`` (T,) true and ``F_hat`` (T,) approximated
#   feedforward of the tested joint [N m]; ``weights`` (T, W) a subset of NN weights; ``nodes`` (T,)
#   active node count.
# - ``admittance/<c>/time`` (K,), ``x`` (K,), ``x_d`` (K,), ``x_r`` (K,) [m]; ``force`` (K,) [N];
#   ``gain`` (K, 2) admittance gain iota; ``gain_lqr`` (K, 2) the LQR gain of the same step.
# - ``full_stack/<c>/...``: the union of the above plus ``q_r`` (T, 7), ``stiffness`` (T,),
#   ``damping`` (T,), ``hand_pos`` (T, 3).
# - ``<group>/robot/time`` (T,), ``<group>/robot/xpos`` (T, nbody, 3), ``<group>/robot/xquat``
#   (T, nbody, 4): the body poses of each stack's robot for the 3D view (optional; ``robot/*``, one
#   robot for the whole episode, is read too).
# - ``<group>/greedy_force`` (or ``greedy_force_N``), ``oracle_force`` (``oracle_force_N``) [N],
#   ``greedy_x_r`` [m]: the replays the metrics score, the learned gains without exploration and
#   the LQR gains, on the environment model.

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator, Mapping
from pathlib import Path

import numpy as np

Episode = dict[str, np.ndarray]

FILENAME = "trajectories.npz"


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def groups(episode: Mapping[str, np.ndarray]) -> list[str]:
    """The series groups of an episode: every prefix that has a ``<group>/time`` series."""
    return sorted(name[: -len("/time")] for name in episode if name.endswith("/time"))


def series(episode: Mapping[str, np.ndarray], group: str) -> Iterator[tuple[str, np.ndarray]]:
    """(short name, array) of every series in ``group`` except its time axis."""
    prefix = group + "/"
    for name, values in episode.items():
        rest = name[len(prefix) :]
        if name.startswith(prefix) and "/" not in rest and rest != "time":
            yield rest, values


def save(episode: Mapping[str, np.ndarray], run_dir: str | Path) -> Path:
    """Write ``trajectories.npz`` atomically (temp file + rename) and return its path."""
    run_dir = Path(run_dir)
    target = run_dir / FILENAME
    fd, tmp = tempfile.mkstemp(dir=run_dir, prefix=".trajectories.", suffix=".npz")
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez_compressed(fh, **{k: np.asarray(v) for k, v in episode.items()})  # type: ignore[arg-type]
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target


def load(run_dir: str | Path) -> Episode:
    """Read a run folder's ``trajectories.npz`` into an ``Episode``."""
    with np.load(Path(run_dir) / FILENAME) as data:
        return {name: data[name] for name in data.files}
