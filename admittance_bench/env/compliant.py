"""Pure numpy reference of the compliant environment simulated by the native plugin."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from admittance_bench.env.profiles import (
    PROFILES,
    CompliantProfile,
    ConstantProfile,
    PaperProfile,
    PiecewiseProfile,
    RandomWalkProfile,
    SinusoidProfile,
    StepProfile,
    paper_c,
    sample_index,
)
from admittance_bench.errors import ConfigError, invalid

CONFIG_KEYS = (
    "site", "surface", "profile", "clamp",
    "stiffness", "damping",
    "stiffness_amplitude", "stiffness_frequency", "stiffness_phase",
    "damping_amplitude", "damping_frequency", "damping_phase",
    "times", "stiffness_values", "damping_values",
    "scale", "period", "rate",
    "friction_viscous", "friction_coulomb", "slip_velocity",
    "step_stiffness", "step_damping", "step_start", "step_end",
    "walk_step", "walk_bound", "seed", "horizon",
)  # fmt: skip
"""The plugin's config attributes, in the order of ``kAttributes`` in compliant_env.c."""

_USED_BY = {
    "constant": {"stiffness", "damping"},
    "sinusoid": {
        "stiffness",
        "damping",
        "stiffness_amplitude",
        "stiffness_frequency",
        "stiffness_phase",
        "damping_amplitude",
        "damping_frequency",
        "damping_phase",
    },
    "piecewise": {"times", "stiffness_values", "damping_values"},
    "paper": {"scale", "period", "rate"},
    "step": {
        "stiffness", "damping", "step_stiffness", "step_damping", "step_start", "step_end",
        "period",
    },
    "random_walk": {
        "stiffness", "damping", "walk_step", "walk_bound", "seed", "period", "horizon",
    },
}  # fmt: skip
FRICTION_KEYS = ("friction_viscous", "friction_coulomb", "slip_velocity")
_COMMON = {"site", "surface", "profile", "clamp", *FRICTION_KEYS}
SLIP_VELOCITY = 1e-3
"""Default slip velocity v_slip [m/s] below which the Coulomb friction is linear in v_t."""
_REQUIRED = {
    "constant": ("stiffness", "damping"),
    "sinusoid": ("stiffness", "damping"),
    "piecewise": ("times", "stiffness_values", "damping_values"),
    "paper": (),
    "step": ("stiffness", "damping", "step_stiffness", "step_damping", "step_start", "step_end"),
    "random_walk": ("stiffness", "damping", "walk_bound", "walk_step"),
}
_MISSING_ALLOWED = {"step_start": "a time [s]", "step_end": "a time [s]"}

F = NDArray[np.float64]


def paper_eq76(k: ArrayLike) -> tuple[F, F]:
    """Eq. (76) as printed: ``A_e(k) = 0.99 - 0.01/c(k)``, ``B_e(k) = -0.01/c(k)`` (shape of k)."""
    c = paper_c(k)
    return 0.99 - 0.01 / c, -0.01 / c


