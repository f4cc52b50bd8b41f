"""Generate baxter_assets/baxter.xml from baxter_params.json (a development tool, not run time).

The committed baxter.xml is the artifact; this script documents how it was derived and lets it be
regenerated:

    python baxter_assets/tools/generate.py PATH/TO/baxter_params.json > baxter_assets/baxter.xml
"""

import json
import sys

import numpy as np

# [m] height of the URDF 'base' (= torso) frame above the floor: baxter_simulator's spawn height.
TORSO_Z = 0.93
SIDES = (
    "right",
    "left",
)  # right arm first: qpos[0:7] = right_s0..right_w2, qpos[7:14] = left_s0..left_w2
ARM_JOINTS = ("s0", "s1", "e0", "e1", "w0", "w1", "w2")

# Keyframe 'home': right hand before the chest, flange facing world +x; left arm out of the way.
HOME = {
    # Least-squares IK, rounded to 1e-4 rad: right_hand at world (0.80, -0.30, 1.15) [m],
    # flange normal (hand z) = world +x, hand x = world -z.
    "right": [0.5448, -0.6695, 0.1979, 1.9185, -0.1228, -1.2237, -0.1139],
    # Rethink's 'neutral' arm pose (baxter_interface Limb.move_to_neutral): hand pointing down.
    "left": [0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0],
}

RED = {"upper_shoulder", "upper_elbow_visual", "upper_forearm_visual"}


