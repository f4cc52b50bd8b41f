"""Schema of the ``env`` group: the compliant environment's profile, as the plugin takes it.

The same values configure the C plugin (``admittance_bench.env.presets.plugin_config`` turns them
into the MJCF ``<config>`` attributes of ``admittance_bench.plugin``) and the numpy reference model
that the LQR baseline reads, so the two cannot drift apart.
"""

from __future__ import annotations

from dataclasses import dataclass, field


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
    # tangential friction, every profile, in contact only (physical units, not scaled)
    friction_viscous: float = 0.0  # c_v [N s/m]
    friction_coulomb: float = 0.0  # Coulomb coefficient mu
    slip_velocity: float = 1e-3  # v_slip [m/s]: the Coulomb term is linear below it
