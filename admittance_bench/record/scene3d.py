"""The 3D view: the robot's geoms on its body poses, the compliant surface and the force arrow."""

# Entity layout (all under ``/world``, world frame, z up, [m]):
#
# - ``/world/bodies/<body>``: one Transform3D per body, the world pose from ``robot/xpos`` and
#   ``robot/xquat``, sent as columns on ``sim_time`` (bodies are flat siblings, not nested, because
#   MuJoCo gives world poses). A group with its own ``xpos``/``xquat`` (one robot per stack) has
#   its bodies at ``/world/robots/<group>/<body>`` instead (``/`` in the group as ``_``).
# - ``/world/bodies/<body>/<geom>``: the geom's pose in its body (static Transform3D) and its
#   primitive (static Boxes3D, Ellipsoids3D, Capsules3D, Cylinders3D or Mesh3D) in the geom's rgba.
# - ``/world/bodies/<body>/surface/<c>``: a solid box behind the surface site, on the site's body
#   (static), coloured over time by the current stiffness ``full_stack/<c>/stiffness`` on a viridis
#   map over the episode's range.
# - ``/world/contact/<c>/force``: an arrow at ``full_stack/<c>/hand_pos`` with vector
#   force x direction x scale (the force on the hand; ``direction`` is the axis the force is signed
#   along), scale [m/N] chosen so that the largest |force| is 0.25 m unless given. One colour per
#   group (red, blue, green, ...).
#
# The 3D data is subsampled to ``rate_hz`` (50 Hz by default): the viewer plays it smoothly and the
# recording stays small; the scalar plots keep every sample.

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import rerun as rr

from admittance_bench.record.geometry import Geom, Surface, wxyz_to_xyzw

BODIES = "/world/bodies"
CONTACT = "/world/contact"
ARROW_MAX_LENGTH = 0.25  # [m] drawn length of the largest force when no scale is given

# Viridis at 0, 0.25, 0.5, 0.75, 1 (matplotlib's values), interpolated linearly.
_VIRIDIS = np.array(
    [
        [0.267004, 0.004874, 0.329415],
        [0.229739, 0.322361, 0.545706],
        [0.127568, 0.566949, 0.550556],
        [0.369214, 0.788888, 0.382914],
        [0.993248, 0.906157, 0.143936],
    ]
)


def part(name: str) -> str:
    """One entity-path part, escaped (names may hold characters Rerun reserves)."""
    return rr.escape_entity_path_part(name)


def sim_time(time: np.ndarray) -> rr.TimeColumn:
    """The ``sim_time`` timeline column of ``time`` [s], rounded to the nanosecond."""
    nanos = np.round(np.asarray(time, np.float64) * 1e9).astype(np.int64)
    return rr.TimeColumn("sim_time", duration=nanos.astype("timedelta64[ns]"))


def subsample_indices(time: np.ndarray, rate_hz: float | None) -> np.ndarray:
    """Indices of ``time`` [s] at about ``rate_hz`` (all if None or coarser), last one kept. (n,)"""
    n = time.shape[0]
    if rate_hz is None or n < 2:
        return np.arange(n)
    dt = float(np.median(np.diff(time)))
    stride = max(1, int(round(1.0 / (rate_hz * dt)))) if dt > 0 else 1
    idx = np.arange(0, n, stride)
    return idx if idx[-1] == n - 1 else np.append(idx, n - 1)


def colormap(values: np.ndarray, lo: float | None = None, hi: float | None = None) -> np.ndarray:
    """Viridis RGBA (uint8) of ``values`` mapped from [lo, hi] (their range by default). (T, 4)"""
    values = np.asarray(values, dtype=np.float64)
    finite = values[np.isfinite(values)]
    if lo is None:
        lo = float(finite.min()) if finite.size else 0.0
    if hi is None:
        hi = float(finite.max()) if finite.size else 1.0
    u = np.clip((values - lo) / (hi - lo), 0.0, 1.0) if hi > lo else np.full(values.shape, 0.5)
    u = np.nan_to_num(u, nan=0.0)
    anchors = np.linspace(0.0, 1.0, len(_VIRIDIS))
    rgb = np.stack([np.interp(u, anchors, _VIRIDIS[:, c]) for c in range(3)], axis=-1)
    rgba = np.concatenate([rgb, np.ones(values.shape + (1,))], axis=-1)
    return np.round(rgba * 255).astype(np.uint8)


