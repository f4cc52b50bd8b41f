"""The 3D drawings of the seven-joint tasks (``press3d``, ``wipe``), from their series."""

# A group (one stack, e.g. ``wipe/critic+prbfnn``) that holds these series gets, under ``/world``
# (world frame, z up, [m]; ``<c>`` the group with ``/`` as ``_``):
#
# - ``/world/surfaces/<c>``: the surface at its pose over time, from ``surface_pos`` (T, 3) [m] and
#   ``surface_normal`` (T, 3) (outward): a Transform3D per sample (the frame's z-axis the normal,
#   the shortest rotation from world z) and a solid box behind the surface plane, coloured by
#   ``stiffness`` (T,) [N/m] on viridis over the episode's range (softest purple, stiffest yellow);
# - ``/world/path/<c>/reference``: the path reference ``path_ref`` (T, 3) [m] as one line strip
#   (static), ``/world/path/<c>/hand`` the hand's trace ``hand_pos`` (T, 3) beside it (static), and
#   ``/world/path/<c>/target``: the current reference point over time;
# - ``/world/contact/<c>/normal_force`` and ``/world/contact/<c>/friction_force``: arrows at
#   ``hand_pos`` of ``force_vec_N`` (T, 3) [N] (the normal force on the hand) and
#   ``friction_vec_N`` (T, 3) [N] (the tangential friction on it), both on one scale [m/N] so their
#   lengths compare: the largest of either drawn 0.25 m long unless a scale is given.

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import rerun as rr

from admittance_bench.record.scene3d import (
    ARROW_COLOURS,
    ARROW_MAX_LENGTH,
    colormap,
    part,
    sim_time,
)

SURFACES = "/world/surfaces"
PATHS = "/world/path"
CONTACT = "/world/contact"
SURFACE_SERIES = ("surface_pos", "surface_normal")
FORCE_SERIES = ("force_vec_N", "friction_vec_N")
PATH_COLOUR = (120, 120, 120, 255)  # the reference: grey; the hand's trace: the stack's colour


def has_task_surface(series: Mapping[str, np.ndarray]) -> bool:
    """Whether a group carries its surface's pose (then it is drawn here, not on the model)."""
    return all(name in series for name in SURFACE_SERIES)


def z_to_normal_xyzw(normal: np.ndarray) -> np.ndarray:
    """Unit quaternions (x, y, z, w) (T, 4) of the shortest rotation taking world z to each unit
    ``normal`` (T, 3); a normal along −z turns by π about x."""
    n = np.asarray(normal, dtype=np.float64)
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    # q = (z × n, 1 + z · n), normalized: half the angle between z and n
    q = np.stack([-n[:, 1], n[:, 0], np.zeros(len(n)), 1.0 + n[:, 2]], axis=1)
    flipped = q[:, 3] < 1e-9
    q[flipped] = [1.0, 0.0, 0.0, 0.0]
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def log_task_surface(
    rec: rr.RecordingStream,
    controller: str,
    time: np.ndarray,  # (T,) [s]
    surface_pos: np.ndarray,  # (T, 3) [m]
    surface_normal: np.ndarray,  # (T, 3) outward
    stiffness: np.ndarray | None,  # (T,) [N/m]
    half_sizes: np.ndarray,  # (3,) [m]
) -> None:
    """The surface box at its pose over time, coloured by the stiffness if given."""
    path = f"{SURFACES}/{part(controller)}"
    behind = [0.0, 0.0, -float(half_sizes[2])]  # the front face is the surface plane
    rec.log(
        path,
        rr.Boxes3D(
            half_sizes=[half_sizes], centers=[behind], fill_mode=rr.components.FillMode.Solid
        ),
        static=True,
    )
    index = [sim_time(time)]
    rec.send_columns(
        path,
        indexes=index,
        columns=rr.Transform3D.columns(
            translation=np.asarray(surface_pos, np.float64),
            quaternion=z_to_normal_xyzw(surface_normal),
        ),
    )
    if stiffness is not None:
        rec.send_columns(
            path, indexes=index, columns=rr.Boxes3D.columns(colors=colormap(stiffness))
        )


def log_path(
    rec: rr.RecordingStream,
    controller: str,
    time: np.ndarray,  # (T,) [s]
    path_ref: np.ndarray,  # (T, 3) [m]
    hand_pos: np.ndarray | None,  # (T, 3) [m]
    colour_index: int = 0,
) -> None:
    """The path reference and the hand's trace as line strips, the current target as a point."""
    root = f"{PATHS}/{part(controller)}"
    ref = np.asarray(path_ref, np.float64)
    rec.log(f"{root}/reference", rr.LineStrips3D([ref], colors=[PATH_COLOUR]), static=True)
    if hand_pos is not None:
        colour = (*ARROW_COLOURS[colour_index % len(ARROW_COLOURS)], 255)
        trace = np.asarray(hand_pos, np.float64)
        rec.log(f"{root}/hand", rr.LineStrips3D([trace], colors=[colour]), static=True)
    rec.log(f"{root}/target", rr.Points3D.from_fields(colors=[PATH_COLOUR], radii=[0.008]),
            static=True)  # fmt: skip
    rec.send_columns(
        f"{root}/target", indexes=[sim_time(time)], columns=rr.Points3D.columns(positions=ref)
    )


def vector_scale(*vectors: np.ndarray) -> float:
    """[m/N] drawing the longest finite vector of any of ``vectors`` (T, 3) ARROW_MAX_LENGTH long
    (1 if all are zero)."""
    norms = np.concatenate([np.linalg.norm(np.asarray(v, np.float64), axis=1) for v in vectors])
    finite = norms[np.isfinite(norms)]
    peak = float(finite.max()) if finite.size else 0.0
    return ARROW_MAX_LENGTH / peak if peak > 0 else 1.0


def _lighter(colour: tuple[int, int, int]) -> tuple[int, int, int, int]:
    r, g, b = (int(round(c + 0.5 * (255 - c))) for c in colour)
    return (r, g, b, 255)


def log_force_vectors(
    rec: rr.RecordingStream,
    controller: str,
    time: np.ndarray,  # (T,) [s]
    hand_pos: np.ndarray,  # (T, 3) [m]
    vectors: Mapping[str, np.ndarray],  # force_vec_N and/or friction_vec_N, (T, 3) [N]
    scale: float | None = None,  # [m/N]
    colour_index: int = 0,
) -> float:
    """The normal and the friction force on the hand as arrows at the hand; returns the scale."""
    scale = vector_scale(*vectors.values()) if scale is None else scale
    base = ARROW_COLOURS[colour_index % len(ARROW_COLOURS)]
    for name, entity, colour in (
        ("force_vec_N", "normal_force", (*base, 255)),
        ("friction_vec_N", "friction_force", _lighter(base)),
    ):
        if name not in vectors:
            continue
        path = f"{CONTACT}/{part(controller)}/{entity}"
        rec.log(path, rr.Arrows3D.from_fields(colors=[colour]), static=True)
        rec.send_columns(
            path,
            indexes=[sim_time(time)],
            columns=rr.Arrows3D.columns(
                origins=np.asarray(hand_pos, np.float64),
                vectors=np.asarray(vectors[name], np.float64) * scale,
            ),
        )
    return scale
