"""The observation of the model-level admittance problem (``Admittance-v0``, ``outer=policy``).

chi = (x, x_d), and per ``observe``: ``phase``, (sin, cos) of eq. (76)'s angle 0.05 rate k;
``transitions``, the last ``history`` (x, f). Pure functions, shared by the environment and the
outer controller that runs a trained policy, so that both build the same observation.
"""

from __future__ import annotations

import math

import numpy as np

from admittance_bench.control.outer.critic_bank import NOMINAL_RATE

OBSERVE = ("none", "phase", "transitions")


def observation_size(observe: str, history: int) -> int:
    """Length of the observation for ``observe`` and ``history``."""
    return 2 + {"none": 0, "phase": 2, "transitions": 2 * history}[observe]


def phase_angle(rate: float, k: int | np.ndarray) -> np.ndarray:
    """Eq. (76)'s angle 0.05 rate k [rad]."""
    return NOMINAL_RATE * float(rate) * np.asarray(k, dtype=float)


def cycle_samples(profile: str, rate: float) -> float | None:
    """Samples of one cycle of eq. (76) (2 pi / (0.05 rate)); None for an aperiodic profile."""
    if profile != "paper" or rate <= 0.0:
        return None
    return 2.0 * math.pi / (NOMINAL_RATE * rate)
