"""Schemas of the ``env`` group (the compliant environment's profile, as the plugin takes it) and
of the ``sensor`` group (the force sensor the controllers read, ``admittance_bench.env.sensor``).

The same values configure the C plugin (``admittance_bench.env.presets.plugin_config`` turns them
into the MJCF ``<config>`` attributes of ``admittance_bench.plugin``) and the numpy reference model
that the LQR baseline reads, so the two cannot drift apart.
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class EnvSchema:
    name: str = "paper"
    profile: str = "paper"  # constant | sinusoid | piecewise | paper | step | random_walk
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
    # tangential friction, every profile, in contact only (physical units, not scaled)
    friction_viscous: float = 0.0  # c_v [N s/m]
    friction_coulomb: float = 0.0  # Coulomb coefficient mu
    slip_velocity: float = 1e-3  # v_slip [m/s]: the Coulomb term is linear below it
    # step: stiffness, damping before step_start_s and from step_end_s on, these in between
    # (normalized, x force_scale), switched at the outer samples
    step_stiffness: float = 5.0
    step_damping: float = 0.5
    step_start_s: float = 11.0  # [s] of simulated time (full_stack settles for 8 s first)
    step_end_s: float = 14.0  # [s]
    # random_walk: log K, log C walk from log stiffness, log damping by uniform increments in
    # [-walk_step, walk_step] per outer sample, reflected at +-walk_bound; seeded by env.seed
    # (the environment's, not the run's), precomputed over horizon_s and held after it
    walk_step: float = 0.05
    walk_bound: float = 0.693  # ln 2: K, C within a factor 2 of their start
    seed: int = 0
    horizon_s: float = 60.0  # [s]


@dataclass
class SensorSchema:
    """The force sensor: all 0 is the ideal sensor (the exact force)."""

    name: str = "ideal"
    noise_std_N: float = 0.0  # white noise per axis [N]
    bias_N: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # world x, y, z [N]
    lowpass_hz: float = 0.0  # first-order low-pass cutoff [Hz]; 0 = off
    delay_samples: int = 0  # physics steps
