"""Loader of the native MuJoCo plugin ``admittance_bench.compliant_env`` (compliant_env.c)."""

# ``import mujoco`` calls :func:`load` through the ``mujoco.plugins`` entry point (pyproject.toml),
# so
# any MJCF that uses the plugin compiles in our code and in ``python -m mujoco.viewer``. The law,
# config attributes and sensor layout are documented in ``admittance_bench/plugin/README.md``.
#
# The compiled library is found, in this order:
#
# 1. ``$ADMITTANCE_BENCH_PLUGIN`` (a path to the library), for debugging builds;
# 2. beside this file (a regular, non-editable install);
# 3. the installed distribution's file list (an editable install with scikit-build-core's
#    ``editable.mode = "redirect"`` puts the library in site-packages while this file stays in the
#    source tree).
#
# Nothing here imports mujoco at module level: this module runs while ``mujoco`` is still importing.

from __future__ import annotations

import os
import sys
from pathlib import Path

from admittance_bench.errors import ModelError

PLUGIN_NAME = "admittance_bench.compliant_env"
"""Name under which the plugin registers itself (``<plugin plugin="...">`` in MJCF)."""

SENSOR_FIELDS = (
    "force", "penetration", "stiffness", "damping", "penetration_rate",
    "friction_x", "friction_y", "friction_z",
)  # fmt: skip
"""Order of the plugin sensor's outputs: f [N], delta [m], K [N/m], C [N s/m], d(delta)/dt [m/s],
and the tangential friction force on the hand in world coordinates F_t [N] (3)."""

DISTRIBUTION = "admittance-bench"
_LIBRARY_NAMES = {"linux": "libcompliant_env.so", "darwin": "libcompliant_env.dylib"}
_loaded: Path | None = None


def _library_name() -> str:
    return _LIBRARY_NAMES.get(sys.platform, "compliant_env.dll")


def library_path() -> Path:
    """Absolute path of the compiled plugin library; ModelError if it is not built/installed."""
    name = _library_name()
    override = os.environ.get("ADMITTANCE_BENCH_PLUGIN")
    if override:
        path = Path(override)
        if not path.is_file():
            raise ModelError(
                f"ADMITTANCE_BENCH_PLUGIN={override!r} is not a file; allowed: a path to {name}"
            )
        return path.resolve()
    beside = Path(__file__).resolve().parent / name
    if beside.is_file():
        return beside
    try:
        from importlib import metadata

        files = metadata.distribution(DISTRIBUTION).files or []
        for entry in files:
            if entry.name == name:
                located = Path(str(entry.locate())).resolve()
                if located.is_file():
                    return located
    except metadata.PackageNotFoundError:
        pass
    raise ModelError(
        f"compiled plugin {name} not found (beside {Path(__file__).parent} or in the installed "
        f'{DISTRIBUTION} distribution); build and install it with: pip install -e ".[dev]"'
    )


def load() -> Path:
    """Load and register the plugin with MuJoCo (idempotent); return the library's path.

    Called by ``import mujoco`` through the ``mujoco.plugins`` entry point, and safe to call again.
    """
    global _loaded
    if _loaded is not None:
        return _loaded
    path = library_path()
    import mujoco  # already in sys.modules when called from the entry point

    mujoco.mj_loadPluginLibrary(str(path))
    _loaded = path
    return path


def load_model(path: str | os.PathLike[str]):  # -> mujoco.MjModel
    """Compile an MJCF file that may use the plugin; errors become :class:`ModelError`.

    A rejected plugin config makes compilation fail with MuJoCo's message, which contains the
    plugin's one-line reason (``config 'stiffness' = '-1' is out of range; allowed: ...``).
    """
    import mujoco

    load()
    path = Path(path)
    if not path.is_file():
        raise ModelError(f"model file {str(path)!r} not found")
    try:
        return mujoco.MjModel.from_xml_path(str(path))
    except ValueError as err:
        raise ModelError(plugin_error_message(str(err)) or str(err).strip()) from err


def plugin_error_message(mujoco_message: str) -> str | None:
    """The plugin's own line out of a MuJoCo compile error, or None if the plugin did not fail."""
    prefix = PLUGIN_NAME + ": "
    for line in mujoco_message.splitlines():
        if line.startswith(prefix):
            return line
    return None


__all__ = [
    "PLUGIN_NAME",
    "SENSOR_FIELDS",
    "library_path",
    "load",
    "load_model",
    "plugin_error_message",
]
