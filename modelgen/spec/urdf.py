"""URDF source for a spec: the chain ``base`` → ``tip`` of a URDF becomes the model.

Every joint of the subtree below ``base`` that is not on the path to ``tip`` is locked at
zero (a fixed joint), so the bodies hanging off the chain keep their mass. ``continuous``
joints are revolute. URDF ``<dynamics damping friction>`` become viscous and Coulomb friction.
Inertias given in a rotated inertial frame are rotated into the link frame: I = R I' Rᵀ.
"""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from modelgen.errors import did_you_mean
from modelgen.spec.reader import Reader
from modelgen.spec.types import Friction, Inertial, Joint
from modelgen.spec.rotation import rpy_matrix

SCHEME = "example-robot-data://"


@dataclasses.dataclass
class UrdfChain:
    base: str
    joints: tuple[Joint, ...]
    links: dict


def example_robot_data_dir() -> Path:
    """The ``robots`` folder that the ``example-robot-data`` wheel installs."""
    from importlib import metadata
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        raise FileNotFoundError("the package example-robot-data is not installed (pip install example-robot-data)")
    return Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots"))


def resolve_urdf(ref: str, spec_path: Path) -> Path:
    if ref.startswith(SCHEME):
        return example_robot_data_dir() / ref[len(SCHEME):]
    return (spec_path.parent / ref).resolve()


def load_urdf_chain(r: Reader, data: dict, spec_path: Path) -> UrdfChain:
    ref = data["urdf"]
    if not isinstance(ref, str):
        r.fail("urdf", ref, f"expected a path relative to the spec or {SCHEME}<path>")
    try:
        path = resolve_urdf(ref, spec_path)
    except FileNotFoundError as exc:
        r.fail("urdf", ref, str(exc))
    if not path.is_file():
        r.fail("urdf", ref, f"URDF file not found: {path}")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        r.fail("urdf", ref, f"invalid URDF XML: {exc}")
    links = {el.get("name"): el for el in root.findall("link")}
    joints = {el.get("name"): el for el in root.findall("joint")}
    child_of = {j.find("child").get("link"): j for j in joints.values()}
    roots = [name for name in links if name not in child_of]
    base = data.get("base", roots[0] if roots else None)
    tip = data["tip"]
    for key, name in (("base", base), ("tip", tip)):
        if name not in links:
            r.fail(key, name, f"no link '{name}' in {path.name}{did_you_mean(str(name), links)}")
    chain, node = [], tip
    while node != base:
        if node not in child_of:
            r.fail("tip", tip, f"link '{tip}' is not below base '{base}' in {path.name}")
        chain.append(child_of[node].get("name"))
        node = child_of[node].find("parent").get("link")
    on_chain = set(chain)
    ordered, stack = [], [base]
    children: dict[str, list] = {}
    for j in joints.values():
        children.setdefault(j.find("parent").get("link"), []).append(j)
    while stack:  # depth-first, in file order, parents before children
        link = stack.pop(0)
        kids = children.get(link, [])
        ordered.extend(kids)
        stack = [k.find("child").get("link") for k in kids] + stack
    out_joints, out_links = [], {base: _inertial(r, links[base], "base")}
    for el in ordered:
        name = el.get("name")
        jtype = el.get("type")
        if name in on_chain:
            if jtype == "continuous":
                jtype = "revolute"
            if jtype not in ("revolute", "prismatic", "fixed"):
                r.fail("tip", tip, f"joint '{name}' on the chain has type '{jtype}', which is not supported")
        else:
            jtype = "fixed"
        xyz, rpy = _origin(el)
        axis_el = el.find("axis")
        axis = tuple(float(x) for x in axis_el.get("xyz").split()) if axis_el is not None else (1.0, 0.0, 0.0)
        if jtype != "fixed":
            axis = tuple(float(a) for a in np.asarray(axis) / np.linalg.norm(axis))
        dyn = el.find("dynamics")
        friction = Friction()
        if dyn is not None and jtype != "fixed":
            friction = Friction(viscous=float(dyn.get("damping", 0.0)), coulomb=float(dyn.get("friction", 0.0)))
        child = el.find("child").get("link")
        out_links[child] = _inertial(r, links[child], child)
        out_joints.append(Joint(name=name, type=jtype, parent=el.find("parent").get("link"), child=child,
                                xyz=xyz, rpy=rpy, axis=axis if jtype != "fixed" else (0.0, 0.0, 1.0),
                                friction=friction))
    return UrdfChain(base=base, joints=tuple(out_joints), links=out_links)


def _origin(el) -> tuple[tuple[float, ...], tuple[float, ...]]:
    o = el.find("origin")
    if o is None:
        return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    xyz = tuple(float(x) for x in o.get("xyz", "0 0 0").split())
    rpy = tuple(float(x) for x in o.get("rpy", "0 0 0").split())
    return xyz, rpy


def _inertial(r: Reader, link_el, name: str) -> Inertial | None:
    el = link_el.find("inertial")
    if el is None:
        return None
    mass = float(el.find("mass").get("value"))
    if mass < 0:
        r.fail("urdf", name, f"link '{name}' has mass {mass} < 0")
    if mass == 0:
        return None
    xyz, rpy = _origin(el)
    i = el.find("inertia")
    g = {k: float(i.get(k, 0.0)) for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")}
    inertia = np.array([[g["ixx"], g["ixy"], g["ixz"]], [g["ixy"], g["iyy"], g["iyz"]], [g["ixz"], g["iyz"], g["izz"]]])
    rot = rpy_matrix(*rpy)
    inertia = rot @ inertia @ rot.T
    six = (inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2])
    return Inertial(mass=mass, com=xyz, inertia=tuple(float(x) for x in six))
