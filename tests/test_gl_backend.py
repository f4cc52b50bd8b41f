"""The OpenGL backend choice made on import: offscreen (EGL, then OSMesa) only without a display
and without the user's MUJOCO_GL; ``disable`` when none loads."""

from __future__ import annotations

import pytest

from admittance_bench import gl_backend


def _probes(**loads: bool):
    return {name: (lambda ok=ok: ok) for name, ok in loads.items()}


@pytest.mark.parametrize(
    ("egl", "osmesa", "chosen"),
    [(True, True, "egl"), (False, True, "osmesa"), (False, False, "disable"), (True, False, "egl")],
)
def test_headless_chooses_egl_then_osmesa_then_none(egl: bool, osmesa: bool, chosen: str) -> None:
    environ: dict[str, str] = {}
    assert gl_backend.choose(environ, _probes(egl=egl, osmesa=osmesa), "linux", ()) == chosen
    assert environ == {"MUJOCO_GL": chosen}


@pytest.mark.parametrize(
    "environ",
    [{"DISPLAY": ":0"}, {"WAYLAND_DISPLAY": "wayland-0"}, {"MUJOCO_GL": "glfw"},
     {"MUJOCO_GL": "osmesa"}],
)  # fmt: skip
def test_a_display_or_the_users_choice_is_left_alone(environ: dict[str, str]) -> None:
    before = dict(environ)
    assert gl_backend.choose(environ, _probes(egl=True, osmesa=True), "linux", ()) is None
    assert environ == before


def test_other_platforms_are_left_alone_and_pyopengl_platform_is_respected() -> None:
    environ: dict[str, str] = {}
    assert gl_backend.choose(environ, _probes(egl=True, osmesa=True), "darwin", ()) is None
    fixed = {"PYOPENGL_PLATFORM": "osmesa"}
    assert gl_backend.choose(fixed, _probes(egl=True, osmesa=False), "linux", ()) == "disable"
    fixed = {"PYOPENGL_PLATFORM": "osmesa"}
    assert gl_backend.choose(fixed, _probes(egl=True, osmesa=True), "linux", ()) == "osmesa"


def test_the_probes_answer_without_raising() -> None:
    assert isinstance(gl_backend.egl_loads(), bool)
    assert isinstance(gl_backend.osmesa_loads(), bool)


def test_once_dm_control_chose_nothing_changes() -> None:
    environ: dict[str, str] = {}
    probes = _probes(egl=True, osmesa=True)
    assert gl_backend.choose(environ, probes, "linux", {"dm_control._render"}) is None
    assert environ == {}
