"""URDF source for a spec: the chains ``base`` → ``tips`` of a URDF (or its whole tree) become the model.

``tip: t`` is ``tips: [t]``. Every joint on a path ``base`` → tip moves; every other joint of the
subtree below ``base`` is locked at zero (a fixed joint), so the bodies hanging off the chains keep
their mass. With neither ``tip`` nor ``tips`` every joint below ``base`` moves. The frame ``tip``
(the default of ``fk``, ``jacobian``, ...) is the first named tip link; for the whole tree, the leaf
reached through the most moving joints (the first such leaf in file order). ``continuous`` joints are
revolute. URDF ``<dynamics damping friction>`` become viscous and Coulomb friction; ``<limit lower
upper velocity effort>`` becomes the joint's :class:`Limits` (see :func:`_limits`). Inertias given in
a rotated inertial frame are rotated into the link frame: I = R I' Rᵀ.

``<mimic joint="m" multiplier="k" offset="c"/>`` (q = k·q_m + c, mimic chains composed) becomes a
:class:`Coupling` to the chain joint it finally follows; a mimic joint off the chain whose master is
on it moves with it. A mimic joint whose master is locked (off the chain, or fixed) is locked too,
at q = c. A ``<mimic>`` inside a fixed joint (reduced URDFs keep them) has nothing to couple.

The whole file is validated, not only the chain: a malformed element anywhere raises a
:class:`SpecError` at the URDF's own line (``joint[name=j2].origin@xyz=1 2: ...``). The XML is
read by :mod:`modelgen.spec.urdf_xml` (size and element limits, no DTD or entities).
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np

from modelgen.errors import SpecError, did_you_mean
from modelgen.rotation import rpy_matrix
from modelgen.spec.reader import Reader
from modelgen.spec.types import Coupling, Friction, Inertial, Joint, Limits
from modelgen.spec.urdf_xml import Element, read_xml

SCHEME = "example-robot-data://"
MOVING = ("revolute", "continuous", "prismatic")
URDF_TYPES = MOVING + ("fixed", "floating", "planar")
INERTIA_KEYS = ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")
AXIS_MIN_NORM = 1e-6
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_ZERO3 = (0.0, 0.0, 0.0)


@dataclasses.dataclass
class UrdfChain:
    """The subtree below ``base`` as spec joints (parents first), its links and the mimic couplings.

    Parameters
    ----------
    base : str
        The base link.
    joints : tuple of Joint
        The joints below ``base``, parents first.
    links : dict
        Link name → its :class:`~modelgen.spec.types.Inertial` (or None).
    couplings : tuple of Coupling, optional
        The mimic couplings.
    tips : tuple of str, optional
        The tips as named (empty: the whole tree moves).
    tip : str or None, optional
        The link the frame 'tip' aliases.
    """

    base: str
    joints: tuple[Joint, ...]
    links: dict
    couplings: tuple[Coupling, ...] = ()
    tips: tuple[str, ...] = ()
    tip: str | None = None


@dataclasses.dataclass
class _Joint:
    el: Element
    path: str
    name: str
    type: str
    parent: str
    child: str
    xyz: tuple[float, ...]
    rpy: tuple[float, ...]
    axis: tuple[float, ...]
    friction: Friction
    mimic: tuple[str, float, float, Element] | None  # master, multiplier, offset, <mimic>
    limits: Limits = Limits()


def example_robot_data_dir() -> Path:
    """The ``robots`` folder that the ``example-robot-data`` wheel installs.

    Returns
    -------
    Path
        The folder.

    Raises
    ------
    FileNotFoundError
        The package example-robot-data is not installed.
    """
    from importlib import metadata

    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        raise FileNotFoundError(
            "the package example-robot-data is not installed (pip install example-robot-data)"
        ) from None
    return Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots"))


def resolve_urdf(ref: str, spec_path: Path) -> Path:
    """The file a spec's ``urdf:`` names: ``example-robot-data://<path>`` or relative to the spec.

    Parameters
    ----------
    ref : str
        The ``urdf:`` value.
    spec_path : Path
        Path of the YAML spec.

    Returns
    -------
    Path
        The URDF file (not checked to exist).

    Raises
    ------
    FileNotFoundError
        ``ref`` names example-robot-data, which is not installed.
    """
    if ref.startswith(SCHEME):
        return example_robot_data_dir() / ref[len(SCHEME) :]
    return (spec_path.parent / ref).resolve()


def load_urdf_chain(r: Reader, data: dict, spec_path: Path) -> UrdfChain:
    """Read the URDF that ``data['urdf']`` names and return the subtree below ``base``.

    Parameters
    ----------
    r : Reader
        Reader of the YAML spec (errors about ``urdf``, ``base``, ``tip``/``tips``, ``couplings`` keys).
    data : dict
        The parsed YAML spec.
    spec_path : Path
        Path of the YAML spec (relative URDF paths start there).

    Returns
    -------
    UrdfChain
        The subtree below ``base``, its links, mimic couplings and tips.

    Raises
    ------
    SpecError
        at the YAML line for a bad ``urdf``/``base``/``tip``/``tips``/``couplings`` entry, at the URDF's
        own line for a malformed URDF.
    """
    ref = data["urdf"]
    if not isinstance(ref, str):
        r.fail("urdf", ref, f"expected a path relative to the spec or {SCHEME}<path>")
    try:
        path = resolve_urdf(ref, spec_path)
        found = path.is_file()
    except FileNotFoundError as exc:
        r.fail("urdf", ref, str(exc))
    except (OSError, ValueError) as exc:  # a name too long, a NUL byte
        r.fail("urdf", ref, f"not a usable file path ({getattr(exc, 'strerror', None) or exc})")
    if not found:
        r.fail("urdf", ref, f"URDF file not found: {path}")
    u = _File(str(path))
    root = read_xml(path, u.shown)
    if root.tag != "robot":
        u.fail(root, root.tag, None, "the root element of a URDF must be <robot>")
    links = _links(u, root)
    joints = _joints(u, root, links)
    child_of = _child_of(u, joints)
    _check_acyclic(u, child_of, links)
    mimic = _resolve_mimics(u, joints)

    roots = [name for name in links if name not in child_of]
    if "base" in data:
        base = data["base"]
    elif len(roots) > 1:
        u.fail(root, "robot", None, f"several root links ({_listing(roots)}); choose one with 'base:' in the spec")
    else:
        base = roots[0]
    if not isinstance(base, str):
        r.fail("base", base, "expected a link name")
    if base not in links:
        r.fail("base", base, f"no link '{base}' in {path.name}{_hint(base, links)}")
    tips = _tip_keys(r, data, path.name, links)

    children: dict[str, list[_Joint]] = {}
    for j in joints.values():
        children.setdefault(j.parent, []).append(j)
    ordered, stack = [], list(reversed(children.get(base, [])))
    while stack:  # depth first: each joint followed by its subtree, children in file order
        j = stack.pop()
        ordered.append(j)
        stack.extend(reversed(children.get(j.child, [])))

    on_chain: set[str] = set()
    below = {base}  # links known to be below base (each walked once: O(links) for any number of tips)
    for key, tip in tips:
        node, walk = tip, []
        while node not in below:
            if node not in child_of:
                r.fail(key, tip, f"link '{tip}' is not below base '{base}' in {path.name}")
            walk.append(node)
            on_chain.add(child_of[node].name)
            node = child_of[node].parent
        below.update(walk)
    if not tips:  # the whole tree below base moves
        on_chain = {j.name for j in ordered}
    default_tip = tips[0][1] if tips else _deepest_leaf(base, ordered, children)
    where = (
        f"the chain {base} → {tips[0][1]}"
        if len(tips) == 1
        else f"the chains {base} → {_listing([t for _, t in tips])}"
        if tips
        else f"the tree below {base}"
    )

    out_joints, couplings, out_links = [], [], {base: links[base][1]}
    for j in ordered:
        out_links[j.child] = links[j.child][1]
        if j.name in mimic:
            master, ratio, offset = mimic[j.name]
            if master in on_chain and joints[master].type in MOVING and ratio != 0.0:
                couplings.append(Coupling(joint=j.name, master=master, ratio=ratio, offset=offset))
                out_joints.append(_moving(j))
            else:
                out_joints.append(_locked(j, offset))
        elif j.name in on_chain and j.type in MOVING:
            out_joints.append(_moving(j))
        elif j.name in on_chain and j.type != "fixed":
            u.fail(
                j.el,
                f"{j.path}@type",
                j.type,
                f"a {j.type} joint on {where} is not supported "
                "(only revolute, continuous, prismatic and fixed); choose a base or tips that avoid it",
            )
        else:
            out_joints.append(_locked(j, 0.0))
    if "tip" in out_links and default_tip != "tip":
        key = tips[0][0] if tips else "urdf"
        r.fail(
            key,
            tips[0][1] if tips else ref,
            f"{path.name} has a link named 'tip' below '{base}' that is not "
            f"the {'first tip' if tips else 'deepest leaf'} ('{_cut(default_tip)}'), but the frame 'tip' is "
            "that one; name the link 'tip' first in 'tips' (or as 'tip')",
        )
    _check_yaml_couplings(r, data, u, joints, couplings)
    return UrdfChain(
        base=base,
        joints=tuple(out_joints),
        links=out_links,
        couplings=tuple(couplings),
        tips=tuple(t for _, t in tips),
        tip=default_tip,
    )


def _tip_keys(r: Reader, data: dict, file: str, links: dict) -> list[tuple[str, str]]:
    """The named tips as (YAML key path, link): ``tip: t`` or ``tips: [t, ...]`` (not both; neither: [])."""
    if "tip" in data and "tips" in data:
        r.fail("tips", data["tips"], "give either 'tip' (one chain) or 'tips' (several), not both")
    if "tip" in data:
        named = [("tip", data["tip"])]
    elif "tips" in data:
        entries = data["tips"]
        if not isinstance(entries, list) or not entries:
            r.fail("tips", entries, "expected a non-empty list of link names (leave 'tips' out for the whole tree)")
        named = [(f"tips[{i}]", t) for i, t in enumerate(entries)]
    else:
        return []
    seen: dict[str, str] = {}
    for key, name in named:
        if not isinstance(name, str):
            r.fail(key, name, "expected a link name")
        r.name(name, key)
        if name not in links:
            r.fail(key, name, f"no link '{name}' in {file}{_hint(name, links)}")
        if name in seen:
            r.fail(key, name, f"listed twice (also {seen[name]})")
        seen[name] = key
    return named


def _deepest_leaf(base: str, ordered: list[_Joint], children: dict) -> str:
    """The leaf below ``base`` with the most moving joints on its path; the first in file order on ties."""
    depth, best = {base: 0}, None
    for j in ordered:  # parents before children
        depth[j.child] = depth[j.parent] + (j.type in MOVING)
    for j in sorted(ordered, key=lambda j: j.el.line):
        if j.child not in children and (best is None or depth[j.child] > depth[best]):
            best = j.child
    return best if best is not None else base


class _File:
    """Errors at the URDF's own lines, and typed reading of its attributes."""

    def __init__(self, shown: str):
        self.shown = shown

    def fail(self, el: Element, path: str, value, reason: str):
        raise SpecError(self.shown, el.line, path, value, reason)

    def one(self, parent: Element, tag: str, path: str, required: bool = False) -> Element | None:
        found = parent.findall(tag)
        if len(found) > 1:
            self.fail(found[1], f"{path}.{tag}", None, f"more than one <{tag}> (the first is at line {found[0].line})")
        if not found and required:
            self.fail(parent, path, None, f"missing <{tag}>")
        return found[0] if found else None

    def name(self, el: Element, attr: str, path: str) -> str:
        value = el.get(attr)
        if value is None or not value.strip():
            self.fail(el, f"{path}@{attr}", value, f"missing or empty attribute '{attr}'")
        return value

    def numbers(self, el: Element, attr: str, path: str, n: int, default: tuple | None = None) -> tuple[float, ...]:
        """``n`` finite decimal numbers separated by spaces (``default`` when the attribute is absent)."""
        text = el.get(attr)
        where = f"{path}@{attr}"
        if text is None:
            if default is None:
                self.fail(el, where, None, f"missing attribute '{attr}'")
            return default
        parts = text.split(maxsplit=n)
        expected = f"expected {n} numbers separated by spaces" if n > 1 else "expected a number"
        if len(parts) != n:
            got = "nothing" if not parts else f"more than {n}" if len(parts) > n else str(len(parts))
            self.fail(el, where, text, f"{expected}, got {got}")
        out = []
        for part in parts:
            if len(part) > 64 or not _NUMBER.fullmatch(part):
                hint = " (an unexpanded xacro? run xacro first)" if "$" in text else ""
                self.fail(el, where, text, f"'{_cut(part)}' is not a finite decimal number{hint}")
            x = float(part)
            if not math.isfinite(x):
                self.fail(el, where, text, f"'{_cut(part)}' is out of the range of a double")
            out.append(x)
        return tuple(out)


