"""Write tests/data/baxter_urdf_reference.json from the raw baxter.urdf (a development tool).

The reference is parsed straight from the URDF XML with xml.etree, independently of
baxter_params.json (which the MJCF generator reads), so the tests compare two separate
readings of the same source.

Usage:

    python baxter_assets/tools/extract_reference.py baxter.urdf baxter_params.json OUT.json

(baxter_params.json is read only for the DH table, a second, independent kinematic description.)
"""

import json
import sys
import xml.etree.ElementTree as ET


def _floats(text: str | None, n: int) -> list[float]:
    if text is None:
        return [0.0] * n
    values = [float(v) for v in text.split()]
    assert len(values) == n, text
    return values


def _attr(elem: ET.Element | None, key: str) -> str:
    """Attribute ``key`` of ``elem``; a missing element or attribute is a malformed URDF."""
    value = None if elem is None else elem.get(key)
    if value is None:
        raise ValueError(f"URDF element {elem!r} lacks attribute {key!r}")
    return value


def _origin(elem: ET.Element | None) -> dict:
    origin = None if elem is None else elem.find("origin")
    if origin is None:
        return {"xyz": [0.0, 0.0, 0.0], "rpy": [0.0, 0.0, 0.0]}
    return {"xyz": _floats(origin.get("xyz"), 3), "rpy": _floats(origin.get("rpy"), 3)}


def main(urdf_path: str, params_path: str, out_path: str) -> None:
    root = ET.parse(urdf_path).getroot()
    links: dict[str, dict] = {}
    for link in root.findall("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        inertia = inertial.find("inertia")
        assert inertia is not None
        o = _origin(inertial)
        links[_attr(link, "name")] = {
            "mass": float(_attr(inertial.find("mass"), "value")),
            "com": o["xyz"],
            "inertial_rpy": o["rpy"],
            "inertia": {
                k: float(_attr(inertia, k)) for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")
            },
        }
    joints: dict[str, dict] = {}
    for joint in root.findall("joint"):
        o = _origin(joint)
        entry: dict[str, object] = {
            "type": joint.get("type"),
            "parent": _attr(joint.find("parent"), "link"),
            "child": _attr(joint.find("child"), "link"),
            "origin_xyz": o["xyz"],
            "origin_rpy": o["rpy"],
        }
        axis = joint.find("axis")
        if axis is not None:
            entry["axis"] = _floats(axis.get("xyz"), 3)
        limit = joint.find("limit")
        if limit is not None:
            entry["limit"] = {
                k: float(_attr(limit, k)) for k in ("lower", "upper", "effort", "velocity")
            }
        dyn = joint.find("dynamics")
        if dyn is not None:
            entry["damping"] = float(dyn.get("damping", "0"))
        joints[_attr(joint, "name")] = entry
    params = json.load(open(params_path))
    dh = params["dh"]["urdf_derived_exact"]
    out = {
        "source": "RethinkRobotics/baxter_common@6c4b0f375fe4e356a3b12df26ef7c0d5e58df86e "
        "baxter_description/urdf/baxter.urdf (BSD-3-Clause), parsed with xml.etree; "
        "dh from baxter_params.json dh.urdf_derived_exact",
        "torso_world_pos": [0.0, 0.0, 0.93],
        "torso_world_pos_note": "choice of this model, not in the URDF "
        "(baxter_simulator spawns the base at z = 0.93 m)",
        "gravity": [0.0, 0.0, -9.81],
        "links": links,
        "joints": joints,
        "dh": {
            "columns": dh["columns"],
            "rows": dh["rows"],
            "convention": params["dh"]["convention"],
            "base_in_torso": dh["base_transform_in_torso_frame"],
        },
    }
    with open(out_path, "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main(*sys.argv[1:4])
