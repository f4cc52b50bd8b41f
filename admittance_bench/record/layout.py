"""From an ``Episode`` to the recording's scalar plots: entity paths, labels, derived series."""

# Pure numpy (Rerun only escapes entity-path parts). Every series ``<group>/<name>`` of an episode
# (see ``admittance_bench.episode``) becomes one or more ``ScalarSeries`` on the group's own
# time axis ``<group>/time`` [s]:
#
# - a series of shape (T,) is one plot line at entity ``/<group>/<name>``;
# - a series of shape (T, n) is n lines at ``/<group>/<name>/<label>``, one entity per column, so
#   that a view can show a single column (e.g. the tested joint of ``q``). Labels are the Baxter
#   right-arm joint names for the joint-space series (``q``, ``q_d``, ``q_r`` with 7 columns),
#   ``iota_x``/``iota_d`` for gains, ``x``/``y``/``z`` for the world vectors (``hand_pos``,
#   ``path_ref``, ``surface_pos``, ``surface_normal``, ``force_vec_N``, ``friction_vec_N``), else
# the
#   column index;
# - deeper series (T, a, b, ...) are flattened to columns labelled ``i_j``.
#
# Derived series, added to the recording only (never to the episode), when their inputs exist and
# the episode has no series of that name: ``approx_error`` = F - F_hat [N m] (Fig. 10),
# ``gain_norm`` = ||gain|| and ``gain_lqr_norm`` = ||gain_lqr|| (Fig. 16).
#
# Not plotted: body poses (the group ``robot``, a group's ``<group>/robot`` subgroup, and the
# series ``xpos``/``xquat`` of any group: each stack may carry its own robot's poses), and a
# group's ``force`` where it has ``force_N`` (the full loop's ``force`` is ``force_N`` over the
# force scale; plots are in N).

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass

import numpy as np
import rerun as rr

from admittance_bench.errors import AdmittanceBenchError

ROBOT_GROUP = "robot"
# a series not plotted where the group has the other one: {hidden: shown instead}
SHOWN_INSTEAD = {"force": "force_N"}
POSE_SERIES = ("xpos", "xquat")  # (T, nbody, 3) [m], (T, nbody, 4) wxyz

BAXTER_RIGHT_ARM = (
    "right_s0", "right_s1", "right_e0", "right_e1", "right_w0", "right_w1", "right_w2",
)  # fmt: skip

# Column labels by short series name, used when the column count matches.
COLUMN_LABELS: dict[str, tuple[str, ...]] = {
    "q": BAXTER_RIGHT_ARM,
    "q_d": BAXTER_RIGHT_ARM,
    "q_r": BAXTER_RIGHT_ARM,
    "gain": ("iota_x", "iota_d"),
    "gain_lqr": ("iota_x", "iota_d"),
    "hand_pos": ("x", "y", "z"),
    "path_ref": ("x", "y", "z"),
    "surface_pos": ("x", "y", "z"),
    "surface_normal": ("x", "y", "z"),
    "force_vec_N": ("x", "y", "z"),
    "friction_vec_N": ("x", "y", "z"),
}


class RecordingError(AdmittanceBenchError, ValueError):
    """An episode cannot be recorded: the message names the series, its shape, what is allowed."""


@dataclass(frozen=True)
class ScalarSeries:
    """One plot line: ``values[i]`` at ``time[i]`` [s], at ``entity``, with legend ``label``."""

    entity: str
    time: np.ndarray  # (T,) [s]
    values: np.ndarray  # (T,) float64
    label: str


def entity_path(*names: str) -> str:
    """``/a/b/c`` from names that may hold '/' separators, each part escaped for Rerun."""
    parts = [p for name in names for p in name.split("/") if p]
    return "/" + "/".join(rr.escape_entity_path_part(p) for p in parts)


def groups(episode: Mapping[str, np.ndarray]) -> list[str]:
    """Every prefix that has a ``<group>/time`` series, sorted."""
    return sorted(name[: -len("/time")] for name in episode if name.endswith("/time"))


def group_series(episode: Mapping[str, np.ndarray], group: str) -> dict[str, np.ndarray]:
    """{short name: array} of the series directly in ``group``, without its time axis."""
    prefix = group + "/"
    out = {}
    for name, values in episode.items():
        rest = name[len(prefix) :]
        if name.startswith(prefix) and rest and "/" not in rest and rest != "time":
            out[rest] = np.asarray(values)
    return out


def pose_groups(episode: Mapping[str, np.ndarray]) -> list[str]:
    """Groups that carry body poses (``xpos`` and ``xquat``), ``robot`` first."""
    found = [g for g in groups(episode) if all(f"{g}/{n}" in episode for n in POSE_SERIES)]
    return sorted(found, key=lambda g: (g != ROBOT_GROUP, g))


def robot_of(episode: Mapping[str, np.ndarray], group: str) -> str | None:
    """The pose group whose robot ``group``'s series belong to: the group itself or its
    ``<group>/robot`` subgroup if it carries poses, else ``robot`` if present, else None."""
    posed = set(pose_groups(episode))
    for candidate in (group, f"{group}/robot", ROBOT_GROUP):
        if candidate in posed:
            return candidate
    return None