def _links(u: _File, root: Element) -> dict[str, tuple[Element, Inertial | None]]:
    links: dict[str, tuple[Element, Inertial | None]] = {}
    for k, el in enumerate(root.findall("link")):
        p = _where("link", el, k)
        name = u.name(el, "name", p)
        if name in links:
            u.fail(el, f"{p}@name", name, f"duplicate link name (first at line {links[name][0].line})")
        links[name] = (el, _inertial(u, el, p))
    if not links:
        u.fail(root, "robot", None, "the URDF has no <link>")
    return links


def _joints(u: _File, root: Element, links: dict) -> dict[str, _Joint]:
    joints: dict[str, _Joint] = {}
    for k, el in enumerate(root.findall("joint")):
        p = _where("joint", el, k)
        name = u.name(el, "name", p)
        if name in joints:
            u.fail(el, f"{p}@name", name, f"duplicate joint name (first at line {joints[name].el.line})")
        jtype = el.get("type")
        if jtype not in URDF_TYPES:
            u.fail(
                el,
                f"{p}@type",
                jtype,
                f"unknown joint type{_hint(jtype or '', URDF_TYPES)}; expected one of {', '.join(URDF_TYPES)}",
            )
        ends = []
        for end in ("parent", "child"):
            e = u.one(el, end, p, required=True)
            link = u.name(e, "link", f"{p}.{end}")
            if link not in links:
                u.fail(e, f"{p}.{end}@link", link, f"unknown link{_hint(link, links)}")
            ends.append(link)
        xyz, rpy = _origin(u, el, p)
        axis_el = u.one(el, "axis", p)
        axis = u.numbers(axis_el, "xyz", f"{p}.axis", 3) if axis_el is not None else (1.0, 0.0, 0.0)
        norm = math.hypot(*axis)  # no overflow warning for huge components
        if jtype not in ("fixed", "floating") and norm < AXIS_MIN_NORM:
            u.fail(axis_el, f"{p}.axis@xyz", axis_el.get("xyz"), f"the axis of a {jtype} joint must be non-zero")
        limit = u.one(el, "limit", p, required=jtype in ("revolute", "prismatic"))  # urdfdom insists
        limits = _limits(u, limit, jtype, f"{p}.limit") if limit is not None else Limits()
        friction = Friction()
        dyn = u.one(el, "dynamics", p)
        if dyn is not None:
            values = []
            for attr in ("damping", "friction"):
                (v,) = u.numbers(dyn, attr, f"{p}.dynamics", 1, (0.0,))
                if v < 0:
                    u.fail(dyn, f"{p}.dynamics@{attr}", v, "must be >= 0")
                values.append(v)
            friction = Friction(viscous=values[0], coulomb=values[1])
        mimic = None
        m = u.one(el, "mimic", p)
        if m is not None:
            if jtype not in MOVING + ("fixed",):
                u.fail(m, f"{p}.mimic", None, f"a {jtype} joint cannot mimic another joint")
            mimic = (
                u.name(m, "joint", f"{p}.mimic"),
                u.numbers(m, "multiplier", f"{p}.mimic", 1, (1.0,))[0],
                u.numbers(m, "offset", f"{p}.mimic", 1, (0.0,))[0],
                m,
            )
            if jtype == "fixed":  # a fixed joint has no coordinate to couple (reduced URDFs keep the tag)
                mimic = None
        joints[name] = _Joint(
            el,
            p,
            name,
            jtype,
            ends[0],
            ends[1],
            xyz,
            rpy,
            tuple(np.asarray(axis) / norm) if norm >= AXIS_MIN_NORM else axis,
            friction,
            mimic,
            limits,
        )
    return joints


