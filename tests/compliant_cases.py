"""Shared fixtures of the compliant-environment tests: a small MJCF, profile and bad-config tables.

The test scene has a "hand" (site ``tip``) on three world-aligned slide joints and a "wall" (site
``surface``, outward normal NORMAL) on three more, so positions and velocities of both sites are
read straight off qpos/qvel: an independent computation of the penetration and its rate.
"""

from __future__ import annotations

import numpy as np

NORMAL = np.array([-0.8, 0.36, 0.48])  # outward normal of the surface (unit vector)
WALL_POS = np.array([0.1, 0.0, 0.0])  # wall body origin at qpos = 0 [m]

PROFILE_CONFIGS: dict[str, dict[str, str]] = {
    "constant": {"profile": "constant", "stiffness": "800", "damping": "15"},
    "constant_unclamped": {
        "profile": "constant",
        "stiffness": "800",
        "damping": "15",
        "clamp": "false",
    },
    "sinusoid": {
        "profile": "sinusoid",
        "stiffness": "900",
        "stiffness_amplitude": "300",
        "stiffness_frequency": "0.7",
        "stiffness_phase": "0.3",
        "damping": "40",
        "damping_amplitude": "-25",
        "damping_frequency": "1.3",
        "damping_phase": "-1",
    },
    "piecewise": {
        "profile": "piecewise",
        "times": "0 0.5 1.25 3",
        "stiffness_values": "500 1500 0 800",
        "damping_values": "10 30 5 0",
    },
    "paper": {"profile": "paper", "scale": "1000", "period": "0.01", "rate": "1"},
    "paper_defaults": {"profile": "paper"},
    "paper_fast": {"profile": "paper", "scale": "250", "period": "0.02", "rate": "20"},
    "friction": {
        "profile": "constant",
        "stiffness": "800",
        "damping": "15",
        "friction_viscous": "12",
        "friction_coulomb": "0.4",
        "slip_velocity": "0.02",
    },
    "step": {
        "profile": "step",
        "stiffness": "500",
        "damping": "50",
        "step_stiffness": "5000",
        "step_damping": "500",
        "step_start": "1",
        "step_end": "2.5",
        "period": "0.01",
    },
    "random_walk": {
        "profile": "random_walk",
        "stiffness": "1165",
        "damping": "165",
        "walk_step": "0.05",
        "walk_bound": "0.693",
        "seed": "7",
        "period": "0.01",
        "horizon": "4",
    },
    "sinusoid_coulomb": {
        "profile": "sinusoid",
        "stiffness": "900",
        "stiffness_amplitude": "300",
        "stiffness_frequency": "0.7",
        "damping": "40",
        "friction_coulomb": "0.8",
    },
}

GOOD = {"profile": "constant", "stiffness": "800", "damping": "15"}

