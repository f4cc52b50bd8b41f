"""The OpenGL backend for rendering, chosen before MuJoCo's first GL import.

dm_control picks its renderer once, when ``dm_control.mujoco`` is first imported, from
``MUJOCO_GL``; unset, it tries GLFW first, which on a machine without a display prints a GLFW
warning on import and fails on the first ``render()`` (and the next attempt can abort the
interpreter inside GLFW). So when no display is available and ``MUJOCO_GL`` is unset, the package
sets ``MUJOCO_GL`` to the first offscreen backend that loads here: EGL (a GPU or Mesa's software
EGL), then OSMesa; to ``disable`` when neither does, so that only ``render()`` fails
(``RenderError``) and every other method works. A ``MUJOCO_GL`` set by the user, or a display,
is left as it is.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import sys
from collections.abc import Callable, Container, Mapping, MutableMapping

EGL_PLATFORM_DEVICE_EXT = 0x313F
OFFSCREEN = ("egl", "osmesa")  # in order of preference: EGL can use a GPU, OSMesa is software
NONE = "disable"  # MUJOCO_GL's value (for mujoco and dm_control) for "no OpenGL"


def egl_loads() -> bool:
    """Whether libEGL loads and initializes a display on one of its devices, without a window
    system (what dm_control's EGL renderer does on import)."""
    try:
        egl = ctypes.CDLL("libEGL.so.1")
    except OSError:
        return False
    proc = egl.eglGetProcAddress
    proc.restype, proc.argtypes = ctypes.c_void_p, [ctypes.c_char_p]
    query_address, display_address = proc(b"eglQueryDevicesEXT"), proc(b"eglGetPlatformDisplayEXT")
    if not query_address or not display_address:
        return False
    query = ctypes.CFUNCTYPE(
        ctypes.c_uint, ctypes.c_int, ctypes.POINTER(ctypes.c_void_p), ctypes.POINTER(ctypes.c_int)
    )(query_address)
    get_display = ctypes.CFUNCTYPE(
        ctypes.c_void_p, ctypes.c_uint, ctypes.c_void_p, ctypes.c_void_p
    )(display_address)
    initialize, terminate = egl.eglInitialize, egl.eglTerminate
    initialize.restype, terminate.restype = ctypes.c_uint, ctypes.c_uint
    initialize.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
    terminate.argtypes = [ctypes.c_void_p]
    devices, count = (ctypes.c_void_p * 16)(), ctypes.c_int(0)
    if not query(16, devices, ctypes.byref(count)):
        return False
    for device in devices[: count.value]:
        display = get_display(EGL_PLATFORM_DEVICE_EXT, device, None)
        if display and initialize(display, None, None):
            terminate(display)
            return True
    return False


def osmesa_loads() -> bool:
    """Whether libOSMesa (software OpenGL) loads."""
    name = ctypes.util.find_library("OSMesa")
    try:
        ctypes.CDLL(name or "libOSMesa.so.8")
    except OSError:
        return False
    return True


PROBES: dict[str, Callable[[], bool]] = {"egl": egl_loads, "osmesa": osmesa_loads}


def has_display(environ: Mapping[str, str]) -> bool:
    """Whether a window system is there to draw into (X11 or Wayland)."""
    return bool(environ.get("DISPLAY") or environ.get("WAYLAND_DISPLAY"))


def choose(
    environ: MutableMapping[str, str] | None = None,
    probes: Mapping[str, Callable[[], bool]] = PROBES,
    platform: str = sys.platform,
    modules: Container[str] | None = None,
) -> str | None:
    """Set ``MUJOCO_GL`` in ``environ`` (default ``os.environ``) when no display is available
    and it is unset: the first of ``OFFSCREEN`` whose probe passes, else ``NONE``. Returns the
    value set, or None where the choice is left to the user, the display or dm_control (it has
    already chosen once imported: ``modules``, default ``sys.modules``)."""
    environ = os.environ if environ is None else environ
    modules = sys.modules if modules is None else modules
    if platform != "linux" or environ.get("MUJOCO_GL") or has_display(environ):
        return None
    if "dm_control._render" in modules:
        return None
    # PyOpenGL's platform, if the user fixed it, is the only one dm_control can then use
    fixed = environ.get("PYOPENGL_PLATFORM", "").lower()
    candidates = [name for name in OFFSCREEN if not fixed or name == fixed]
    choice = next((name for name in candidates if probes[name]()), NONE)
    environ["MUJOCO_GL"] = choice
    return choice