def _limits(u: _File, el: Element, jtype: str, p: str) -> Limits:
    """``<limit effort velocity [lower upper]>`` (effort and velocity required, as urdfdom does).

    An omitted side, and ``lower == upper`` (urdfdom's 0, 0 for omitted bounds, as many URDFs
    write), is no position limit; a continuous joint has none. ``velocity``/``effort`` 0 (what
    URDFs without data write) is no limit. Negative velocity or effort, or lower > upper, is an error.
    """
    got = {}
    for attr in ("effort", "velocity", "lower", "upper"):
        v = u.numbers(el, attr, p, 1, None if attr in ("effort", "velocity") else ())
        got[attr] = v[0] if v else None
    for attr in ("effort", "velocity"):
        if got[attr] < 0:
            u.fail(el, f"{p}@{attr}", got[attr], "must be >= 0 (0: no limit)")
    lower, upper = got["lower"], got["upper"]
    if jtype in ("revolute", "prismatic") and lower is not None and upper is not None and lower > upper:
        u.fail(el, f"{p}@lower", lower, f"the lower limit is above the upper one ({upper})")
    if jtype == "continuous" or (lower is not None and lower == upper):
        lower = upper = None
    return Limits(
        lower=-math.inf if lower is None else lower,
        upper=math.inf if upper is None else upper,
        velocity=got["velocity"] or math.inf,
        effort=got["effort"] or math.inf,
    )