# (config overriding GOOD, None to delete a key) -> (start of the message, rest of the message).
# Python's parser formats numbers as floats, so only the start of the value is shared.
BAD_CONFIGS: list[tuple[dict[str, str | None], str, str]] = [
    ({"stiffness": "-1"}, "config 'stiffness' = '-1", "is out of range; allowed: a number >= 0"),
    ({"damping": "-0.5"}, "config 'damping' = '-0.5", "is out of range; allowed: a number >= 0"),
    (
        {"profile": "wobbly"},
        "config 'profile' = 'wobbly'",
        "is unknown; allowed: constant, sinusoid, piecewise, paper",
    ),
    (
        {"profile": None, "stiffness": None, "damping": None},
        "config 'profile' is missing",
        "allowed: constant, sinusoid, piecewise, paper",
    ),
    ({"site": None}, "config 'site' is missing", "allowed: the name of a site"),
    ({"surface": None}, "config 'surface' is missing", "allowed: the name of a site"),
    (
        {"stiffness": "stiff"},
        "config 'stiffness' = 'stiff'",
        "is not a number; allowed: a finite number",
    ),
    ({"damping": "inf"}, "config 'damping' = 'inf'", "is not a number; allowed: a finite number"),
    ({"stiffness": None}, "config 'stiffness' is missing", "allowed: a number >= 0"),
    ({"clamp": "maybe"}, "config 'clamp' = 'maybe'", "is not a boolean; allowed: true, false"),
    (
        {"rate": "2"},
        "config 'rate' is not used by profile 'constant'",
        "remove it or change the profile",
    ),
    (
        {
            "profile": "piecewise",
            "stiffness": None,
            "damping": None,
            "times": "0 1 2",
            "stiffness_values": "1 2",
            "damping_values": "1 2 3",
        },
        "config 'times', 'stiffness_values', 'damping_values' have 3 times, 2 stiffness_values, "
        "3 damping_values",
        "allowed: lists of equal length",
    ),
    (
        {
            "profile": "piecewise",
            "stiffness": None,
            "damping": None,
            "times": "0 2 1",
            "stiffness_values": "1 2 3",
            "damping_values": "1 2 3",
        },
        "config 'times' = '",
        "is not strictly increasing; allowed: strictly increasing times [s]",
    ),
    (
        {
            "profile": "piecewise",
            "stiffness": None,
            "damping": None,
            "times": "0 1 2",
            "stiffness_values": "1 x 3",
            "damping_values": "1 2 3",
        },
        "config 'stiffness_values' = '1 x 3'",
        "is not a list of numbers; allowed: a space-separated",
    ),
    (
        {
            "profile": "piecewise",
            "stiffness": None,
            "damping": None,
            "times": "0 1 2",
            "stiffness_values": "1 2 3",
            "damping_values": "1 -2 3",
        },
        "config 'damping_values' = '",
        "has a negative value; allowed: values >= 0 [N s/m]",
    ),
    (
        {"profile": "sinusoid", "stiffness_amplitude": "900"},
        "config 'stiffness_amplitude' = '900",
        "makes the coefficient negative; allowed: |amplitude| <= the offset",
    ),
    (
        {"profile": "sinusoid", "damping_frequency": "-1"},
        "config 'damping_frequency' = '-1",
        "is out of range; allowed: a number >= 0 [Hz]",
    ),
    (
        {"profile": "paper", "stiffness": None, "damping": None, "period": "0"},
        "config 'period' = '0",
        "is out of range; allowed: a number > 0 [s]",
    ),
    (
        {"profile": "paper", "stiffness": None, "damping": None, "scale": "-3"},
        "config 'scale' = '-3",
        "is out of range; allowed: a number >= 0 [N/m]",
    ),
    (
        {"friction_viscous": "-2"},
        "config 'friction_viscous' = '-2",
        "is out of range; allowed: a number >= 0 [N s/m]",
    ),
    (
        {"friction_coulomb": "-0.1"},
        "config 'friction_coulomb' = '-0.1",
        "is out of range; allowed: a number >= 0",
    ),
    ({"slip_velocity": "0"}, "config 'slip_velocity' = '0", "allowed: a number > 0 [m/s]"),
    ({"slip_velocity": "-1e-3"}, "config 'slip_velocity' = '-1", "allowed: a number > 0 [m/s]"),
    (
        {"friction_coulomb": "much"},
        "config 'friction_coulomb' = 'much'",
        "is not a number; allowed: a finite number",
    ),
    (
        {
            "profile": "step",
            "step_stiffness": "5000",
            "step_damping": "500",
            "step_start": "2",
            "step_end": "2",
        },
        "config 'step_end' = '2",
        "is out of range; allowed: a time after step_start [s]",
    ),
    (
        {
            "profile": "step",
            "step_stiffness": "-1",
            "step_damping": "500",
            "step_start": "1",
            "step_end": "2",
        },
        "config 'step_stiffness' = '-1",
        "is out of range; allowed: a number >= 0",
    ),
    (
        {"profile": "step", "step_stiffness": "5000", "step_damping": "500", "step_start": "1"},
        "config 'step_end' is missing",
        "allowed: a time [s]",
    ),
    (
        {"profile": "random_walk", "walk_step": "0.5", "walk_bound": "0.2"},
        "config 'walk_step' = '0.5",
        "is out of range; allowed: a number in [0, walk_bound]",
    ),
    (
        {"profile": "random_walk", "walk_step": "0.1", "walk_bound": "0.2", "seed": "1.5"},
        "config 'seed' = '1.5",
        "is out of range; allowed: an integer in [0, 2**53]",
    ),
    (
        {"profile": "random_walk", "walk_step": "0.1", "walk_bound": "0.2", "seed": "-3"},
        "config 'seed' = '-3",
        "is out of range; allowed: an integer in [0, 2**53]",
    ),
    (
        {"profile": "random_walk", "walk_step": "0.1", "walk_bound": "0.2", "horizon": "0"},
        "config 'horizon' = '0",
        "is out of range; allowed: a number > 0 [s], at most 1e6 periods",
    ),
    (
        {"profile": "random_walk", "walk_step": "0.1", "walk_bound": "0.2", "horizon": "1e5"},
        "config 'horizon' = '1",
        "is out of range; allowed: a number > 0 [s], at most 1e6 periods",
    ),
    (
        {"profile": "random_walk", "walk_step": "0.1"},
        "config 'walk_bound' is missing",
        "allowed: a number >= 0",
    ),
    (
        {"step_start": "1"},
        "config 'step_start' is not used by profile 'constant'",
        "remove it or change the profile",
    ),
    (
        {"profile": "paper", "stiffness": None, "damping": None, "rate": "-1"},
        "config 'rate' = '-1",
        "is out of range; allowed: a number >= 0",
    ),
]

