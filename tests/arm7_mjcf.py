"""A small Baxter-like arm in MJCF, for the inner-loop and CLIK tests.

Seven hinges named like Baxter's right arm (right_s0 .. right_w2, axes z y x y x y x, link lengths
close to Baxter's), a site ``right_hand`` at the tip, one motor per joint named after it, and one
extra hinge (``head_pan``) that the controllers must hold and not move. Masses and inertias are
round numbers, not Baxter's.
"""

import mujoco

ARM_JOINTS = ("right_s0", "right_s1", "right_e0", "right_e1", "right_w0", "right_w1", "right_w2")

_LINKS = (
    # name, axis, offset of the joint from the parent body [m], range [rad], mass [kg]
    ("right_s0", "0 0 1", "0 0 0.3", "-1.70 1.70", 5.7),
    ("right_s1", "0 1 0", "0.069 0 0.27", "-2.147 1.047", 3.2),
    ("right_e0", "1 0 0", "0.10 0 0", "-3.05 3.05", 4.3),
    ("right_e1", "0 1 0", "0.26 0 -0.069", "-0.05 2.618", 2.1),
    ("right_w0", "1 0 0", "0.10 0 0", "-3.059 3.059", 2.2),
    ("right_w1", "0 1 0", "0.27 0 -0.01", "-1.571 2.094", 1.7),
    ("right_w2", "1 0 0", "0.10 0 0", "-3.059 3.059", 0.5),
)


def arm7_xml(damping: float = 0.0, armature: float = 0.0, gravity: bool = True) -> str:
    """The MJCF text of the arm; ``damping`` [N m s/rad] and ``armature`` [kg m^2] per joint."""
    body = '<site name="right_hand" pos="0.12 0 0" size="0.01"/>'
    for name, axis, pos, rng, mass in reversed(_LINKS):
        body = (
            f'<body name="{name}_link" pos="{pos}">'
            f'<joint name="{name}" axis="{axis}" range="{rng}" damping="{damping}" '
            f'armature="{armature}"/>'
            f'<geom type="capsule" fromto="0 0 0 0.1 0 0" size="0.04" mass="{mass}"/>'
            f"{body}</body>"
        )
    motors = "".join(f'<motor name="{n}" joint="{n}"/>' for n in ARM_JOINTS)
    g = "0 0 -9.81" if gravity else "0 0 0"
    return f"""
<mujoco model="arm7">
  <compiler angle="radian"/>
  <option timestep="0.001" gravity="{g}" integrator="Euler"/>
  <worldbody>
    <body name="head" pos="-0.6 0 0.8">
      <joint name="head_pan" axis="0 0 1" range="-1.5 1.5"/>
      <geom type="box" size="0.1 0.1 0.1" mass="1.0" pos="0.2 0 0"/>
    </body>
    <body name="base" pos="0 0 0.5">
      <geom type="cylinder" size="0.1 0.1" mass="10"/>
      {body}
    </body>
  </worldbody>
  <actuator>{motors}</actuator>
</mujoco>
"""


def arm7_model(damping: float = 0.0, armature: float = 0.0, gravity: bool = True) -> mujoco.MjModel:
    """The compiled arm (see ``arm7_xml``)."""
    return mujoco.MjModel.from_xml_string(arm7_xml(damping, armature, gravity))