def _child_of(u: _File, joints: dict[str, _Joint]) -> dict[str, _Joint]:
    child_of: dict[str, _Joint] = {}
    for j in joints.values():
        if j.child in child_of:
            first = child_of[j.child]
            u.fail(
                j.el,
                f"{j.path}.child@link",
                j.child,
                f"link '{_cut(j.child)}' is already the child of joint "
                f"'{_cut(first.name)}' (line {first.el.line}); a link has one parent joint",
            )
        child_of[j.child] = j
    return child_of


def _check_acyclic(u: _File, child_of: dict[str, _Joint], links: dict) -> None:
    """Walk every link up to its root once (O(links)); a walk that meets itself is a cycle."""
    state: dict[str, int] = {}  # 1: on the current walk, 2: reaches a root
    for start in links:
        walk, node = [], start
        while node not in state and node in child_of:
            state[node] = 1
            walk.append(node)
            node = child_of[node].parent
        if state.get(node) == 1:
            loop = [child_of[link] for link in reversed(walk[walk.index(node) :])]
            first = min(loop, key=lambda j: j.el.line)
            text = _listing([f"{j.name} ({j.parent} → {j.child})" for j in loop], " → ")
            u.fail(first.el, first.path, None, f"the joints form a cycle: {text}")
        for link in walk:
            state[link] = 2


