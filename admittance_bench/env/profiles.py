"""Stiffness and damping profiles K(t) [N/m], C(t) [N s/m] of the compliant environment.

Each profile mirrors one ``profile`` of the native plugin (compliant_env.c, ``coefficients``), with
the same parameters as its MJCF config attributes and the same validation messages. Parameters may
be arrays of shape (B,) (a batch of environments); ``coefficients(t)`` broadcasts t against them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from admittance_bench.errors import ConfigError

F = NDArray[np.float64]

SAMPLE_TOL = 1e-6
"""k = floor(t/T + SAMPLE_TOL): a time within 1e-6 sample periods before kT counts as kT, so the
rounding accumulated in MuJoCo's ``time += timestep`` (1010 steps of 0.002 s give
2.019999999999999, just before 2.02) does not shift the sample index. The same constant is in
compliant_env.c."""

PAPER_DEFAULT_SCALE = 1000.0
"""Default force scale s of the ``paper`` profile [N/m per normalized unit]: K = s (1 + c) is
1015-1315 N/m and C = s c is 15-315 N s/m, i.e. about 10-13 N per cm of penetration on the hand."""

PAPER_DEFAULT_PERIOD = 0.01
"""Default sample period T of the ``paper`` profile [s] (the paper's outer-loop period)."""


def sample_index(t: ArrayLike, period: ArrayLike) -> F:
    """Sample index k = floor(t / T + SAMPLE_TOL) of time t [s] at period T [s] (float array)."""
    return np.floor(np.asarray(t, dtype=float) / np.asarray(period, dtype=float) + SAMPLE_TOL)


def paper_c(k: ArrayLike, rate: ArrayLike = 1.0) -> F:
    """Eq. (76): c(k) = 0.15 (sin(0.05 rate k) + 1.1); rate = 1 is the paper's variation."""
    return 0.15 * (np.sin(0.05 * np.asarray(rate, dtype=float) * np.asarray(k, dtype=float)) + 1.1)


def _check_nonneg(key: str, value: object, allowed: str) -> None:
    if np.any(np.asarray(value, dtype=float) < 0):
        raise ConfigError(f"config '{key}' = '{value}' is out of range; allowed: {allowed}")


class CompliantProfile:
    """Base of the profiles: ``coefficients(t) -> (K, C)`` broadcast over t [s]."""

    name: ClassVar[str]

    def coefficients(self, t: ArrayLike) -> tuple[F, F]:
        raise NotImplementedError


@dataclass(frozen=True)
class SinusoidProfile(CompliantProfile):
    """K(t) = stiffness + stiffness_amplitude sin(2 pi stiffness_frequency t + stiffness_phase);
    C(t) likewise. Offsets [N/m], [N s/m] >= 0, |amplitude| <= offset, frequency [Hz] >= 0,
    phase [rad]."""

    stiffness: ArrayLike
    damping: ArrayLike
    stiffness_amplitude: ArrayLike = 0.0
    stiffness_frequency: ArrayLike = 0.0
    stiffness_phase: ArrayLike = 0.0
    damping_amplitude: ArrayLike = 0.0
    damping_frequency: ArrayLike = 0.0
    damping_phase: ArrayLike = 0.0
    name: ClassVar[str] = "sinusoid"

    def __post_init__(self) -> None:
        for coeff in ("stiffness", "damping"):
            offset = np.asarray(getattr(self, coeff), dtype=float)
            _check_nonneg(coeff, offset, "a number >= 0")
            amplitude = getattr(self, coeff + "_amplitude")
            if np.any(np.abs(np.asarray(amplitude, dtype=float)) > offset):
                raise ConfigError(
                    f"config '{coeff}_amplitude' = '{amplitude}' makes the "
                    "coefficient negative; allowed: |amplitude| <= the offset"
                )
            _check_nonneg(
                coeff + "_frequency", getattr(self, coeff + "_frequency"), "a number >= 0 [Hz]"
            )

    def coefficients(self, t: ArrayLike) -> tuple[F, F]:
        t = np.asarray(t, dtype=float)
        K = self.stiffness + np.multiply(
            self.stiffness_amplitude,
            np.sin(
                2.0 * np.pi * np.asarray(self.stiffness_frequency, dtype=float) * t
                + self.stiffness_phase
            ),
        )
        C = self.damping + np.multiply(
            self.damping_amplitude,
            np.sin(
                2.0 * np.pi * np.asarray(self.damping_frequency, dtype=float) * t
                + self.damping_phase
            ),
        )
        return np.asarray(K, dtype=float), np.asarray(C, dtype=float)


@dataclass(frozen=True)
class ConstantProfile(CompliantProfile):
    """K(t) = stiffness [N/m], C(t) = damping [N s/m], both >= 0."""

    stiffness: ArrayLike
    damping: ArrayLike
    name: ClassVar[str] = "constant"

    def __post_init__(self) -> None:
        _check_nonneg("stiffness", self.stiffness, "a number >= 0")
        _check_nonneg("damping", self.damping, "a number >= 0")

    def coefficients(self, t: ArrayLike) -> tuple[F, F]:
        zero = np.zeros(np.shape(t))
        return (
            np.asarray(self.stiffness, dtype=float) + zero,
            np.asarray(self.damping, dtype=float) + zero,
        )


@dataclass(frozen=True)
class PiecewiseProfile(CompliantProfile):
    """Zero-order hold: K(t) = stiffness_values[i], C(t) = damping_values[i] for
    times[i] <= t < times[i+1] (the first values before times[0]). times [s] strictly increasing,
    values >= 0, all three the same length."""

    times: tuple[float, ...]
    stiffness_values: tuple[float, ...]
    damping_values: tuple[float, ...]
    name: ClassVar[str] = "piecewise"

    def __post_init__(self) -> None:
        nt, nk, nc = len(self.times), len(self.stiffness_values), len(self.damping_values)
        if not nt == nk == nc or nt == 0:
            raise ConfigError(
                f"config 'times', 'stiffness_values', 'damping_values' have {nt} "
                f"times, {nk} stiffness_values, {nc} damping_values; allowed: lists "
                "of equal length"
            )
        if np.any(np.diff(self.times) <= 0):
            raise ConfigError(
                f"config 'times' = '{self.times}' is not strictly increasing; "
                "allowed: strictly increasing times [s]"
            )
        if min(self.stiffness_values) < 0:
            raise ConfigError(
                f"config 'stiffness_values' = '{self.stiffness_values}' has a "
                "negative value; allowed: values >= 0 [N/m]"
            )
        if min(self.damping_values) < 0:
            raise ConfigError(
                f"config 'damping_values' = '{self.damping_values}' has a negative "
                "value; allowed: values >= 0 [N s/m]"
            )

    def coefficients(self, t: ArrayLike) -> tuple[F, F]:
        i = np.searchsorted(np.asarray(self.times), np.asarray(t, dtype=float), side="right") - 1
        i = np.clip(i, 0, None)
        return (
            np.asarray(self.stiffness_values, dtype=float)[i],
            np.asarray(self.damping_values, dtype=float)[i],
        )


@dataclass(frozen=True)
class PaperProfile(CompliantProfile):
    """Eq. (76) sampled at ``period`` T: k = floor(t/T) (see SAMPLE_TOL), c = c(k) with
    0.05 -> 0.05 rate, K = scale (1 + c) [N/m], C = scale c [N s/m]. With scale = 1 and T = 0.01 s,
    ``discrete(k, T)`` is eq. (76) exactly; scale [N/m per unit] >= 0, period [s] > 0, rate >= 0."""

    scale: ArrayLike = PAPER_DEFAULT_SCALE
    period: ArrayLike = PAPER_DEFAULT_PERIOD
    rate: ArrayLike = 1.0
    name: ClassVar[str] = "paper"

    def __post_init__(self) -> None:
        _check_nonneg("scale", self.scale, "a number >= 0 [N/m]")
        if np.any(np.asarray(self.period, dtype=float) <= 0):
            raise ConfigError(
                f"config 'period' = '{self.period}' is out of range; allowed: a number > 0 [s]"
            )
        _check_nonneg("rate", self.rate, "a number >= 0")

    def coefficients(self, t: ArrayLike) -> tuple[F, F]:
        c = paper_c(sample_index(t, self.period), self.rate)
        scale = np.asarray(self.scale, dtype=float)
        return scale * (1.0 + c), scale * c


PROFILES: dict[str, type[CompliantProfile]] = {
    p.name: p for p in (ConstantProfile, SinusoidProfile, PiecewiseProfile, PaperProfile)
}
