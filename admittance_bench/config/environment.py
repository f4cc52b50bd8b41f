"""Schema of the ``env`` group: the compliant environment's profile, as the plugin takes it.

The same values configure the C plugin (``plugin_config`` turns them into the MJCF ``<config>``
attributes of ``admittance_bench.plugin``) and the numpy reference model that the LQR baseline
reads, so the two cannot drift apart.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass
class EnvSchema:
    name: str = "paper"
    profile: str = "paper"  # constant | sinusoid | piecewise | paper
    period_s: float = 0.01  # outer-loop sample period T [s]; eq. (76) is sampled at it
    force_scale: float = 1000.0  # s: K = s (1 + c), C = s c in the scene [N/m, N s/m]
    rate: float = 1.0  # multiplies eq. (76)'s 0.05 rad/sample (rate of variation)
    clamp: bool = True  # unilateral: the environment never pulls
    stiffness: float = 1.165  # normalized (x s -> N/m); offset for sinusoid
    damping: float = 0.165  # normalized (x s -> N s/m); offset for sinusoid
    stiffness_amplitude: float = 0.0
    stiffness_frequency: float = 0.0  # [Hz]
    stiffness_phase: float = 0.0  # [rad]
    damping_amplitude: float = 0.0
    damping_frequency: float = 0.0
    damping_phase: float = 0.0
    times: list[float] = field(default_factory=list)  # piecewise: switch times [s]
    stiffness_values: list[float] = field(default_factory=list)
    damping_values: list[float] = field(default_factory=list)


_PROFILE_KEYS = {
    "constant": ("stiffness", "damping"),
    "sinusoid": (
        "stiffness",
        "damping",
        "stiffness_amplitude",
        "stiffness_frequency",
        "stiffness_phase",
        "damping_amplitude",
        "damping_frequency",
        "damping_phase",
    ),
    "piecewise": ("times", "stiffness_values", "damping_values"),
    "paper": (),
}


def plugin_config(
    env: Any, site: str = "right_hand", surface: str = "compliant_surface"
) -> dict[str, str]:
    """MJCF ``<config key=... value=...>`` pairs of the contact plugin for an ``env`` config.

    Stiffness and damping are given to the plugin in physical units: the normalized values
    times ``force_scale``.
    """
    profile = str(env.profile)
    if profile not in _PROFILE_KEYS:
        from admittance_bench.errors import ConfigError

        raise ConfigError(
            f"env.profile={profile!r} is invalid: allowed is one of {sorted(_PROFILE_KEYS)}"
        )
    scale = float(env.force_scale)
    out = {
        "site": site,
        "surface": surface,
        "profile": profile,
        "clamp": "true" if env.clamp else "false",
    }
    if profile == "paper":
        out.update(scale=repr(scale), period=repr(float(env.period_s)), rate=repr(float(env.rate)))
        return out
    for key in _PROFILE_KEYS[profile]:
        value = env[key]
        if key in ("stiffness", "damping", "stiffness_amplitude", "damping_amplitude"):
            value = float(value) * scale
        elif key in ("stiffness_values", "damping_values"):
            value = [float(v) * scale for v in value]
        if isinstance(value, str) or not hasattr(value, "__len__"):
            out[key] = repr(float(value))
        else:
            out[key] = " ".join(repr(float(v)) for v in value)
    return out
