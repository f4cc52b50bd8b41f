"""A wrist force sensor as robots have one: bias, white noise, a first-order low-pass, a delay."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from admittance_bench.errors import invalid

SENSOR_STREAM = 0x53454E53  # spawn key of the sensor's noise: a stream apart from the controllers'
BLOCK = 1024  # noise draws per row per block
MAX_DELAY = 100_000  # [physics steps]


def nyquist_hz(dt: float) -> float:
    """The physics step's Nyquist frequency 1 / (2 dt) [Hz]: the low-pass must stay below it."""
    return 0.5 / float(dt)


class ForceSensor:
    """B rows of a force sensor (see the module doc); ``reset()`` before the first ``read``.

    ``ForceSensor.read(force)`` turns the true force on the hand (B, 3) [N], world coordinates, into
    what the controllers measure, once per physics step of ``dt`` [s]:

    1. raw ``r_i = f_i + b + w_i``: the constant bias ``b`` (``bias_N``, 3 per axis [N]) and white
       Gaussian noise ``w_i`` of standard deviation ``noise_std_N`` per axis;
    2. low-pass ``y_i = a y_{i-1} + (1 - a) r_i``, ``a = exp(-2 pi lowpass_hz dt)``: the exact
       discretization at dt of ``tau y' + y = r`` (tau = 1 / (2 pi lowpass_hz)) with each raw value
       held over the step before it; ``y_0 = r_0`` (no start-up transient); 0 Hz is no filter;
    3. delay: the reading of read i is ``y_{i-d}``, d = ``delay_samples`` physics steps (``y_0``
       until d reads have passed).

    The filter also smooths the noise: in steady state its standard deviation is
    ``noise_std_N sqrt((1 - a) / (1 + a))``. Every row is a run of its own: row b's noise is its own
    stream seeded from run seed ``seeds[b]``, drawn in blocks, so B rows read what B single runs
    read, to the bit. All four at 0 (``ideal``) returns the force unchanged.
    """

    def __init__(
        self, n: int, seeds: Sequence[int], dt: float, noise_std_N: float = 0.0,
        bias_N: Sequence[float] = (0.0, 0.0, 0.0), lowpass_hz: float = 0.0,
        delay_samples: int = 0,
    ):  # fmt: skip
        try:
            bias = np.asarray(bias_N, dtype=float)
        except (TypeError, ValueError):
            bias = np.full(1, np.nan)
        if bias.shape != (3,) or not np.isfinite(bias).all():
            shown = bias_N if bias.ndim != 1 else [float(x) for x in bias]
            raise invalid("sensor.bias_N", shown, "3 finite numbers [N], world x, y, z")
        if not (math.isfinite(noise_std_N) and noise_std_N >= 0):
            raise invalid("sensor.noise_std_N", noise_std_N, "a number >= 0 [N]")
        nyquist = nyquist_hz(dt)
        if not (math.isfinite(lowpass_hz) and 0 <= lowpass_hz < nyquist):
            raise invalid(
                "sensor.lowpass_hz", lowpass_hz,
                f"0 (off) or a cutoff below the physics step's Nyquist frequency {nyquist:g} Hz",
            )  # fmt: skip
        if isinstance(delay_samples, bool) or not (
            isinstance(delay_samples, int | np.integer) and 0 <= delay_samples <= MAX_DELAY
        ):
            raise invalid(
                "sensor.delay_samples", delay_samples, f"an integer in [0, {MAX_DELAY}] [steps]"
            )
        if len(seeds) != n:
            raise invalid("seeds", list(seeds), f"{n} run seeds, one per row")
        self.n, self.seeds, self.dt = int(n), [int(s) for s in seeds], float(dt)
        self.noise_std, self.bias = float(noise_std_N), bias
        self.lowpass_hz, self.delay = float(lowpass_hz), int(delay_samples)
        self.a = math.exp(-2.0 * math.pi * self.lowpass_hz * self.dt) if lowpass_hz > 0 else 0.0
        self.ideal = not (self.noise_std or self.bias.any() or self.lowpass_hz or self.delay)
        self.reset()

    @classmethod
    def from_config(
        cls, cfg: Mapping[str, Any] | Any, n: int, seeds: Sequence[int], dt: float
    ) -> ForceSensor:
        """From a ``sensor`` config (``noise_std_N``, ``bias_N``, ``lowpass_hz``,
        ``delay_samples``) for n rows with run seeds ``seeds`` at physics step dt [s]."""
        return cls(
            n, seeds, dt, noise_std_N=float(cfg["noise_std_N"]), bias_N=list(cfg["bias_N"]),
            lowpass_hz=float(cfg["lowpass_hz"]), delay_samples=cfg["delay_samples"],
        )  # fmt: skip

    def reset(self) -> None:
        """Back to before the first reading: new noise streams from the seeds, empty filter
        and delay line."""
        self._rngs = [
            np.random.default_rng(np.random.SeedSequence(s, spawn_key=(SENSOR_STREAM,)))
            for s in self.seeds
        ]
        self._noise = np.zeros((self.n, BLOCK, 3))
        self._used = BLOCK
        self._y: np.ndarray | None = None  # (B, 3) low-pass state
        self._line: np.ndarray | None = None  # (d, B, 3) delay line
        self._reads = 0

    def _draw(self) -> np.ndarray:
        """The next standard normal (B, 3), each row from its own stream, in blocks."""
        if self._used == BLOCK:
            for b, rng in enumerate(self._rngs):
                self._noise[b] = rng.standard_normal((BLOCK, 3))
            self._used = 0
        w = self._noise[:, self._used]
        self._used += 1
        return w

    def read(self, force: np.ndarray) -> np.ndarray:
        """The measured force (B, 3) [N] for the true force on the hand ``force`` (B, 3) [N];
        call once per physics step."""
        force = np.asarray(force, dtype=float)
        if force.shape != (self.n, 3):
            raise invalid("force.shape", force.shape, f"({self.n}, 3)")
        if self.ideal:
            return force.copy()
        r = force + self.bias
        if self.noise_std:
            r = r + self.noise_std * self._draw()
        if self.a and self._y is not None:
            r = self.a * self._y + (1.0 - self.a) * r
        self._y = r
        i, self._reads = self._reads, self._reads + 1
        if not self.delay:
            return r.copy()
        if self._line is None:
            self._line = np.repeat(r[None], self.delay, axis=0)
        slot = i % self.delay
        out = self._line[slot].copy()  # y_{i-d} (y_0 while i < d)
        self._line[slot] = r
        return out


__all__ = ["BLOCK", "MAX_DELAY", "SENSOR_STREAM", "ForceSensor", "nyquist_hz"]