def _vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals of a triangle mesh. (V, 3)"""
    tri = vertices[faces]  # (F, 3, 3)
    face_n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normals = np.zeros_like(vertices, dtype=np.float64)
    for k in range(3):
        np.add.at(normals, faces[:, k], face_n)
    norm = np.linalg.norm(normals, axis=1, keepdims=True)
    return normals / np.where(norm > 0, norm, 1.0)


def _primitive(geom: Geom) -> rr.AsComponents:
    solid = rr.components.FillMode.Solid
    rgba = np.round(np.asarray(geom.rgba) * 255).astype(np.uint8)
    half_sizes = np.zeros(3) if geom.half_sizes is None else geom.half_sizes
    if geom.kind == "box":
        return rr.Boxes3D(half_sizes=[half_sizes], colors=[rgba], fill_mode=solid)
    if geom.kind == "ellipsoid":
        return rr.Ellipsoids3D(half_sizes=[half_sizes], colors=[rgba], fill_mode=solid)
    if geom.kind == "capsule":  # Rerun's capsule starts at its origin; MuJoCo's is centred
        return rr.Capsules3D(
            lengths=[geom.length], radii=[geom.radius], translations=[[0, 0, -geom.length / 2]],
            colors=[rgba], fill_mode=solid,
        )  # fmt: skip
    if geom.kind == "cylinder":
        return rr.Cylinders3D(
            lengths=[geom.length], radii=[geom.radius], colors=[rgba], fill_mode=solid
        )
    if geom.kind == "mesh":
        assert geom.vertices is not None and geom.faces is not None
        return rr.Mesh3D(
            vertex_positions=geom.vertices, triangle_indices=geom.faces,
            vertex_normals=_vertex_normals(geom.vertices, geom.faces), albedo_factor=rgba,
        )  # fmt: skip
    raise ValueError(f"geom kind {geom.kind!r}")  # model_geoms never produces another kind


def log_geometry(
    rec: rr.RecordingStream, names: Sequence[str], geoms: Sequence[Geom], root: str = BODIES
) -> None:
    """Static: the world's axes (MuJoCo's z up), every geom's primitive and its pose in its body."""
    rec.log("/world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    for geom in geoms:
        path = f"{root}/{part(names[geom.body])}/{part(geom.name)}"
        rec.log(
            path,
            rr.Transform3D(translation=geom.pos, quaternion=rr.Quaternion(xyzw=geom.quat_xyzw)),
            static=True,
        )
        rec.log(path, _primitive(geom), static=True)


def log_body_poses(
    rec: rr.RecordingStream,
    names: Sequence[str],
    time: np.ndarray,  # (T,) [s]
    xpos: np.ndarray,  # (T, nbody, 3) [m]
    xquat: np.ndarray,  # (T, nbody, 4) wxyz
    root: str = BODIES,
) -> None:
    """Every body's world pose over time, one Transform3D column per body."""
    index = [sim_time(time)]
    quat = wxyz_to_xyzw(xquat)
    for b, name in enumerate(names):
        rec.send_columns(
            f"{root}/{part(name)}",
            indexes=index,
            columns=rr.Transform3D.columns(translation=xpos[:, b], quaternion=quat[:, b]),
        )


def log_static_body_poses(
    rec: rr.RecordingStream,
    names: Sequence[str],
    xpos: np.ndarray,
    xquat: np.ndarray,
    root: str = BODIES,
) -> None:
    """One fixed pose per body, (nbody, 3) and (nbody, 4) wxyz: a model without a trajectory."""
    quat = wxyz_to_xyzw(xquat)
    for b, name in enumerate(names):
        path = f"{root}/{part(name)}"
        rec.log(
            path,
            rr.Transform3D(translation=xpos[b], quaternion=rr.Quaternion(xyzw=quat[b])),
            static=True,
        )


def log_surface(
    rec: rr.RecordingStream,
    names: Sequence[str],
    controller: str,
    surface: Surface,
    time: np.ndarray,  # (T,) [s]
    stiffness: np.ndarray,  # (T,)
    root: str = BODIES,
) -> None:
    """The surface box (static, on the site's body) coloured by its stiffness over time."""
    frame = f"{root}/{part(names[surface.body])}/surface"
    quat = rr.Quaternion(xyzw=surface.quat_xyzw)
    rec.log(frame, rr.Transform3D(translation=surface.pos, quaternion=quat), static=True)
    path = f"{frame}/{part(controller)}"
    behind = [0.0, 0.0, -float(surface.half_sizes[2])]  # front face on the surface plane
    rec.log(
        path,
        rr.Boxes3D(
            half_sizes=[surface.half_sizes], centers=[behind],
            fill_mode=rr.components.FillMode.Solid,
        ),
        static=True,
    )  # fmt: skip
    rec.send_columns(
        path, indexes=[sim_time(time)], columns=rr.Boxes3D.columns(colors=colormap(stiffness))
    )


def force_scale(force: np.ndarray) -> float:
    """[m/N] so that the largest finite |force| is drawn ARROW_MAX_LENGTH long (1 if all zero)."""
    finite = np.abs(force[np.isfinite(force)])
    peak = float(finite.max()) if finite.size else 0.0
    return ARROW_MAX_LENGTH / peak if peak > 0 else 1.0


ARROW_COLOURS = ((230, 60, 40), (40, 110, 230), (40, 170, 70), (200, 60, 200), (230, 160, 30))


def log_force_arrow(
    rec: rr.RecordingStream,
    controller: str,
    direction: np.ndarray,  # (3,) unit, world
    time: np.ndarray,  # (T,) [s]
    force: np.ndarray,  # (T,) [N] signed along direction
    hand_pos: np.ndarray,  # (T, 3) [m]
    scale: float | None = None,  # [m/N]
    colour_index: int = 0,
) -> None:
    """The interaction force on the hand as an arrow at the hand over time."""
    path = f"{CONTACT}/{part(controller)}/force"
    scale = force_scale(force) if scale is None else scale
    vectors = np.asarray(force, np.float64)[:, None] * np.asarray(direction)[None, :] * scale
    colour = (*ARROW_COLOURS[colour_index % len(ARROW_COLOURS)], 255)
    rec.log(path, rr.Arrows3D.from_fields(colors=[colour]), static=True)
    rec.send_columns(
        path,
        indexes=[sim_time(time)],
        columns=rr.Arrows3D.columns(origins=hand_pos, vectors=vectors),
    )