@dataclass(frozen=True)
class EnvironmentModel:
    """The compliant environment: a K(t), C(t) profile, the contact law and its discrete model.

    The same law as ``admittance_bench/plugin/compliant_env.c`` (see
    ``admittance_bench/plugin/README.md``), configured from the same MJCF ``<config>`` values:

    - penetration ``delta = n . (p_surface - p_site)`` [m] (> 0 inside), with n the surface's
    outward
      normal; the interaction direction is ``u = -n`` (into the environment);
    - unilateral Kelvin-Voigt force on the hand along u [N]:
      ``f = -(K(t) delta + C(t) d(delta)/dt)`` for ``delta > 0``, else 0, and with ``clamp``
      (default)
      ``f <= 0`` (the environment never pulls);
    - tangential friction on the hand [N], in contact only (``delta > 0``), against the slip
    velocity
      ``v_t`` (the hand's velocity relative to the surface, projected on the surface plane):
      ``F_t = -(c_v + mu |f| / max(|v_t|, v_slip)) v_t``: viscous ``c_v`` [N s/m] and Coulomb
      ``mu``,
      regularized below the slip velocity ``v_slip`` [m/s] (stateless, no stick state);
    - discrete-time model (paper eq. (4)) from explicit Euler of ``C x' + K x = -f`` at period T
    with
      x = delta: ``x_{k+1} = A_e(k) x_k + B_e(k) f_k``, ``A_e = 1 - T K / C``, ``B_e = -T / C``,
      with
      K and C taken at the sample instant t = kT.

    Every function broadcasts over numpy arrays: times/sample indices of any shape against profile
    parameters of shape (B,) give a batch of environments. The LQR baseline reads ``discrete``; the
    learning controller never does.
    """

    profile: CompliantProfile
    clamp: bool = True
    site: str | None = None  # robot site touching the surface (MJCF config, informative here)
    surface: str | None = None  # site on the environment: point of the surface, z = outward normal
    friction_viscous: float = 0.0  # c_v [N s/m]
    friction_coulomb: float = 0.0  # mu
    slip_velocity: float = SLIP_VELOCITY  # v_slip [m/s]

    def __post_init__(self) -> None:
        _check_friction(self.friction_viscous, self.friction_coulomb, self.slip_velocity)

    def stiffness(self, t: ArrayLike) -> F:
        """K(t) [N/m], broadcast over t and the profile's parameters."""
        return self.profile.coefficients(t)[0]

    def damping(self, t: ArrayLike) -> F:
        """C(t) [N s/m], broadcast over t and the profile's parameters."""
        return self.profile.coefficients(t)[1]

    def force(self, delta: ArrayLike, delta_dot: ArrayLike, t: ArrayLike) -> F:
        """Force on the hand along the interaction direction u = -n [N] (negative pushes back).

        delta [m] penetration (> 0 inside), delta_dot [m/s] its rate, t [s]; all broadcast.
        """
        delta = np.asarray(delta, dtype=float)
        delta_dot = np.asarray(delta_dot, dtype=float)
        K, C = self.profile.coefficients(t)
        f = -(K * delta + C * delta_dot)
        if self.clamp:
            f = np.minimum(f, 0.0)
        return np.where(delta > 0, f, 0.0)

    def friction(self, delta: ArrayLike, force: ArrayLike, v_t: ArrayLike) -> F:
        """Tangential friction on the hand [N] (..., 3), as the plugin's sensor 5..7.

        delta [m] penetration (...), force [N] the normal force ``force(...)`` (...), v_t [m/s]
        (..., 3) the hand's velocity relative to the surface projected on the surface plane
        (``tangential_velocity``). Zero out of contact and without friction.
        """
        delta = np.asarray(delta, dtype=float)
        v_t = np.asarray(v_t, dtype=float)
        out = np.zeros(np.broadcast_shapes(delta.shape + (3,), v_t.shape))
        if self.friction_viscous == 0 and self.friction_coulomb == 0:
            return out
        speed = np.sqrt(np.sum(v_t * v_t, axis=-1))  # the plugin's sum order: x, y, z
        coulomb = self.friction_coulomb * np.abs(force) / np.maximum(speed, self.slip_velocity)
        sliding = -(self.friction_viscous + coulomb)[..., None] * v_t
        return np.where((delta > 0)[..., None], sliding, out)

    def discrete(self, k: ArrayLike, period: ArrayLike) -> tuple[F, F]:
        """True ``(A_e(k), B_e(k))`` of eq. (4) seen by an outer loop sampling at ``period`` T [s].

        K and C are taken at t = kT (held over the sample interval); ``A_e = 1 - T K/C``,
        ``B_e = -T/C`` [m/N]. Shapes broadcast between k, period and the profile's parameters.
        Raises ConfigError where C(kT) = 0 (a pure spring has no first-order discrete model).
        """
        k = np.asarray(k, dtype=float)
        T = np.asarray(period, dtype=float)
        if np.any(T <= 0):
            raise invalid("period", period, "> 0 [s]")
        K, C = self.profile.coefficients(k * T)
        if np.any(C <= 0):
            raise invalid(
                "damping", float(np.min(C)), "a profile with damping C > 0 at every sample",
                "the first-order model of eq. (4) divides by C",
            )  # fmt: skip
        return 1.0 - T * K / C, -T / C

    @classmethod
    def from_config(cls, config: Mapping[str, object]) -> EnvironmentModel:
        """Build from the plugin's MJCF config (key -> value, strings or numbers), as the C side.

        Raises ConfigError with the same one-line messages as the plugin's init (the plugin's
        own format, ``config 'KEY' = 'VALUE' ...; allowed: ...``, which the config checks turn
        into the ``env.KEY=VALUE is invalid: allowed is ...`` of the key the user set).
        """
        config = {k: v for k, v in config.items() if v is not None and str(v).strip() != ""}
        for key in config:
            if key not in CONFIG_KEYS:
                raise ConfigError(f"config {key!r} is unknown; allowed: {', '.join(CONFIG_KEYS)}")
        for key in ("site", "surface"):
            if key not in config:
                raise ConfigError(f"config '{key}' is missing; allowed: the name of a site")
        allowed = ", ".join(PROFILES)
        if "profile" not in config:
            raise ConfigError(f"config 'profile' is missing; allowed: {allowed}")
        name = str(config["profile"])
        if name not in PROFILES:
            raise ConfigError(f"config 'profile' = '{name}' is unknown; allowed: {allowed}")
        for key in config:
            if key not in _COMMON and key not in _USED_BY[name]:
                raise ConfigError(
                    f"config '{key}' is not used by profile '{name}'; remove it or "
                    "change the profile"
                )
        clamp = str(config.get("clamp", "true"))
        if clamp not in ("true", "false"):
            raise ConfigError(f"config 'clamp' = '{clamp}' is not a boolean; allowed: true, false")
        for key in _REQUIRED[name]:
            if key not in config:
                allowed = (
                    "a space-separated list of numbers"
                    if key in _LISTS
                    else _MISSING_ALLOWED.get(key, "a number >= 0")
                )
                raise ConfigError(f"config '{key}' is missing; allowed: {allowed}")
        params = {k: _parse_value(k, v) for k, v in config.items() if k in _USED_BY[name]}
        friction = {k: _parse_number(k, config[k]) for k in FRICTION_KEYS if k in config}
        _check_friction(
            friction.get("friction_viscous", 0.0), friction.get("friction_coulomb", 0.0),
            friction.get("slip_velocity", SLIP_VELOCITY), config,
        )  # fmt: skip
        profile = PROFILES[name](**params)
        return cls(
            profile, clamp == "true", str(config["site"]), str(config["surface"]), **friction
        )


