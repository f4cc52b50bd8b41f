"""Writing an episode to ``recording.rrd`` in one go, with the columnar API, atomically.

``record_episode`` sends every series of an ``Episode`` with ``rr.send_columns`` (one call per plot
line or body, never one ``rr.log`` per step) on the ``sim_time`` timeline [s], adds the 3D scene
when a MuJoCo model is given, embeds the default blueprint, and writes to a temp file that is
renamed onto ``recording.rrd`` only once Rerun has flushed and closed it, so no half-written
recording is ever left behind.

A run that stops early (interrupted, diverged) records ``layout.truncate(episode, t_stop)``.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

import numpy as np
import rerun as rr

from admittance_bench.errors import invalid
from admittance_bench.record import geometry, scene3d, task3d
from admittance_bench.record.blueprint import build
from admittance_bench.record.layout import (
    ROBOT_GROUP,
    RecordingError,
    group_series,
    group_time,
    groups,
    pose_groups,
    robot_of,
    robot_root,
    scalar_series,
)
from admittance_bench.record.saving import saved_recording

if TYPE_CHECKING:
    import mujoco

FILENAME = "recording.rrd"
APPLICATION_ID = "admittance-bench"


@dataclass(frozen=True)
class ContactView:
    """How the compliant surface is drawn.

    ``site``: name of the surface site (None: the first site whose name contains "surface");
    ``direction``: the world axis the force series are signed along (None: into the surface,
    minus the site's z axis); the force arrow at the hand is force x direction x ``force_scale``
    [m/N] (None: the largest force drawn 0.25 m long), i.e. the force on the hand.
    """

    site: str | None = None
    direction: tuple[float, float, float] | None = None
    force_scale: float | None = None


def _target(path: str | os.PathLike[str]) -> Path:
    """``path`` if it ends in .rrd, else ``path/recording.rrd`` (the directory must exist)."""
    path = Path(path)
    if path.suffix == ".rrd":
        if not path.parent.is_dir():
            raise RecordingError(f"recording path: directory {str(path.parent)!r} does not exist")
        return path
    if not path.is_dir():
        raise RecordingError(
            f"recording path: {str(path)!r} is neither a .rrd file nor a directory"
        )
    return path / FILENAME


def _log_scalars(
    rec: rr.RecordingStream, episode: Mapping[str, np.ndarray], rate_hz: float | None
) -> None:
    # one timeline and one subsampling per group: its lines share the time array
    timelines: dict[int, tuple[rr.TimeColumn, np.ndarray]] = {}
    for line in scalar_series(episode):
        if id(line.time) not in timelines:
            idx = scene3d.subsample_indices(line.time, rate_hz)
            timelines[id(line.time)] = (scene3d.sim_time(line.time[idx]), idx)
        timeline, idx = timelines[id(line.time)]
        rec.send_columns(
            line.entity,
            indexes=[timeline],
            columns=rr.Scalars.columns(scalars=line.values[idx]),
        )
        rec.log(line.entity, rr.SeriesLines(names=line.label), static=True)


def _log_marks(rec: rr.RecordingStream, marks: Mapping[str, tuple[np.ndarray, np.ndarray]]) -> None:
    """The spike marks of the layout's views: points on the edge of a view's range."""
    for entity, (time, values) in marks.items():
        rec.send_columns(
            entity, indexes=[scene3d.sim_time(time)], columns=rr.Scalars.columns(scalars=values)
        )


def _poses(
    episode: Mapping[str, np.ndarray], group: str, nbody: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(time (T,), xpos (T, nbody, 3), xquat (T, nbody, 4)) of a group that carries body poses."""
    time = group_time(episode, group)
    xpos = np.asarray(episode[f"{group}/xpos"], np.float64)
    xquat = np.asarray(episode[f"{group}/xquat"], np.float64)
    for name, arr, width in (("xpos", xpos, 3), ("xquat", xquat, 4)):
        if arr.shape != (time.shape[0], nbody, width):
            raise RecordingError(
                f"{group}/{name}: shape {arr.shape}, expected {(time.shape[0], nbody, width)}"
                " (T, model.nbody, ...)"
            )
    return time, xpos, xquat


def _log_scene(
    rec: rr.RecordingStream,
    episode: Mapping[str, np.ndarray],
    model: mujoco.MjModel,
    rate_hz: float | None,
    contact: ContactView,
) -> None:
    names = geometry.body_names(model)
    geoms = geometry.model_geoms(model)
    robots = pose_groups(episode)
    for group in robots:
        time, xpos, xquat = _poses(episode, group, model.nbody)
        idx = scene3d.subsample_indices(time, rate_hz)
        root = robot_root(group)
        scene3d.log_geometry(rec, names, geoms, root)
        scene3d.log_body_poses(rec, names, time[idx], xpos[idx], xquat[idx], root)
    unposed = [
        g for g in groups(episode) if robot_of(episode, g) is None and f"{g}/stiffness" in episode
    ]
    if ROBOT_GROUP not in robots and (unposed or not robots):
        # the model at its reference pose: drawn if nothing moves it, else only the frames on
        # which the surfaces of groups without poses of their own sit
        scene3d.log_static_body_poses(rec, names, *geometry.reference_poses(model))
        if not robots:
            scene3d.log_geometry(rec, names, geoms)
    site = geometry.find_surface_site(model, contact.site)
    if site is None:
        return
    surface = geometry.surface_from_site(
        model, site, None if contact.direction is None else np.asarray(contact.direction)
    )
    arrows = 0
    for group in groups(episode):
        series = group_series(episode, group)
        controller = group.replace("/", "_")
        time = group_time(episode, group)
        idx = scene3d.subsample_indices(time, rate_hz)
        if task3d.has_task_surface(series):  # press3d, wipe: the surface, path, force vectors
            _log_task(rec, controller, time[idx], series, idx, surface, contact, arrows)
            arrows += 1
            continue
        if "stiffness" in series:
            robot = robot_of(episode, group)
            root = robot_root(robot) if robot is not None else robot_root(ROBOT_GROUP)
            scene3d.log_surface(
                rec, names, controller, surface, time[idx], series["stiffness"][idx], root
            )
        force = "force_N" if "force_N" in series else "force"  # [N]
        if force in series and "hand_pos" in series:
            scene3d.log_force_arrow(
                rec, controller, surface.direction, time[idx], series[force][idx],
                series["hand_pos"][idx], contact.force_scale, colour_index=arrows,
            )  # fmt: skip
            arrows += 1


def _log_task(
    rec: rr.RecordingStream, controller: str, time: np.ndarray,
    series: Mapping[str, np.ndarray], idx: np.ndarray, surface: geometry.Surface,
    contact: ContactView, colour: int,
) -> None:  # fmt: skip
    """One stack of a seven-joint task (``task3d``), at the samples ``idx``."""
    at = {name: np.asarray(values)[idx] for name, values in series.items()}
    task3d.log_task_surface(
        rec, controller, time, at["surface_pos"], at["surface_normal"], at.get("stiffness"),
        surface.half_sizes,
    )  # fmt: skip
    if "path_ref" in at:
        task3d.log_path(rec, controller, time, at["path_ref"], at.get("hand_pos"), colour)
    vectors = {name: at[name] for name in task3d.FORCE_SERIES if name in at}
    if vectors and "hand_pos" in at:
        # one scale over the whole episode (not the subsampled one): the peak is drawn 0.25 m
        full = [np.asarray(series[name]) for name in vectors]
        scale = contact.force_scale or task3d.vector_scale(*full)
        task3d.log_force_vectors(rec, controller, time, at["hand_pos"], vectors, scale, colour)


def record_episode(
    path: str | os.PathLike[str],
    episode: Mapping[str, np.ndarray],
    model: mujoco.MjModel | None = None,
    *,
    application_id: str = APPLICATION_ID,
    recording_name: str | None = None,
    pose_rate_hz: float | None = 50.0,
    plot_rate_hz: float | None = None,
    contact: ContactView | None = None,
    tested_joint: str = "right_s1",
    experiment: str | None = None,
) -> Path:
    """Write ``episode`` (and the 3D scene of ``model``) to a Rerun recording; return its path.

    ``path``: a run directory (the file is ``recording.rrd`` in it) or a ``.rrd`` file path.
    ``recording_name``: shown in the viewer (default: the run directory's name).
    ``pose_rate_hz`` [Hz]: rate of the 3D view (None: every sample); ``plot_rate_hz`` [Hz]: rate
    of the scalar plots (None, the default: every sample; a lower rate makes smaller files for
    sweeps). ``experiment``: the layout it opens on (``blueprint.LAYOUTS``; None: every tab).
    Raises RecordingError (a ValueError) naming the series if the episode is malformed; then no
    file is written.
    """
    for key, rate in (("pose_rate_hz", pose_rate_hz), ("plot_rate_hz", plot_rate_hz)):
        if rate is not None and not (isinstance(rate, (int, float)) and 0 < rate < float("inf")):
            raise invalid(f"recorder.{key}", rate, "a rate > 0 [Hz] or None")
    target = _target(path)
    scalar_series(episode)  # validates every series before anything is written
    blueprint, marks = build(
        episode, experiment, tested_joint=tested_joint, scene=model is not None
    )
    strict = rr.strict_mode()
    rr.set_strict_mode(True)  # a bad array raises here instead of a warning and a gap in the file
    try:
        with saved_recording(target, blueprint, application_id, recording_name) as rec:
            _log_scalars(rec, episode, plot_rate_hz)
            _log_marks(rec, marks)
            if model is not None:
                _log_scene(rec, episode, model, pose_rate_hz, contact or ContactView())
    finally:
        rr.set_strict_mode(strict)
    return target


class Recorder(Protocol):
    """What a run calls once at its end (or at interruption, with the truncated episode)."""

    def record(
        self, run_dir: str | os.PathLike[str], episode: Mapping[str, np.ndarray],
        model: mujoco.MjModel | None = None,
    ) -> Path | None: ...  # fmt: skip


@dataclass(frozen=True)
class RerunRecorder:
    """``recorder=rerun``: writes ``recording.rrd`` in the run directory."""

    application_id: str = APPLICATION_ID
    pose_rate_hz: float | None = 50.0
    plot_rate_hz: float | None = None
    contact: ContactView = ContactView()
    tested_joint: str = "right_s1"

    def record(
        self, run_dir: str | os.PathLike[str], episode: Mapping[str, np.ndarray],
        model: mujoco.MjModel | None = None,
    ) -> Path:  # fmt: skip
        return record_episode(
            run_dir, episode, model, application_id=self.application_id,
            pose_rate_hz=self.pose_rate_hz, plot_rate_hz=self.plot_rate_hz,
            contact=self.contact, tested_joint=self.tested_joint,
        )  # fmt: skip


@dataclass(frozen=True)
class NullRecorder:
    """``recorder=off``: records nothing and writes no file."""

    def record(
        self, run_dir: str | os.PathLike[str], episode: Mapping[str, np.ndarray],
        model: mujoco.MjModel | None = None,
    ) -> None:  # fmt: skip
        return None


RECORDERS = {"rerun": RerunRecorder, "off": NullRecorder}


def make_recorder(name: str, **options: object) -> RerunRecorder | NullRecorder:
    """The recorder of config group ``recorder`` (``rerun`` or ``off``) with its options."""
    if name not in RECORDERS:
        raise invalid("recorder", name, f"one of {sorted(RECORDERS)}")
    if name == "off" and options:
        raise invalid("recorder", "off", "no options with recorder=off", f"got {sorted(options)}")
    contact = options.get("contact")
    if isinstance(contact, Mapping):  # from a config file: a mapping of ContactView fields
        try:
            direction = contact.get("direction")
            fields = {**contact, "direction": None if direction is None else tuple(direction)}
            options = {**options, "contact": ContactView(**fields)}
        except TypeError as exc:
            allowed = sorted(ContactView.__dataclass_fields__)
            raise invalid(
                "recorder.contact", dict(contact), f"fields among {allowed}", "unknown fields"
            ) from exc
    try:
        return RECORDERS[name](**options)
    except TypeError as exc:
        allowed = sorted(RerunRecorder.__dataclass_fields__)
        raise invalid(
            "recorder", sorted(options), f"options among {allowed}", "unknown option"
        ) from exc
