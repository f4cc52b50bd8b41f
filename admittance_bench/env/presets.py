"""The ``env`` config as the environment takes it: the contact plugin's config, the discrete model.

``plugin_config`` turns an ``env`` config (``admittance_bench.config.environment.EnvSchema``) into
the MJCF ``<config>`` attributes of the contact plugin; ``discrete_sequence`` is the environment's
exact discrete model x_{k+1} = A_e(k) x_k + B_e(k) f_k (4) in the paper's normalized units.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from omegaconf import DictConfig

from admittance_bench.env.compliant import SLIP_VELOCITY, EnvironmentModel
from admittance_bench.errors import invalid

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
    "step": ("stiffness", "damping", "step_stiffness", "step_damping", "step_start_s",
             "step_end_s"),
    "random_walk": ("stiffness", "damping", "walk_step", "walk_bound", "seed", "horizon_s"),
}  # fmt: skip
_SCALED = {"stiffness", "damping", "stiffness_amplitude", "damping_amplitude", "step_stiffness",
           "step_damping"}  # fmt: skip
# env key -> the contact plugin's config key, where they differ (the one table of both names)
PLUGIN_KEY = {"force_scale": "scale", "period_s": "period", "step_start_s": "step_start",
              "step_end_s": "step_end", "horizon_s": "horizon"}  # fmt: skip
ENV_KEY = {plugin: env for env, plugin in PLUGIN_KEY.items()}  # plugin key -> env key
_SAMPLED = ("paper", "step", "random_walk")  # profiles sampled at the outer period


def plugin_config(
    env: Any, site: str = "right_hand", surface: str = "compliant_surface"
) -> dict[str, str]:
    """MJCF ``<config key=... value=...>`` pairs of the contact plugin for an ``env`` config.

    Stiffness and damping are given to the plugin in physical units: the normalized values
    times ``force_scale``. The tangential friction (``friction_viscous`` [N s/m],
    ``friction_coulomb``, ``slip_velocity`` [m/s]) is in physical units already; it is passed
    only where it differs from the plugin's default (no friction, v_slip = 1e-3 m/s).
    """
    profile = str(env.profile)
    if profile not in _PROFILE_KEYS:
        raise invalid("env.profile", profile, f"one of {sorted(_PROFILE_KEYS)}")
    scale = float(env.force_scale)
    out = {
        "site": site,
        "surface": surface,
        "profile": profile,
        "clamp": "true" if env.clamp else "false",
    }
    for key, default in (("friction_viscous", 0.0), ("friction_coulomb", 0.0),
                         ("slip_velocity", SLIP_VELOCITY)):  # fmt: skip
        value = env.get(key, default)
        if value != default:
            out[key] = repr(float(value))
    if profile == "paper":
        out[PLUGIN_KEY["force_scale"]] = repr(scale)
        out["rate"] = repr(float(env.rate))
    if profile in _SAMPLED:
        out[PLUGIN_KEY["period_s"]] = repr(float(env.period_s))
    for key in _PROFILE_KEYS[profile]:
        value = env[key]
        if key in _SCALED:
            value = float(value) * scale
        elif key in ("stiffness_values", "damping_values"):
            value = [float(v) * scale for v in value]
        name = PLUGIN_KEY.get(key, key)
        if key == "seed":
            out[name] = str(int(value))
        elif isinstance(value, str) or not hasattr(value, "__len__"):
            out[name] = repr(float(value))
        else:
            out[name] = " ".join(repr(float(v)) for v in value)
    return out


def normalized_model(env: DictConfig) -> EnvironmentModel:
    """The ``env`` config's environment in the paper's normalized units (force scale 1)."""
    config = plugin_config(env)
    for key in ("friction_viscous", "friction_coulomb", "slip_velocity"):
        config.pop(key, None)  # tangential: not part of the normal discrete model
    if config["profile"] == "paper":
        config["scale"] = "1.0"
    else:  # plugin_config scaled K and C to N/m: undo it
        config = {k: v for k, v in plugin_config(_with_scale(env, 1.0)).items()
                  if k in config}  # fmt: skip
    config["clamp"] = "false"
    return EnvironmentModel.from_config(config)


def _with_scale(env: DictConfig, scale: float) -> DictConfig:
    env = env.copy()
    env.force_scale = scale
    return env


def discrete_sequence(env: DictConfig, samples: int) -> tuple[np.ndarray, np.ndarray]:
    """(A_e(k), B_e(k)) for k = 0 .. samples-1, each (samples,), normalized units."""
    A_e, B_e = normalized_model(env).discrete(np.arange(samples), float(env.period_s))
    return np.broadcast_to(A_e, (samples,)).astype(float), np.broadcast_to(B_e, (samples,)).astype(
        float
    )
