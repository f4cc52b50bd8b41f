"""Stiffness and damping profiles K(t) [N/m], C(t) [N s/m] of the compliant environment.

Each profile mirrors one ``profile`` of the native plugin (compliant_env.c, ``coefficients``), with
the same parameters as its MJCF config attributes and the same validation messages. Parameters may
be arrays of shape (B,) (a batch of environments); ``coefficients(t)`` broadcasts t against them.
"""

from __future__ import annotations

import functools
import math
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
        _check_period(self.period)
        _check_nonneg("rate", self.rate, "a number >= 0")

    def coefficients(self, t: ArrayLike) -> tuple[F, F]:
        c = paper_c(sample_index(t, self.period), self.rate)
        scale = np.asarray(self.scale, dtype=float)
        return scale * (1.0 + c), scale * c


def _check_period(period: object) -> None:
    if np.any(np.asarray(period, dtype=float) <= 0):
        raise ConfigError(
            f"config 'period' = '{period}' is out of range; allowed: a number > 0 [s]"
        )


@dataclass(frozen=True)
class StepProfile(CompliantProfile):
    """Soft -> hard -> soft, sampled at ``period`` T: K = step_stiffness, C = step_damping at the
    samples k with step_start <= kT < step_end (k = floor(t/T), see SAMPLE_TOL), K = stiffness,
    C = damping at the others. Values [N/m], [N s/m] >= 0, times [s], period [s] > 0."""

    stiffness: ArrayLike
    damping: ArrayLike
    step_stiffness: ArrayLike
    step_damping: ArrayLike
    step_start: ArrayLike
    step_end: ArrayLike
    period: ArrayLike = PAPER_DEFAULT_PERIOD
    name: ClassVar[str] = "step"

    def __post_init__(self) -> None:
        for key in ("stiffness", "damping", "step_stiffness", "step_damping"):
            _check_nonneg(key, getattr(self, key), "a number >= 0")
        end: object = self.step_end
        if not np.all(np.asarray(end, dtype=float) > np.asarray(self.step_start)):
            raise ConfigError(
                f"config 'step_end' = '{end}' is out of range; allowed: a time after step_start [s]"
            )
        _check_period(self.period)

    def coefficients(self, t: ArrayLike) -> tuple[F, F]:
        period = np.asarray(self.period, dtype=float)
        tk = sample_index(t, period) * period  # the sample instant kT
        hard = (tk >= np.asarray(self.step_start, dtype=float)) & (
            tk < np.asarray(self.step_end, dtype=float)
        )
        K = np.where(hard, np.asarray(self.step_stiffness, dtype=float), self.stiffness)
        C = np.where(hard, np.asarray(self.step_damping, dtype=float), self.damping)
        return np.asarray(K, dtype=float), np.asarray(C, dtype=float)


WALK_DEFAULT_HORIZON = 60.0
"""Default horizon of the ``random_walk`` profile [s]: the walk is held at its last value after."""

MAX_WALK_SAMPLES = 1e6
"""Most samples of a random walk (horizon / period): 16 MB per simulation."""

_MASK64 = (1 << 64) - 1


def _splitmix64(state: int) -> tuple[int, int]:
    """(new state, output) of splitmix64, the plugin's generator (64-bit unsigned arithmetic)."""
    state = (state + 0x9E3779B97F4A7C15) & _MASK64
    z = ((state ^ (state >> 30)) * 0xBF58476D1CE4E5B9) & _MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK64
    return state, z ^ (z >> 31)


def _reflect(w: float, bound: float) -> float:
    if w > bound:
        return 2.0 * bound - w
    if w < -bound:
        return -2.0 * bound - w
    return w