def poses_of(episode: Mapping[str, np.ndarray], part: str | None) -> dict[str, np.ndarray]:
    """The episode with the body poses of ``part``'s stacks only (``<part>/<c>/robot/*``), the
    scene the recording draws: a run of several parts (``paper``) holds each part's poses, on
    different scenes. ``part`` None: the episode as it is."""
    if part is None:
        return dict(episode)
    return {k: v for k, v in episode.items() if "/robot/" not in k or k.startswith(part + "/")}


def robot_root(group: str) -> str:
    """Entity under which the bodies of ``group``'s robot sit (``/world/bodies`` for ``robot``)."""
    if group == ROBOT_GROUP:
        return "/world/bodies"
    if group.endswith("/" + ROBOT_GROUP):  # a stack's own robot: named by the stack
        group = group[: -len(ROBOT_GROUP) - 1]
    return entity_path("world", "robots", group.replace("/", "_"))


def group_time(episode: Mapping[str, np.ndarray], group: str) -> np.ndarray:
    """The time axis of ``group`` [s], checked to be 1-D and finite. (T,)"""
    time = np.asarray(episode[group + "/time"], dtype=np.float64)
    if time.ndim != 1:
        raise RecordingError(f"{group}/time: shape {time.shape}, expected (T,)")
    if not np.all(np.isfinite(time)):
        raise RecordingError(f"{group}/time: contains NaN or Inf, expected finite times [s]")
    return time


def column_labels(name: str, n_columns: int) -> tuple[str, ...]:
    """Labels of the columns of series ``name`` (see the module docstring)."""
    known = COLUMN_LABELS.get(name)
    if known is not None and len(known) == n_columns:
        return known
    return tuple(str(i) for i in range(n_columns))


def _columns(name: str, values: np.ndarray) -> Iterator[tuple[str | None, np.ndarray]]:
    """(label or None for a 1-D series, column) of a series of shape (T, ...)."""
    if values.ndim == 1:
        yield None, values
        return
    if values.ndim == 2:
        for j, label in enumerate(column_labels(name, values.shape[1])):
            yield label, values[:, j]
        return
    flat = values.reshape(values.shape[0], -1)
    for j, index in enumerate(np.ndindex(*values.shape[1:])):
        yield "_".join(str(i) for i in index), flat[:, j]


def derived_series(series: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Series computed for the plots from a group's series (module docstring), if absent."""
    out: dict[str, np.ndarray] = {}
    if "F" in series and "F_hat" in series and "approx_error" not in series:
        out["approx_error"] = np.asarray(series["F"], float) - np.asarray(series["F_hat"], float)
    for gain in ("gain", "gain_lqr"):
        if gain in series and series[gain].ndim == 2 and f"{gain}_norm" not in series:
            out[f"{gain}_norm"] = np.linalg.norm(np.asarray(series[gain], float), axis=1)
    return out


def plotted_series(
    episode: Mapping[str, np.ndarray],
) -> tuple[dict[str, dict[str, np.ndarray]], dict[str, np.ndarray]]:
    """({group: {short name: array}}, {group: time [s]}) of every plotted series (module
    docstring), derived series included, each checked to have its group's length."""
    by_group: dict[str, dict[str, np.ndarray]] = {}
    times: dict[str, np.ndarray] = {}
    for group in groups(episode):
        if group == ROBOT_GROUP or group.endswith("/" + ROBOT_GROUP):
            continue
        time = group_time(episode, group)
        series = group_series(episode, group)
        for name in POSE_SERIES:
            series.pop(name, None)
        for hidden, shown in SHOWN_INSTEAD.items():
            if shown in series:
                series.pop(hidden, None)
        for name, values in series.items():
            if values.ndim == 0 or values.shape[0] != time.shape[0]:
                raise RecordingError(
                    f"{group}/{name}: shape {values.shape}, expected first axis "
                    f"{time.shape[0]} (the length of {group}/time)"
                )
        series.update(derived_series(series))
        if series:
            by_group[group], times[group] = series, time
    return by_group, times


def scalar_series(episode: Mapping[str, np.ndarray]) -> list[ScalarSeries]:
    """Every plot line of the episode, derived series included, in a stable order."""
    lines: list[ScalarSeries] = []
    by_group, times = plotted_series(episode)
    for group, series in by_group.items():
        time = times[group]
        for name in sorted(series):
            for label, column in _columns(name, series[name]):
                entity = (
                    entity_path(group, name) if label is None else entity_path(group, name, label)
                )
                legend = f"{group} {name}" if label is None else f"{group} {name}[{label}]"
                lines.append(ScalarSeries(entity, time, np.asarray(column, np.float64), legend))
    return lines


def truncate(episode: Mapping[str, np.ndarray], t_end: float) -> dict[str, np.ndarray]:
    """The episode up to and including time ``t_end`` [s], each group cut on its own time axis.

    This is what a run interrupted (or diverged) at ``t_end`` records: every series of a group
    keeps the rows whose ``<group>/time`` is <= t_end. Series outside any group are kept as-is.
    """
    out = dict(episode)
    for group in groups(episode):
        time = np.asarray(episode[group + "/time"])
        keep = int(np.searchsorted(time, t_end, side="right"))
        prefix = group + "/"
        for name, values in episode.items():
            if name.startswith(prefix) and "/" not in name[len(prefix) :]:
                out[name] = np.asarray(values)[:keep]
    return out
