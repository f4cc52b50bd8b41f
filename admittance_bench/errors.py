"""One exception hierarchy for the whole package, and the one format of a bad config value.

Every user-facing error is an ``AdmittanceBenchError``; the command line prints its message as one
line and exits non-zero, with no traceback. Every ``ConfigError`` is built by ``invalid``, so each
reads ``KEY=VALUE is invalid: allowed is ...``.
"""

from __future__ import annotations


class AdmittanceBenchError(Exception):
    """Base class of every error this package raises on purpose."""


class ConfigError(AdmittanceBenchError, ValueError):
    """A configuration value is invalid: the message names key, value and what is allowed."""


class ModelError(AdmittanceBenchError):
    """A MuJoCo model could not be loaded or compiled (missing file, rejected plugin config)."""


class ActionError(AdmittanceBenchError, ValueError):
    """An agent's action is not what the environment takes (NaN/Inf, shape, dtype): the message
    names the action and what is allowed."""


class RenderError(AdmittanceBenchError, RuntimeError):
    """No OpenGL context could be made for ``render()``; the message says what to install or set."""


class DivergenceError(AdmittanceBenchError):
    """A run went unstable (NaN/Inf, MuJoCo warnings, velocities beyond limits)."""


def invalid(key: str, value: object, allowed: str, why: str = "") -> ConfigError:
    """The error of a bad value: ``KEY=VALUE is invalid: allowed is ALLOWED`` (one line).

    ``key`` is the config key or argument (``outer.forgetting``, ``qpos.shape``), ``value`` is
    shown as ``repr``; ``why``, if given, says what is wrong with it beyond the range, after the
    allowed part in parentheses.
    """
    message = f"{key}={value!r} is invalid: allowed is {allowed}"
    if why:
        message += f" ({why})"
    return ConfigError(" ".join(message.split()))