@functools.lru_cache(maxsize=32)
def random_walk(
    stiffness: float, damping: float, step: float, bound: float, seed: int, samples: int
) -> tuple[F, F]:
    """K(k), C(k) for k = 0 .. samples-1 (samples,) of the ``random_walk`` profile, as the plugin
    precomputes them: log K and log C walk from log stiffness, log damping by increments
    ``step (2 u - 1)``, u uniform in [0, 1) from the top 53 bits of splitmix64 seeded by ``seed``
    (K's increment first, then C's, per sample), each reflected at +-``bound``. Cached; the
    arrays are read-only."""
    state, wk, wc = int(seed), 0.0, 0.0
    K, C = np.empty(samples), np.empty(samples)
    for i in range(samples):
        if i:
            state, z = _splitmix64(state)
            wk = _reflect(wk + step * (2.0 * ((z >> 11) * 2.0**-53) - 1.0), bound)
            state, z = _splitmix64(state)
            wc = _reflect(wc + step * (2.0 * ((z >> 11) * 2.0**-53) - 1.0), bound)
        K[i], C[i] = stiffness * math.exp(wk), damping * math.exp(wc)  # libm's exp, as in C
    K.flags.writeable = C.flags.writeable = False
    return K, C


@dataclass(frozen=True)
class RandomWalkProfile(CompliantProfile):
    """A seeded, bounded random walk of log K and log C, sampled at ``period`` T:
    K(k) = stiffness exp(w_K(k)), C(k) = damping exp(w_C(k)), |w| <= walk_bound, one uniform
    increment in [-walk_step, walk_step] of each per sample (``random_walk``), over ``horizon``
    [s] and held after it (and before t = 0). Scalars only (one walk); stiffness, damping >= 0,
    0 <= walk_step <= walk_bound, seed an integer in [0, 2**53]."""

    stiffness: float
    damping: float
    walk_step: float
    walk_bound: float
    seed: float = 0.0
    period: float = PAPER_DEFAULT_PERIOD
    horizon: float = WALK_DEFAULT_HORIZON
    name: ClassVar[str] = "random_walk"

    def __post_init__(self) -> None:
        _check_nonneg("stiffness", self.stiffness, "a number >= 0")
        _check_nonneg("damping", self.damping, "a number >= 0")
        _check_nonneg("walk_bound", self.walk_bound, "a number >= 0")
        _check_nonneg("walk_step", self.walk_step, "a number >= 0")
        if self.walk_step > self.walk_bound:
            raise ConfigError(
                f"config 'walk_step' = '{self.walk_step}' is out of range; allowed: a number "
                "in [0, walk_bound]"
            )
        seed = float(self.seed)
        if seed < 0 or seed != math.floor(seed) or seed > 2.0**53:
            raise ConfigError(
                f"config 'seed' = '{self.seed}' is out of range; allowed: an integer in [0, 2**53]"
            )
        _check_period(self.period)
        if not (self.horizon > 0 and self.horizon / self.period <= MAX_WALK_SAMPLES):
            raise ConfigError(
                f"config 'horizon' = '{self.horizon}' is out of range; allowed: a number > 0 "
                "[s], at most 1e6 periods"
            )

    @property
    def samples(self) -> int:
        """Samples of the precomputed walk: k = 0 .. floor(horizon / period) (see SAMPLE_TOL)."""
        return int(math.floor(self.horizon / self.period + SAMPLE_TOL)) + 1

    def walk(self) -> tuple[F, F]:
        """K(k), C(k) [N/m], [N s/m] of every precomputed sample (samples,)."""
        return random_walk(
            float(self.stiffness), float(self.damping), float(self.walk_step),
            float(self.walk_bound), int(self.seed), self.samples,
        )  # fmt: skip

    def coefficients(self, t: ArrayLike) -> tuple[F, F]:
        K, C = self.walk()
        i = np.clip(sample_index(t, self.period), 0, self.samples - 1).astype(int)
        return K[i], C[i]


PROFILES: dict[str, type[CompliantProfile]] = {
    p.name: p
    for p in (
        ConstantProfile, SinusoidProfile, PiecewiseProfile, PaperProfile, StepProfile,
        RandomWalkProfile,
    )
}  # fmt: skip
