"""One exception hierarchy for the whole package.

Every user-facing error is an ``AdmittanceBenchError``; the command line prints its message as one
line and exits non-zero, with no traceback.
"""


class AdmittanceBenchError(Exception):
    """Base class of every error this package raises on purpose."""


class ConfigError(AdmittanceBenchError, ValueError):
    """A configuration value is invalid: the message names key, value and what is allowed."""


class ModelError(AdmittanceBenchError):
    """A MuJoCo model could not be loaded or compiled (missing file, rejected plugin config)."""


class DivergenceError(AdmittanceBenchError):
    """A run went unstable (NaN/Inf, MuJoCo warnings, velocities beyond limits)."""
