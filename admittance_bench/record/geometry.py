"""The MuJoCo model's geometry as a list of primitives for the 3D view, and the contact surface.

Pure numpy over an ``MjModel`` (no Rerun). Which geoms are drawn: the visual geoms (group 2) if the
model has any, else every geom; plus the static scene on the world body (floor, surface) in groups
0-2. Each ``Geom`` is expressed in its body's frame (``geom_pos``, ``geom_quat``), so the body
poses ``xpos``/``xquat`` of an episode place it in the world.

MuJoCo geom types map to Rerun primitives: box -> Boxes3D, sphere and ellipsoid -> Ellipsoids3D,
capsule -> Capsules3D, cylinder -> Cylinders3D, mesh -> Mesh3D, plane -> a thin box (an infinite
plane, size 0, is drawn 2 m x 2 m). Height fields, SDFs and flex are not drawn.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from admittance_bench.record.layout import RecordingError

VISUAL_GROUP = 2
PLANE_HALF_EXTENT = 1.0  # [m] half side of an infinite plane as drawn
PLANE_HALF_THICKNESS = 1e-3  # [m]
_DEFAULT_RGBA = np.array([0.5, 0.5, 0.5, 1.0], dtype=np.float32)


@dataclass(frozen=True)
class Geom:
    """One drawable geom in its body's frame.

    ``kind`` is one of box, ellipsoid, capsule, cylinder, mesh. ``half_sizes`` [m] (3,) for box and
    ellipsoid; ``radius``/``length`` [m] for capsule and cylinder (``length`` is the full axial
    length between the cap centres, along the geom's z); ``vertices`` (V, 3) [m] and ``faces``
    (F, 3) for a mesh, in the geom frame.
    """

    name: str
    body: int
    kind: str
    pos: np.ndarray  # (3,) [m] in the body frame
    quat_xyzw: np.ndarray  # (4,) in the body frame, Rerun order
    rgba: np.ndarray  # (4,) in [0, 1]
    half_sizes: np.ndarray | None = None  # (3,) [m]
    radius: float = 0.0
    length: float = 0.0
    vertices: np.ndarray | None = field(default=None, repr=False)  # (V, 3) [m]
    faces: np.ndarray | None = field(default=None, repr=False)  # (F, 3)


def wxyz_to_xyzw(quat: np.ndarray) -> np.ndarray:
    """MuJoCo quaternions (w, x, y, z) to Rerun's (x, y, z, w), on the last axis. (..., 4)"""
    quat = np.asarray(quat, dtype=np.float64)
    return np.concatenate([quat[..., 1:], quat[..., :1]], axis=-1)


def body_names(model: mujoco.MjModel) -> list[str]:
    """Body names, ``body_<i>`` for unnamed bodies; entity-path parts for the 3D view."""
    return [model.body(i).name or f"body_{i}" for i in range(model.nbody)]


def geom_rgba(model: mujoco.MjModel, i: int) -> np.ndarray:
    """The colour MuJoCo shows: the material's if the geom has one and no rgba of its own. (4,)"""
    rgba = np.asarray(model.geom_rgba[i], dtype=np.float32)
    matid = int(model.geom_matid[i])
    if matid >= 0 and np.array_equal(rgba, _DEFAULT_RGBA):
        return np.asarray(model.mat_rgba[matid], dtype=np.float32)
    return rgba


def drawn_geom_ids(model: mujoco.MjModel) -> list[int]:
    """Ids of the geoms the 3D view draws (module docstring)."""
    group = np.asarray(model.geom_group)
    body = np.asarray(model.geom_bodyid)
    visual = group == VISUAL_GROUP
    chosen = visual if visual.any() else np.ones(model.ngeom, dtype=bool)
    chosen |= (body == 0) & (group <= VISUAL_GROUP)
    return [int(i) for i in np.flatnonzero(chosen)]


def _mesh(model: mujoco.MjModel, mesh_id: int) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (V, 3) [m], faces (F, 3)) of a mesh, in the geom frame."""
    v0, nv = int(model.mesh_vertadr[mesh_id]), int(model.mesh_vertnum[mesh_id])
    f0, nf = int(model.mesh_faceadr[mesh_id]), int(model.mesh_facenum[mesh_id])
    vertices = np.asarray(model.mesh_vert[v0 : v0 + nv], dtype=np.float32)
    faces = np.asarray(model.mesh_face[f0 : f0 + nf], dtype=np.uint32)
    return vertices, faces


def model_geoms(model: mujoco.MjModel) -> list[Geom]:
    """The drawn geoms of ``model`` as primitives (module docstring)."""
    T = mujoco.mjtGeom
    geoms = []
    for i in drawn_geom_ids(model):
        kind_id = int(model.geom_type[i])
        size = np.asarray(model.geom_size[i], dtype=np.float64)

        def make(kind: str, i: int = i, **shape: Any) -> Geom:
            return Geom(
                name=model.geom(i).name or f"geom_{i}", body=int(model.geom_bodyid[i]), kind=kind,
                pos=np.asarray(model.geom_pos[i], dtype=np.float64),
                quat_xyzw=wxyz_to_xyzw(model.geom_quat[i]), rgba=geom_rgba(model, i), **shape,
            )  # fmt: skip

        if kind_id == T.mjGEOM_BOX:
            geoms.append(make("box", half_sizes=size.copy()))
        elif kind_id == T.mjGEOM_PLANE:
            half = [s if s > 0 else PLANE_HALF_EXTENT for s in size[:2]]
            geoms.append(make("box", half_sizes=np.array([*half, PLANE_HALF_THICKNESS])))
        elif kind_id == T.mjGEOM_SPHERE:
            geoms.append(make("ellipsoid", half_sizes=np.full(3, size[0])))
        elif kind_id == T.mjGEOM_ELLIPSOID:
            geoms.append(make("ellipsoid", half_sizes=size.copy()))
        elif kind_id in (T.mjGEOM_CAPSULE, T.mjGEOM_CYLINDER):
            kind = "capsule" if kind_id == T.mjGEOM_CAPSULE else "cylinder"
            geoms.append(make(kind, radius=float(size[0]), length=2.0 * float(size[1])))
        elif kind_id == T.mjGEOM_MESH:
            vertices, faces = _mesh(model, int(model.geom_dataid[i]))
            geoms.append(make("mesh", vertices=vertices, faces=faces))
    return geoms


@dataclass(frozen=True)
class Surface:
    """The compliant surface as drawn: a box behind a site, on the site's body, and the direction.

    The box's front face is the site's xy plane (the surface), its thickness behind it (along the
    site's -z). It is placed in the site's body frame, so it follows the body if the body moves
    (the surface of scene_contact.xml is a mocap body). ``direction`` is the world axis along which
    the force series are signed: into the surface, i.e. minus the site's z axis when the site's z
    is the outward normal (as in scene_contact.xml, where it is world +x and a negative force
    pushes the hand back).
    """

    body: int
    pos: np.ndarray  # (3,) [m] site in its body's frame
    quat_xyzw: np.ndarray  # (4,) site in its body's frame
    half_sizes: np.ndarray  # (3,) [m] of the box, in the site frame
    direction: np.ndarray  # (3,) unit, world, at the reference pose


DEFAULT_SURFACE_HALF_SIZES = (0.15, 0.15, 0.005)  # [m] when the site is not a box


def find_surface_site(model: mujoco.MjModel, name: str | None = None) -> int | None:
    """Id of the site named ``name``; else of the first site whose name contains "surface"."""
    names = [model.site(i).name for i in range(model.nsite)]
    if name is not None:
        return names.index(name) if name in names else None
    for i, site_name in enumerate(names):
        if "surface" in site_name.lower():
            return i
    return None


def surface_from_site(
    model: mujoco.MjModel, site: int, direction: np.ndarray | None = None
) -> Surface:
    """The surface at ``site``.

    The box takes the site's half sizes if the site is a box, else DEFAULT_SURFACE_HALF_SIZES in the
    site frame; the interaction direction defaults to minus the site's z axis in the world at the
    model's reference pose (qpos0), the site's z being the surface's outward normal.
    """
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    xmat = np.asarray(data.site_xmat[site], dtype=np.float64).reshape(3, 3)
    if int(model.site_type[site]) == mujoco.mjtGeom.mjGEOM_BOX:
        half_sizes = np.asarray(model.site_size[site], dtype=np.float64).copy()
    else:
        half_sizes = np.array(DEFAULT_SURFACE_HALF_SIZES)
    n = -xmat[:, 2] if direction is None else np.asarray(direction, dtype=np.float64)
    if n.shape != (3,) or not np.all(np.isfinite(n)) or np.linalg.norm(n) == 0.0:
        raise RecordingError(
            f"contact direction: {direction!r}, expected a finite non-zero 3-vector"
        )
    return Surface(
        body=int(model.site_bodyid[site]),
        pos=np.asarray(model.site_pos[site], dtype=np.float64).copy(),
        quat_xyzw=wxyz_to_xyzw(model.site_quat[site]),
        half_sizes=half_sizes,
        direction=n / np.linalg.norm(n),
    )


def reference_poses(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """Body poses at qpos0, for a model without ``robot/xpos``: (nbody, 3), (nbody, 4) wxyz."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    return np.array(data.xpos), np.array(data.xquat)