def tangential_velocity(normal: ArrayLike, v_rel: ArrayLike) -> F:
    """``v_rel - n (n . v_rel)`` [m/s] (..., 3): the hand's velocity relative to the surface,
    ``v_rel`` (..., 3), projected on the plane of the unit normal ``n`` (..., 3), as the plugin
    computes it (the surface's own rotation neglected)."""
    n = np.asarray(normal, dtype=float)
    v = np.asarray(v_rel, dtype=float)
    rate = -(n[..., 0] * v[..., 0] + n[..., 1] * v[..., 1] + n[..., 2] * v[..., 2])
    return v + rate[..., None] * n


def _check_friction(
    viscous: float, coulomb: float, slip: float, raw: Mapping[str, object] | None = None
) -> None:
    """The plugin's friction checks, with its messages (``raw``: the values as configured)."""
    raw = raw or {}
    for key, value, ok, allowed in (
        ("friction_viscous", viscous, viscous >= 0, "a number >= 0 [N s/m]"),
        ("friction_coulomb", coulomb, coulomb >= 0, "a number >= 0"),
        ("slip_velocity", slip, slip > 0, "a number > 0 [m/s]"),
    ):
        if not ok:
            shown = raw.get(key, value)
            raise ConfigError(f"config '{key}' = '{shown}' is out of range; allowed: {allowed}")


_LISTS = {"times", "stiffness_values", "damping_values"}


def _parse_number(key: str, value: object) -> float:
    number = _parse_value(key, value)
    assert isinstance(number, float)
    return number


def _parse_value(key: str, value: object) -> float | tuple[float, ...]:
    if key in _LISTS:
        items = (
            value
            if isinstance(value, list | tuple | np.ndarray)
            else (str(value).replace(",", " ").split())
        )
        try:
            out = tuple(float(x) for x in items)
        except ValueError:
            out = ()
        if not out or not all(np.isfinite(out)):
            raise ConfigError(
                f"config '{key}' = '{value}' is not a list of numbers; allowed: a "
                "space-separated list of finite numbers"
            )
        return out
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        number = float("nan")
    if not np.isfinite(number):
        raise ConfigError(f"config '{key}' = '{value}' is not a number; allowed: a finite number")
    return number


__all__ = [
    "CONFIG_KEYS", "FRICTION_KEYS", "SLIP_VELOCITY", "CompliantProfile", "ConstantProfile",
    "EnvironmentModel", "PaperProfile", "PiecewiseProfile", "RandomWalkProfile",
    "SinusoidProfile", "StepProfile",
    "paper_c", "paper_eq76", "sample_index", "tangential_velocity",
]  # fmt: skip
