"""The geometry of the seven-joint interaction tasks: the surface's pose, the tangential path.

Pure functions, arrays in and out, shared by ``run.interaction`` and its tests."""

from __future__ import annotations

import numpy as np

from admittance_bench.errors import invalid

SURFACES = {"table": (0.0, 0.0, 1.0), "wall": (-1.0, 0.0, 0.0)}  # outward normals at tilt 0
PATHS = ("none", "line", "circle")


def surface_normal(surface: str, tilt_deg: float) -> np.ndarray:
    """Outward unit normal (3,) of ``surface`` tilted by ``tilt_deg`` [deg] about world y.

    ``table``: +z, pressed from above; ``wall``: −x, facing the robot. A positive tilt turns a
    table's normal towards +x, a wall's towards +z. The interaction direction is u = −n.
    """
    if surface not in SURFACES:
        raise invalid("surface", surface, f"one of {sorted(SURFACES)}")
    a = np.deg2rad(float(tilt_deg))
    c, s = np.cos(a), np.sin(a)
    rot_y = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    return rot_y @ np.asarray(SURFACES[surface])


def tangents(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(t1, t2), unit (3,) each: world y projected on the plane of ``normal`` (3,) (the robot's
    lateral direction), and n × t1."""
    n = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
    y = np.array([0.0, 1.0, 0.0])
    t1 = y - (y @ n) * n
    t1 = t1 / np.linalg.norm(t1)
    return t1, np.cross(n, t1)


def _arc(t: float, speed: float, ramp_s: float) -> tuple[float, float]:
    """Arc length [m] and speed [m/s] at time t >= 0 of a speed ramped linearly to ``speed``."""
    if ramp_s > 0.0 and t < ramp_s:
        return speed * t * t / (2.0 * ramp_s), speed * t / ramp_s
    return speed * (t - ramp_s / 2.0), speed


def path_offset(
    kind: str, t: float, speed: float, size_m: float, ramp_s: float, t1: np.ndarray,
    t2: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Tangential offset from the start point [m] (3,) and its rate [m/s] (3,) at time t [s]
    of the path (zero for t <= 0); ``t1``, ``t2`` the surface's tangents (3,).

    ``none``: held; ``line``: back and forth along t1 over ``size_m``,
    s = (L/2)(1 − cos(2 v t / L)), peak speed v; ``circle``: radius ``size_m`` in the (t1, t2)
    plane through the start point, its speed ramped from 0 to v over ``ramp_s``.
    """
    if kind == "none" or t <= 0.0:
        return np.zeros(3), np.zeros(3)
    if kind == "line":
        w = 2.0 * speed / size_m
        return 0.5 * size_m * (1.0 - np.cos(w * t)) * t1, speed * np.sin(w * t) * t1
    if kind == "circle":
        s, v = _arc(t, speed, ramp_s)
        th = s / size_m
        pos = size_m * (np.cos(th) - 1.0) * t1 + size_m * np.sin(th) * t2
        return pos, v * (-np.sin(th) * t1 + np.cos(th) * t2)
    raise invalid("path", kind, f"one of {list(PATHS)}")
