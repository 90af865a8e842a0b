"""One MuJoCo-XML model of two Panda arms and the table, with capsule collision geometry, for the placo filter.

Kinematics (joint origins, axes, limits) are read from example-robot-data's Panda URDF, so the filter's arms are
the follower's arms. Collision shapes are capsules (MJCF has them natively; URDF does not), sized by hand to
enclose each link: fingers and hand included, so the two grippers also keep apart. The arms hang under one fixed
root body that also holds the table top, because pinocchio's MJCF reader builds one kinematic tree.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Sequence

import numpy as np

# Capsules per link, in the link's frame: (from xyz, to xyz, radius m). Hand/finger capsules are in the
# `panda_hand` frame (the flange, turned -45° about z like the real hand).
PANDA_CAPSULES: dict[str, list[tuple[tuple, tuple, float]]] = {
    "panda_link0": [((-0.04, 0, 0.03), (0, 0, 0.18), 0.09)],
    "panda_link1": [((0, 0, -0.19), (0, 0, -0.03), 0.08)],
    "panda_link2": [((0, 0, -0.06), (0, 0, 0.06), 0.08), ((0, 0, 0), (0, -0.20, 0), 0.075)],
    "panda_link3": [((0, 0, -0.12), (0, 0, 0), 0.075), ((0, 0, 0), (0.0825, 0, 0), 0.07)],
    "panda_link4": [((0, 0, -0.06), (0, 0, 0.06), 0.075), ((0, 0, 0), (-0.0825, 0.10, 0), 0.07)],
    "panda_link5": [((0, 0, -0.284), (0, 0, -0.03), 0.06)],
    "panda_link6": [((0, 0, -0.03), (0, 0, 0.03), 0.06), ((0, 0, 0), (0.088, 0, 0), 0.055)],
    "panda_link7": [((0, 0, -0.02), (0, 0, 0.08), 0.055)],
    "panda_hand": [((0, -0.09, 0.04), (0, 0.09, 0.04), 0.035), ((0, 0, 0.05), (0, 0, 0.095), 0.025)],
}
# Links near the base that sit on the table by construction: never checked against it.
TABLE_EXEMPT = ("panda_link0", "panda_link1")
TABLE_GEOM = "fixed_root_0"  # pinocchio names a geom <body>_<index>; the table is the root body's only geom
LINK_CHAIN = [f"panda_link{i}" for i in range(8)]


def panda_urdf_path() -> Path:
    import site
    import sys

    for root in [Path(p) for p in sys.path if p] + [Path(p) for p in site.getsitepackages()]:
        path = root / "cmeel.prefix/share/example-robot-data/robots/panda_description/urdf/panda.urdf"
        if path.exists():
            return path
    from factr_api.errors import FactrError

    raise FactrError("the bimanual collision filter needs example-robot-data (pip install example-robot-data)")


def _rpy_to_quat(rpy: Sequence[float]) -> np.ndarray:
    """URDF rpy (fixed-axis X, Y, Z) -> MuJoCo quaternion (w, x, y, z)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = (math.cos(r / 2), math.sin(r / 2), math.cos(p / 2), math.sin(p / 2),
                              math.cos(y / 2), math.sin(y / 2))
    return np.array([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                     cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy])


def _fmt(values) -> str:
    return " ".join(f"{float(v):.9g}" for v in values)


def _joints(urdf: Path) -> dict[str, dict]:
    """child link -> {name, parent, xyz, rpy, axis, lower, upper, velocity} for the Panda's arm joints."""
    out = {}
    for j in ET.parse(urdf).getroot().iter("joint"):
        origin = j.find("origin")
        limit = j.find("limit")
        axis = j.find("axis")
        out[j.find("child").get("link")] = {
            "name": j.get("name"), "type": j.get("type"), "parent": j.find("parent").get("link"),
            "xyz": [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()],
            "rpy": [float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()],
            "axis": axis.get("xyz") if axis is not None else "0 0 1",
            "lower": float(limit.get("lower", 0)) if limit is not None else 0.0,
            "upper": float(limit.get("upper", 0)) if limit is not None else 0.0,
        }
    return out


def bimanual_mjcf(prefixes: Sequence[str], bases: Sequence[Sequence[float]], table_height, table_margin: float,
                  min_distance: float):
    """MJCF text and the collision pairs (geom names) to check. `bases`: per arm [x, y, z, yaw] in the world."""
    joints = _joints(panda_urdf_path())
    root = ET.Element("mujoco", model="factr_bimanual")
    ET.SubElement(root, "compiler", angle="radian")
    world = ET.SubElement(ET.SubElement(root, "worldbody"), "body", name="fixed_root")
    arm_geoms: list[list[tuple[str, str]]] = []
    if table_height is not None:
        # placo keeps one margin (min_distance) for every pair: raising the modelled table top by the difference
        # makes the clearance to the real table `table_margin`.
        top = table_height + table_margin - min_distance
        ET.SubElement(world, "geom", name="table", type="box", size="1.2 1.2 0.05",
                      pos=_fmt([0.5, 0.0, top - 0.05]))
    for prefix, base in zip(prefixes, bases):
        x, y, z, yaw = base
        body = ET.SubElement(world, "body", name=f"{prefix}panda_link0", pos=_fmt([x, y, z]),
                             quat=_fmt(_rpy_to_quat([0, 0, yaw])))
        geoms = []
        parent = body
        for link in LINK_CHAIN:
            if link != "panda_link0":
                j = joints[link]
                parent = ET.SubElement(parent, "body", name=prefix + link, pos=_fmt(j["xyz"]),
                                       quat=_fmt(_rpy_to_quat(j["rpy"])))
                ET.SubElement(parent, "joint", name=prefix + j["name"], type="hinge", axis=j["axis"],
                              range=_fmt([j["lower"], j["upper"]]))
            geoms += _capsules(parent, prefix, link)
        flange = joints["panda_link8"]
        hand_rpy = joints["panda_hand"]["rpy"]
        hand = ET.SubElement(parent, "body", name=prefix + "panda_hand", pos=_fmt(flange["xyz"]),
                             quat=_fmt(_rpy_to_quat(hand_rpy)))
        geoms += _capsules(hand, prefix, "panda_hand")
        arm_geoms.append(geoms)
    for body in root.iter("body"):
        if body.get("name") != "fixed_root" and body.find("geom") is not None:
            ET.SubElement(body, "inertial", pos="0 0 0", mass="0.5", diaginertia="0.001 0.001 0.001")
    pairs = [(a, b) for a, _ in arm_geoms[0] for b, _ in arm_geoms[1]]
    if table_height is not None:
        pairs += [(TABLE_GEOM, g) for geoms in arm_geoms for g, link in geoms if link not in TABLE_EXEMPT]
    return ET.tostring(root, encoding="unicode"), pairs


def _capsules(body, prefix: str, link: str) -> list[tuple[str, str]]:
    out = []
    for k, (a, b, radius) in enumerate(PANDA_CAPSULES[link]):
        name = f"{prefix}{link}_{k}"  # the name pinocchio's MJCF reader gives it: <body>_<index in body>
        ET.SubElement(body, "geom", name=name, type="capsule", fromto=_fmt([*a, *b]), size=f"{radius:.6g}")
        out.append((name, link))
    return out


def joint_names(prefix: str) -> list[str]:
    return [f"{prefix}panda_joint{i}" for i in range(1, 8)]