def _resolve_mimics(u: _File, joints: dict[str, _Joint]) -> dict[str, tuple[str, float, float]]:
    """For every mimic joint: (the non-mimic joint it finally follows, ratio, offset), composed."""
    resolved: dict[str, tuple[str, float, float]] = {}
    for j in joints.values():
        if j.mimic is None:
            continue
        path, on_path, node = [], set(), j
        while node.name not in resolved:
            if node.mimic is None:
                resolved[node.name] = (node.name, 1.0, 0.0)
                break
            master, _, _, m_el = node.mimic
            where = f"{node.path}.mimic@joint"
            if master not in joints:
                u.fail(m_el, where, master, f"unknown joint{_hint(master, joints)}")
            if master == node.name or master in on_path:
                loop = (path + [node])[[n.name for n in path + [node]].index(master) :]
                first = min(loop, key=lambda n: n.mimic[3].line)
                text = _listing([n.name for n in loop] + [master], " → ")
                u.fail(
                    first.mimic[3], f"{first.path}.mimic@joint", first.mimic[0], f"mimic joints form a cycle: {text}"
                )
            if joints[master].type in ("floating", "planar"):
                u.fail(
                    m_el,
                    where,
                    master,
                    f"the master is a {joints[master].type} joint; only revolute, "
                    "continuous, prismatic (or fixed: q = 0) joints can be mimicked",
                )
            path.append(node)
            on_path.add(node.name)
            node = joints[master]
        root, ratio, offset = resolved[node.name]
        for n in reversed(path):  # q_n = k q_m + c with q_m = ratio q_root + offset
            _, k, c, _ = n.mimic
            ratio, offset = k * ratio, k * offset + c
            resolved[n.name] = (root, ratio, offset)
    return {name: v for name, v in resolved.items() if joints[name].mimic is not None}


