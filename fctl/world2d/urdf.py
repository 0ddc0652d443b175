"""A robot's collision geometry from its URDF, as solids posed in the base link's frame.

Every link's ``<collision>`` elements, placed through the joint tree from the root link with
every joint at its zero position (a wheel's spin does not change a cylinder's cross-section).
Boxes, cylinders and spheres are read; a mesh or any other geometry is refused with the
element's link named, since its cross-section would need the mesh file's triangles.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from fctl.errors import ConfigError
from fctl.geometry import FloatArray

KINDS = ("box", "cylinder", "sphere")


@dataclass(frozen=True)
class Solid:
    """One collision solid: ``kind`` with ``size`` (box: full sizes x, y, z; cylinder: radius,
    length; sphere: radius), at ``origin`` (3,) turned by ``rotation`` (3, 3) in the base frame."""

    kind: str
    size: tuple[float, ...]
    origin: FloatArray
    rotation: FloatArray
    link: str


def rpy_matrix(roll: float, pitch: float, yaw: float) -> FloatArray:
    """URDF's fixed-axis roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


@lru_cache(maxsize=32)
def collision_solids(path: Path) -> tuple[Solid, ...]:
    """Every collision solid of the URDF at ``path``, in its root link's frame."""
    where = str(path)
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as error:
        raise ConfigError(f"cannot read the URDF: {error}", path=where) from None
    links = {link.get("name", ""): link for link in root.findall("link")}
    children: dict[str, list[ET.Element]] = {}
    child_links = set()
    for joint in root.findall("joint"):
        parent = joint.find("parent")
        child = joint.find("child")
        if parent is None or child is None:
            raise ConfigError(f"joint {joint.get('name')!r} lacks a parent or child", path=where)
        children.setdefault(parent.get("link", ""), []).append(joint)
        child_links.add(child.get("link", ""))
    roots = [name for name in links if name not in child_links]
    if len(roots) != 1:
        raise ConfigError(f"expected one root link, found {roots}", path=where)
    solids: list[Solid] = []
    stack = [(roots[0], np.zeros(3), np.eye(3))]
    while stack:
        name, pos, rot = stack.pop()
        if name not in links:
            raise ConfigError(f"a joint names the missing link {name!r}", path=where)
        for element in links[name].findall("collision"):
            solids.append(_solid(element, name, pos, rot, where))
        for joint in children.get(name, []):
            offset, turn = _origin(joint, where)
            stack.append((joint.find("child").get("link", ""), pos + rot @ offset, rot @ turn))  # type: ignore[union-attr]
    return tuple(solids)


def _origin(element: ET.Element, where: str) -> tuple[FloatArray, FloatArray]:
    node = element.find("origin")
    if node is None:
        return np.zeros(3), np.eye(3)
    xyz = _floats(node.get("xyz", "0 0 0"), 3, where)
    rpy = _floats(node.get("rpy", "0 0 0"), 3, where)
    return np.array(xyz), rpy_matrix(*rpy)


def _solid(element: ET.Element, link: str, pos: FloatArray, rot: FloatArray, where: str) -> Solid:
    offset, turn = _origin(element, where)
    geometry = element.find("geometry")
    shape = None if geometry is None or not len(geometry) else geometry[0]
    if shape is None or shape.tag not in KINDS:
        tag = "nothing" if shape is None else f"a {shape.tag}"
        raise ConfigError(
            f"link {link!r} has {tag} as collision geometry; the 2-D world reads only "
            f"{', '.join(KINDS)}",
            path=where,
            hint="give the kinematic URDF a box or cylinder collision shape",
        )
    if shape.tag == "box":
        size = _floats(shape.get("size", ""), 3, where)
    elif shape.tag == "cylinder":
        size = (_positive(shape, "radius", where), _positive(shape, "length", where))
    else:
        size = (_positive(shape, "radius", where),)
    return Solid(shape.tag, tuple(size), pos + rot @ offset, rot @ turn, link)


def _floats(text: str, n: int, where: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split())
    except ValueError:
        values = ()
    if len(values) != n or not all(math.isfinite(v) for v in values):
        raise ConfigError(f"expected {n} numbers, got {text!r}", path=where)
    return values


def _positive(shape: ET.Element, key: str, where: str) -> float:
    (value,) = _floats(shape.get(key, ""), 1, where)
    if value <= 0.0:
        raise ConfigError(f"a {shape.tag}'s {key} must be positive, got {value}", path=where)
    return value