def rpy_quat(rpy: list[float]) -> np.ndarray:
    """URDF fixed-axis rpy -> MuJoCo quaternion (w, x, y, z) of R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    qx = np.array([np.cos(r / 2), np.sin(r / 2), 0.0, 0.0])
    qy = np.array([np.cos(p / 2), 0.0, np.sin(p / 2), 0.0])
    qz = np.array([np.cos(y / 2), 0.0, 0.0, np.sin(y / 2)])
    return _qmul(_qmul(qz, qy), qx)


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )


def fmt(values) -> str:
    out = []
    for v in values:
        v = float(v)
        if abs(v) < 1e-15:
            v = 0.0
        out.append(repr(v) if v != int(v) else str(int(v)))
    return " ".join(out)


def pose_attrs(xyz, rpy) -> str:
    s = f'pos="{fmt(xyz)}"'
    if any(abs(a) > 0 for a in rpy):
        s += f' quat="{fmt(rpy_quat(rpy))}"'
    return s


class Writer:
    def __init__(self, params: dict):
        self.p = params
        self.lines: list[str] = []
        self.depth = 0

    def w(self, text: str) -> None:
        self.lines.append("  " * self.depth + text)

    def inertial(self, link: str) -> None:
        inn = self.p["links"][link]["inertial"]
        assert all(a == 0 for a in inn["origin_rpy"]), link
        i = inn["inertia"]
        full = [i["ixx"], i["iyy"], i["izz"], i["ixy"], i["ixz"], i["iyz"]]
        self.w(
            f'<inertial pos="{fmt(inn["origin_xyz"])}" mass="{fmt([inn["mass"]])}"'
            f' fullinertia="{fmt(full)}"/>'
        )

    def primitive(
        self, shape: str, size: str, pos: str, material: str, collide: bool = True
    ) -> None:
        """A visual geom and (if ``collide``) the same shape as a collision geom."""
        geom = f'type="{shape}" size="{size}" pos="{pos}"'
        self.w(f'<geom class="visual" {geom} material="{material}"/>')
        if collide:
            self.w(f'<geom class="collision" {geom}/>')

    def urdf_geoms(self, link: str, material: str | None) -> None:
        """The URDF collision primitives of ``link``; drawn with ``material`` unless it is None."""
        for c in self.p["links"][link].get("collision", []):
            if c["type"] == "cylinder":
                shape = f'type="cylinder" size="{fmt([c["radius"], c["length"] / 2])}"'
            elif c["type"] == "sphere":
                shape = f'type="sphere" size="{fmt([c["radius"]])}"'
            elif c["type"] == "box":
                shape = f'type="box" size="{fmt(np.array(c["size"]) / 2)}"'
            else:
                raise ValueError(f"{link}: collision type {c['type']} not converted")
            pose = pose_attrs(c["origin_xyz"], c["origin_rpy"])
            if material is not None:
                self.w(f'<geom class="visual" {shape} {pose} material="{material}"/>')
            self.w(f'<geom class="collision" {shape} {pose}/>')

    def open_body(self, link: str, joint: str | None, extra: str = "") -> None:
        j = self.p["joints"][joint] if joint else None
        pose = pose_attrs(j["origin_xyz"], j["origin_rpy"]) if j else ""
        self.w(f'<body name="{link}"' + "".join(f" {t}" for t in (pose, extra) if t) + ">")
        self.depth += 1
        if j and j["type"] == "revolute":
            lim = j["limit"]
            self.w(
                f'<joint name="{joint}" axis="{fmt(j["axis"])}"'
                f' range="{fmt([lim["lower"], lim["upper"]])}"'
                f' damping="{fmt([j["dynamics"]["damping"]])}"/>'
            )
        self.inertial(link)

    def close_body(self) -> None:
        self.depth -= 1
        self.w("</body>")

    def site_from_joint(self, joint: str, name: str, cls: str = "frame") -> None:
        j = self.p["joints"][joint]
        self.w(
            f'<site name="{name}" class="{cls}" {pose_attrs(j["origin_xyz"], j["origin_rpy"])}/>'
        )

    def arm(self, side: str) -> None:
        s = side
        self.open_body(f"{s}_arm_mount", f"{s}_torso_arm_mount")
        self.open_body(f"{s}_upper_shoulder", f"{s}_s0")
        self.urdf_geoms(f"{s}_upper_shoulder", "baxter_red")
        self.open_body(f"{s}_lower_shoulder", f"{s}_s1")
        self.urdf_geoms(f"{s}_lower_shoulder", "baxter_dark")
        self.open_body(f"{s}_upper_elbow", f"{s}_e0")
        self.urdf_geoms(f"{s}_upper_elbow", "baxter_dark")
        self.open_body(f"{s}_lower_elbow", f"{s}_e1")
        self.urdf_geoms(f"{s}_lower_elbow", "baxter_dark")
        self.open_body(f"{s}_upper_forearm", f"{s}_w0")
        self.urdf_geoms(f"{s}_upper_forearm", "baxter_dark")
        self.open_body(f"{s}_lower_forearm", f"{s}_w1")
        self.urdf_geoms(f"{s}_lower_forearm", "baxter_dark")
        self.open_body(f"{s}_wrist", f"{s}_w2")
        self.urdf_geoms(f"{s}_wrist", "baxter_dark")
        self.open_body(f"{s}_hand", f"{s}_hand")
        self.urdf_geoms(f"{s}_hand", "baxter_gray")
        self.w(f'<site name="{s}_hand" class="frame"/>')
        if s == "right":
            self.w('<site name="right_wrist_ft" class="frame"/>')
        self.site_from_joint(f"{s}_hand_camera", f"{s}_hand_camera", "sensor_frame")
        self.site_from_joint(f"{s}_hand_range", f"{s}_hand_range", "sensor_frame")
        self.site_from_joint(f"{s}_hand_accelerometer", f"{s}_hand_accelerometer", "sensor_frame")
        self.site_from_joint(
            f"{s}_endpoint", f"{s}_gripper", "sensor_frame"
        )  # gripper_base is identity
        self.close_body()  # hand
        self.close_body()  # wrist
        self.close_body()  # lower_forearm
        self.close_body()  # upper_forearm
        self.open_body(f"{s}_upper_forearm_visual", f"{s}_w0_fixed")
        self.urdf_geoms(f"{s}_upper_forearm_visual", "baxter_red")
        self.close_body()
        self.close_body()  # lower_elbow
        self.close_body()  # upper_elbow
        self.open_body(f"{s}_upper_elbow_visual", f"{s}_e0_fixed")
        self.urdf_geoms(f"{s}_upper_elbow_visual", "baxter_red")
        self.close_body()
        self.close_body()  # lower_shoulder
        self.close_body()  # upper_shoulder
        self.close_body()  # arm_mount

    def build(self) -> str:
        w = self.w
        w('<mujoco model="rethink_robotics_baxter">')
        self.depth += 1
        w("<!-- Rethink Robotics Baxter, from baxter_common baxter_description/urdf/baxter.urdf")
        w("     (BSD-3-Clause, see LICENSE and README.md). Generated by tools/generate.py. -->")
        w('<compiler angle="radian" autolimits="true" balanceinertia="false"/>')
        w('<option integrator="implicitfast"/>')
        w("<default>")
        self.depth += 1
        w('<default class="baxter">')
        self.depth += 1
        w('<site group="4" size="0.01" rgba="1 0.5 0 1"/>')
        w('<default class="visual"><geom group="2" contype="0" conaffinity="0"/></default>')
        w('<default class="collision"><geom group="3" rgba="0.5 0.6 0.7 1"/></default>')
        w('<default class="frame"><site type="sphere" size="0.01"/></default>')
        w('<default class="sensor_frame"><site type="sphere" size="0.005" group="5"/></default>')
        self.depth -= 1
        w("</default>")
        self.depth -= 1
        w("</default>")
        w("<asset>")
        w('  <material name="baxter_red" rgba="0.62 0.07 0.07 1" specular="0.3" shininess="0.4"/>')
        w('  <material name="baxter_dark" rgba="0.13 0.13 0.14 1" specular="0.3" shininess="0.4"/>')
        w('  <material name="baxter_gray" rgba="0.45 0.45 0.47 1" specular="0.3"/>')
        w('  <material name="baxter_screen" rgba="0.95 0.55 0.10 1" emission="0.3"/>')
        w("</asset>")
        w("<worldbody>")
        self.depth += 1
        w(f'<body name="torso" childclass="baxter" pos="0 0 {TORSO_Z}">')
        self.depth += 1
        self.inertial("torso")
        # The URDF torso and pedestal collisions are meshes (not copied): primitives stand in.
        self.primitive("box", "0.13 0.15 0.34", "-0.04 0 0.26", "baxter_dark")  # torso
        self.primitive("cylinder", "0.05 0.05", "0.03 0 0.64", "baxter_dark", collide=False)  # neck
        w('<body name="pedestal">')
        self.depth += 1
        self.inertial("pedestal")
        self.primitive("cylinder", "0.11 0.375", "-0.03 0 -0.455", "baxter_dark")  # column
        self.primitive("box", "0.3 0.3 0.05", f"-0.03 0 {fmt([-TORSO_Z + 0.05])}", "baxter_gray")
        self.close_body()
        # head_pan is fixed at 0 here (see README); head and screen keep their URDF inertials.
        head_pos = fmt(self.p["joints"]["head_pan"]["origin_xyz"])
        self.open_body("head", None, extra=f'pos="{head_pos}"')
        self.open_body("screen", "head_nod")
        self.primitive("box", "0.14 0.1 0.012", "0 0 -0.012", "baxter_dark", collide=False)
        self.primitive("box", "0.12 0.08 0.002", "0 0 0.001", "baxter_screen", collide=False)
        self.close_body()
        self.close_body()
        # The head's URDF collision: two r = 0.22 m spheres (collision group only, not drawn).
        for k in (1, 2):
            self.open_body(f"collision_head_link_{k}", f"collision_head_{k}")
            self.urdf_geoms(f"collision_head_link_{k}", None)
            self.close_body()
        for side in SIDES:
            self.arm(side)
        self.depth -= 1
        w("</body>")
        self.depth -= 1
        w("</worldbody>")
        self.contacts()
        w("<actuator>")
        for side in SIDES:
            for jn in ARM_JOINTS:
                eff = self.p["joints"][f"{side}_{jn}"]["limit"]["effort"]
                w(
                    f'  <motor name="{side}_{jn}" joint="{side}_{jn}"'
                    f' ctrlrange="{fmt([-eff, eff])}"/>'
                )
        w("</actuator>")
        w("<sensor>")
        w('  <force name="right_wrist_force" site="right_wrist_ft"/>')
        w('  <torque name="right_wrist_torque" site="right_wrist_ft"/>')
        w("</sensor>")
        w("<keyframe>")
        home = HOME["right"] + HOME["left"]
        w(f'  <key name="home" qpos="{fmt(home)}" ctrl="{fmt([0] * 14)}"/>')
        w(f'  <key name="zero" qpos="{fmt([0] * 14)}" ctrl="{fmt([0] * 14)}"/>')
        w("</keyframe>")
        self.depth -= 1
        w("</mujoco>")
        return "\n".join(self.lines) + "\n"

    def contacts(self) -> None:
        pairs = []
        for s in SIDES:
            pairs += [("torso", f"{s}_upper_shoulder"), ("torso", f"{s}_lower_shoulder")]
            for a, b in EXCLUDE_ARM:
                pairs.append((f"{s}_{a}", f"{s}_{b}"))
        self.w("<contact>")
        for a, b in pairs:
            self.w(f'  <exclude body1="{a}" body2="{b}"/>')
        self.w("</contact>")


# Pairs of bodies of one arm whose URDF cylinders overlap at rest or as a joint between them moves.
EXCLUDE_ARM = [
    ("upper_shoulder", "upper_elbow"),
    ("upper_shoulder", "upper_elbow_visual"),
    ("upper_elbow", "upper_elbow_visual"),
    ("upper_elbow_visual", "lower_elbow"),
    ("upper_elbow", "upper_forearm"),
    ("upper_elbow_visual", "upper_forearm"),
    ("upper_elbow_visual", "upper_forearm_visual"),
    ("upper_forearm", "upper_forearm_visual"),
    ("upper_forearm_visual", "lower_forearm"),
    ("lower_elbow", "lower_forearm"),
    ("upper_forearm", "wrist"),
    ("upper_forearm_visual", "wrist"),
    ("lower_forearm", "hand"),
]


if __name__ == "__main__":
    params = json.load(open(sys.argv[1]))
    sys.stdout.write(Writer(params).build())