def _check_yaml_couplings(r: Reader, data: dict, u: _File, joints: dict[str, _Joint], couplings: list) -> None:
    """A YAML coupling may neither couple a URDF mimic joint again nor chain onto one."""
    mimics = {c.joint: c for c in couplings}
    masters = {c.master for c in couplings}
    entries = data.get("couplings")
    for i, cd in enumerate(entries if isinstance(entries, list) else []):
        if not isinstance(cd, dict):
            continue
        name, master = cd.get("joint"), cd.get("master")
        if isinstance(name, str) and name in mimics:
            m_el = joints[name].mimic[3]
            r.fail(
                f"couplings[{i}].joint",
                name,
                f"already coupled by its <mimic> in {u.shown}:{m_el.line}; keep one of the two",
            )
        if isinstance(name, str) and name in masters:
            r.fail(
                f"couplings[{i}].joint",
                name,
                "is the master of URDF mimic joints "
                f"({_listing([c.joint for c in couplings if c.master == name])}); couplings cannot chain",
            )
        if isinstance(master, str) and master in mimics:
            r.fail(
                f"couplings[{i}].master",
                master,
                f"is a URDF mimic joint (it follows '{mimics[master].master}'); "
                f"couple to '{mimics[master].master}' instead",
            )


def _moving(j: _Joint) -> Joint:
    return Joint(
        name=j.name,
        type="revolute" if j.type == "continuous" else j.type,
        parent=j.parent,
        child=j.child,
        xyz=j.xyz,
        rpy=j.rpy,
        axis=tuple(float(a) for a in j.axis),
        friction=j.friction,
        limits=j.limits,
    )