# errors only the compiled model can detect (site names)
BAD_SITES: list[tuple[dict[str, str | None], str, str]] = [
    (
        {"site": "nope"},
        "config 'site' = 'nope'",
        "names no site in the model; allowed: the name of a site",
    ),
    (
        {"surface": "nowhere"},
        "config 'surface' = 'nowhere'",
        "names no site in the model; allowed: the name of a site",
    ),
    (
        {"surface": "tip"},
        "config 'surface' = 'tip'",
        "is the robot site; allowed: a site on the environment body",
    ),
]


def with_sites(config: dict[str, str | None]) -> dict[str, str]:
    """GOOD overridden by config (None deletes), with the test scene's site names."""
    merged: dict[str, str | None] = {"site": "tip", "surface": "surface", **GOOD, **config}
    return {k: v for k, v in merged.items() if v is not None}


def scene_config(config: dict[str, str | None]) -> dict[str, str]:
    """config with the test scene's site names (None deletes a key)."""
    merged: dict[str, str | None] = {"site": "tip", "surface": "surface", **config}
    return {k: v for k, v in merged.items() if v is not None}


def slider_xml(config: dict[str, str], timestep: float = 0.002) -> str:
    """The test scene with the plugin configured by ``config`` (key -> value)."""
    items = "\n".join(f'        <config key="{k}" value="{v}"/>' for k, v in config.items())
    n = " ".join(repr(float(x)) for x in NORMAL)
    slides = "".join(
        f'<joint name="{{0}}{a}" type="slide" axis="{v}"/>'
        for a, v in (("x", "1 0 0"), ("y", "0 1 0"), ("z", "0 0 1"))
    )
    wall = " ".join(repr(float(x)) for x in WALL_POS)
    return f"""
<mujoco>
  <extension>
    <plugin plugin="admittance_bench.compliant_env">
      <instance name="env">
{items}
      </instance>
    </plugin>
  </extension>
  <option timestep="{timestep}" gravity="0 0 0"/>
  <worldbody>
    <body name="hand">
      {slides.format("h")}
      <geom type="sphere" size="0.02" mass="1" contype="0" conaffinity="0"/>
      <site name="tip"/>
    </body>
    <body name="wall" pos="{wall}">
      {slides.format("w")}
      <geom type="sphere" size="0.02" mass="2" contype="0" conaffinity="0"/>
      <site name="surface" zaxis="{n}"/>
    </body>
  </worldbody>
  <sensor>
    <plugin name="contact" instance="env"/>
  </sensor>
</mujoco>
"""