def _locked(j: _Joint, q: float) -> Joint:
    """A fixed joint at position ``q``: its origin moved by the joint motion (none for q = 0)."""
    xyz, rpy = j.xyz, j.rpy
    if q != 0.0:
        axis = np.asarray(j.axis)
        rot = rpy_matrix(*rpy)
        if j.type == "prismatic":
            xyz = tuple(float(x) for x in np.asarray(xyz) + rot @ (axis * q))
        else:
            rpy = matrix_rpy(rot @ _axis_angle(axis, q))
    return Joint(name=j.name, type="fixed", parent=j.parent, child=j.child, xyz=xyz, rpy=rpy, axis=(0.0, 0.0, 1.0))


def _axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues: the rotation by ``angle`` about the unit vector ``axis``."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def matrix_rpy(rot: np.ndarray) -> tuple[float, float, float]:
    """Roll, pitch, yaw with ``rpy_matrix(roll, pitch, yaw) == rot`` (yaw = 0 at pitch = ±90°).

    Parameters
    ----------
    rot : numpy.ndarray
        A 3×3 rotation matrix.

    Returns
    -------
    tuple of float
        (roll, pitch, yaw) in rad, pitch in [−π/2, π/2].
    """
    pitch = math.atan2(-rot[2, 0], math.hypot(rot[0, 0], rot[1, 0]))
    if math.hypot(rot[0, 0], rot[1, 0]) < 1e-12:
        return float(math.atan2(-rot[1, 2], rot[1, 1])), float(pitch), 0.0
    return float(math.atan2(rot[2, 1], rot[2, 2])), float(pitch), float(math.atan2(rot[1, 0], rot[0, 0]))


def _origin(u: _File, el: Element, p: str) -> tuple[tuple[float, ...], tuple[float, ...]]:
    o = u.one(el, "origin", p)
    if o is None:
        return _ZERO3, _ZERO3
    return u.numbers(o, "xyz", f"{p}.origin", 3, _ZERO3), u.numbers(o, "rpy", f"{p}.origin", 3, _ZERO3)


def _inertial(u: _File, link_el: Element, p: str) -> Inertial | None:
    el = u.one(link_el, "inertial", p)
    if el is None:
        return None
    p = f"{p}.inertial"
    mass_el = u.one(el, "mass", p, required=True)
    (mass,) = u.numbers(mass_el, "value", f"{p}.mass", 1)
    if mass < 0:
        u.fail(mass_el, f"{p}.mass@value", mass, "a mass must be >= 0")
    inertia_el = u.one(el, "inertia", p, required=True)
    g = {k: u.numbers(inertia_el, k, f"{p}.inertia", 1)[0] for k in INERTIA_KEYS}
    xyz, rpy = _origin(u, el, p)
    if mass == 0 and not any(g.values()):
        return None  # no inertial at all; a massless link with a rotational inertia keeps it (as Pinocchio does)
    inertia = np.array([[g["ixx"], g["ixy"], g["ixz"]], [g["ixy"], g["iyy"], g["iyz"]], [g["ixz"], g["iyz"], g["izz"]]])
    rot = rpy_matrix(*rpy)
    inertia = rot @ inertia @ rot.T
    six = (inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2])
    return Inertial(mass=mass, com=xyz, inertia=tuple(float(x) for x in six))


def _where(tag: str, el: Element, k: int) -> str:
    """``joint[name=j2]``, or ``joint[#3]`` (the third <joint>) when it has no usable name."""
    name = el.get("name")
    return f"{tag}[name={_cut(name)}]" if name and name.strip() else f"{tag}[#{k + 1}]"


def _cut(text: str, n: int = 40) -> str:
    return text if len(text) <= n else text[: n - 3] + "..."


def _listing(items: list[str], sep: str = ", ", n: int = 8) -> str:
    shown = [_cut(x) for x in items[:n]]
    return sep.join(shown) + (f"{sep}... ({len(items)} in all)" if len(items) > n else "")


def _hint(word: str, choices) -> str:
    """did_you_mean, bounded in time for huge files and names."""
    if len(word) > 100:
        return ""
    return did_you_mean(word, [c for c in list(choices)[:5000] if len(c) <= 100])
