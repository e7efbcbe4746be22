"""Load a YAML spec (hand-written links or a URDF source) into a validated :class:`RobotSpec`."""

from __future__ import annotations

import dataclasses
import hashlib
from pathlib import Path

from modelgen.spec.checks import check_spec, with_default_tip
from modelgen.spec.expr import Value
from modelgen.spec.reader import Reader
from modelgen.spec.types import (
    JOINT_TYPES,
    TRANSMISSIONS,
    Actuation,
    Coupling,
    Frame,
    Friction,
    Inertial,
    Joint,
    Limits,
    RobotSpec,
    Transmission,
)
from modelgen.spec.yaml_lines import load_yaml_with_lines

TOP_KEYS = (
    "name",
    "description",
    "parameters",
    "parameter_sets",
    "gravity",
    "base",
    "joints",
    "frames",
    "couplings",
    "actuation",
    "kinematic_parameters",
    "urdf",
    "tip",
    "tips",
)
URDF_KEYS = (
    "name",
    "description",
    "parameters",
    "parameter_sets",
    "gravity",
    "base",
    "tip",
    "tips",
    "urdf",
    "frames",
    "couplings",
    "actuation",
    "kinematic_parameters",
)
JOINT_KEYS = (
    "name",
    "type",
    "parent",
    "child",
    "origin",
    "axis",
    "inertial",
    "friction",
    "transmission",
    "armature",
    "limits",
)
LIMIT_KEYS = ("lower", "upper", "velocity", "effort")
TRANSMISSION_KEYS = {
    "rigid": ("type",),
    "elastic": ("type", "stiffness", "motor_inertia", "motor_damping"),
    "tendon": ("type", "pretension", "backlash", "stiffness", "friction"),
}


def load_spec(path: str | Path, shown: str | None = None) -> RobotSpec:
    """Read and validate the YAML spec at ``path``.

    Parameters
    ----------
    path : str or Path
        The spec file.
    shown : str or None, optional
        The file name used in error messages (default: ``path`` as given).

    Returns
    -------
    RobotSpec
        The validated spec.

    Raises
    ------
    SpecError
        naming ``file:line key.path=value`` and the reason.
    """
    path = Path(path)
    shown = shown or str(path)
    data, lines = load_yaml_with_lines(path, shown)
    sha = hashlib.sha256(path.read_bytes()).hexdigest()
    r = Reader(shown, lines)
    if not isinstance(data, dict):
        r.fail("", None, "a spec is a mapping with at least 'name' and 'joints' (or 'urdf')")
    is_urdf = "urdf" in data
    r.mapping(data, "", URDF_KEYS if is_urdf else TOP_KEYS, ("name", "urdf") if is_urdf else ("name", "joints"))
    for key in ("tip", "tips"):
        if not is_urdf and key in data:
            r.fail(key, data[key], f"'{key}' selects chains of a URDF; add a frame named 'tip' instead")
    name = r.model_name(data["name"], "name")
    r.params = _parameters(r, data.get("parameters", {}))
    parameter_sets = _parameter_sets(r, data.get("parameter_sets", {}))
    r.parameter_sets = list(parameter_sets.items())
    gravity = r.vector(data.get("gravity", [0.0, 0.0, -9.81]), "gravity", 3)
    if is_urdf:
        from modelgen.spec.urdf import load_urdf_chain

        for key in ("base", "tip"):
            if key in data:
                r.name(data[key], key)
        base_spec = load_urdf_chain(r, data, path)
        joints, links, base = base_spec.joints, base_spec.links, base_spec.base
    else:
        base = r.name(data.get("base", "base"), "base")
        joints, links = _joints(r, data["joints"], base)
    frames = _frames(r, data.get("frames", []))
    for i, f in enumerate(frames if is_urdf else ()):
        if f.name == "tip":
            r.fail(
                f"frames[{i}].name",
                f.name,
                f"in a URDF spec the frame 'tip' is the tip link '{base_spec.tip}'; name this frame differently",
            )
    spec = RobotSpec(
        name=name,
        source=shown,
        sha256=sha,
        parameters=r.params,
        gravity=gravity,
        base=base,
        links=links,
        joints=joints,
        frames=frames,
        couplings=_couplings(r, data.get("couplings", [])) + (base_spec.couplings if is_urdf else ()),
        actuation=_actuation(r, data["actuation"]) if "actuation" in data else None,
        kinematic_parameters=tuple(
            r.identifier(x, f"kinematic_parameters[{i}]")
            for i, x in enumerate(r.sequence(data.get("kinematic_parameters", []), "kinematic_parameters"))
        ),
        description=r.text(data.get("description", ""), "description"),
        urdf=data.get("urdf"),
        urdf_base=data.get("base") if is_urdf else None,
        urdf_tip=base_spec.tip if is_urdf else None,
        urdf_tips=base_spec.tips if is_urdf else (),
        parameter_sets=parameter_sets,
    )
    warnings = check_spec(r, spec)
    return with_default_tip(dataclasses.replace(spec, warnings=tuple(warnings)))


def _parameters(r: Reader, data) -> dict[str, float]:
    if not isinstance(data, dict):
        r.fail("parameters", data, "expected a mapping name: default value")
    out = {}
    for key, val in data.items():
        r.identifier(key, f"parameters.{key}")
        out[key] = r.number(val, f"parameters.{key}")
    return out


def _parameter_sets(r: Reader, data) -> dict[str, dict[str, float]]:
    """Named overrides of the defaults, e.g. the paper's second robot: {r1: 0.2, m1: 0.8}."""
    if not isinstance(data, dict):
        r.fail("parameter_sets", data, "expected a mapping set-name: {parameter: value}")
    out = {}
    for set_name, values in data.items():
        path = f"parameter_sets.{set_name}"
        r.identifier(set_name, path)
        if not isinstance(values, dict):
            r.fail(path, values, "expected a mapping parameter: value")
        for key in values:
            if key not in r.params:
                from modelgen.errors import did_you_mean

                r.fail(f"{path}.{key}", None, f"unknown parameter '{key}'{did_you_mean(key, r.params)}")
        out[set_name] = {**r.params, **{k: r.number(v, f"{path}.{k}") for k, v in values.items()}}
    return out


def _origin(r: Reader, data, path: str) -> tuple[tuple[Value, ...], tuple[Value, ...]]:
    r.mapping(data, path, ("xyz", "rpy"))
    return (
        r.vector(data.get("xyz", [0, 0, 0]), f"{path}.xyz", 3),
        r.vector(data.get("rpy", [0, 0, 0]), f"{path}.rpy", 3),
    )


def _inertial(r: Reader, data, path: str) -> Inertial:
    r.mapping(data, path, ("mass", "com", "inertia"), ("mass", "inertia"))
    inertia = r.mapping(
        data["inertia"], f"{path}.inertia", ("ixx", "iyy", "izz", "ixy", "ixz", "iyz"), ("ixx", "iyy", "izz")
    )
    six = tuple(r.value(inertia.get(k, 0.0), f"{path}.inertia.{k}") for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz"))
    return Inertial(
        mass=r.value(data["mass"], f"{path}.mass"),
        com=r.vector(data.get("com", [0, 0, 0]), f"{path}.com", 3),
        inertia=six,
    )


def _friction(r: Reader, data, path: str) -> Friction:
    r.mapping(data, path, ("viscous", "coulomb", "static"))
    return Friction(**{k: r.value(v, f"{path}.{k}") for k, v in data.items()})


def _transmission(r: Reader, data, path: str) -> Transmission:
    r.mapping(
        data,
        path,
        ("type", "stiffness", "motor_inertia", "motor_damping", "pretension", "backlash", "friction"),
        ("type",),
    )
    kind = data["type"]
    if kind not in TRANSMISSIONS:
        r.fail(f"{path}.type", kind, f"expected one of {', '.join(TRANSMISSIONS)}")
    r.mapping(data, path, TRANSMISSION_KEYS[kind], ("type", "stiffness") if kind == "elastic" else ("type",))
    values = tuple((k, r.value(v, f"{path}.{k}")) for k, v in data.items() if k != "type")
    return Transmission(kind, values)


def _joints(r: Reader, data, base: str) -> tuple[tuple[Joint, ...], dict]:
    joints, links = [], {base: None}
    previous_child = base
    for i, jd in enumerate(r.sequence(data, "joints")):
        p = f"joints[{i}]"
        r.mapping(jd, p, JOINT_KEYS, ("name", "type"))
        name = r.name(jd["name"], f"{p}.name")
        jtype = jd["type"]
        if jtype not in JOINT_TYPES:
            r.fail(f"{p}.type", jtype, f"expected one of {', '.join(JOINT_TYPES)}")
        parent = r.name(jd.get("parent", previous_child), f"{p}.parent")
        child = r.name(jd.get("child", f"{name}_link"), f"{p}.child")
        xyz, rpy = _origin(r, jd.get("origin", {}), f"{p}.origin")
        if jtype == "fixed":
            if "axis" in jd:
                r.fail(f"{p}.axis", jd["axis"], "a fixed joint has no axis")
            axis = (0.0, 0.0, 1.0)
        else:
            if "axis" not in jd:
                r.fail(p, None, f"missing required key 'axis' for a {jtype} joint")
            axis = r.vector(jd["axis"], f"{p}.axis", 3, numeric=True)
        if child in links:
            r.fail(f"{p}.child", child, "duplicate link name")
        links[child] = _inertial(r, jd["inertial"], f"{p}.inertial") if "inertial" in jd else None
        joints.append(
            Joint(
                name=name,
                type=jtype,
                parent=parent,
                child=child,
                xyz=xyz,
                rpy=rpy,
                axis=axis,
                friction=_friction(r, jd.get("friction", {}), f"{p}.friction"),
                transmission=_transmission(r, jd["transmission"], f"{p}.transmission")
                if "transmission" in jd
                else Transmission(),
                armature=r.value(jd.get("armature", 0.0), f"{p}.armature"),
                limits=_limits(r, jd["limits"], f"{p}.limits", jtype) if "limits" in jd else Limits(),
            )
        )
        previous_child = child
    return tuple(joints), links


def _limits(r: Reader, data, path: str, jtype: str = "revolute") -> Limits:
    """``{lower, upper, velocity, effort}``, each optional: numbers or formulas without parameters
    (``-pi/2``); lower < upper, velocity and effort > 0. A fixed joint has none."""
    if jtype == "fixed":
        r.fail(path, data, "a fixed joint has no limits")
    r.mapping(data, path, LIMIT_KEYS)
    got = {}
    for key, v in data.items():
        value = r.value(v, f"{path}.{key}")
        if not isinstance(value, float):
            r.fail(
                f"{path}.{key}",
                v,
                "limits are package constants: a number or a formula without parameters (e.g. -pi/2)",
            )
        if key in ("velocity", "effort") and not value > 0:
            r.fail(f"{path}.{key}", value, "must be > 0 (leave it out for no limit)")
        got[key] = value
    if "lower" in got and "upper" in got and not got["lower"] < got["upper"]:
        r.fail(f"{path}.lower", got["lower"], f"must be below upper ({got['upper']:g})")
    return Limits(**got)


def _frames(r: Reader, data) -> tuple[Frame, ...]:
    out = []
    for i, fd in enumerate(r.sequence(data, "frames")):
        p = f"frames[{i}]"
        r.mapping(fd, p, ("name", "parent", "xyz", "rpy"), ("name", "parent"))
        out.append(
            Frame(
                name=r.name(fd["name"], f"{p}.name"),
                parent=r.name(fd["parent"], f"{p}.parent"),
                xyz=r.vector(fd.get("xyz", [0, 0, 0]), f"{p}.xyz", 3),
                rpy=r.vector(fd.get("rpy", [0, 0, 0]), f"{p}.rpy", 3),
            )
        )
    return tuple(out)


def _couplings(r: Reader, data) -> tuple[Coupling, ...]:
    out = []
    for i, cd in enumerate(r.sequence(data, "couplings")):
        p = f"couplings[{i}]"
        r.mapping(cd, p, ("joint", "master", "ratio", "offset"), ("joint", "master"))
        out.append(
            Coupling(
                joint=r.name(cd["joint"], f"{p}.joint"),
                master=r.name(cd["master"], f"{p}.master"),
                ratio=r.number(cd.get("ratio", 1.0), f"{p}.ratio"),
                offset=r.number(cd.get("offset", 0.0), f"{p}.offset"),
            )
        )
    return tuple(out)


def _actuation(r: Reader, data) -> Actuation:
    r.mapping(data, "actuation", ("joints", "matrix", "motors", "friction", "limits"), ("joints", "matrix"))
    joints = tuple(
        r.name(j, f"actuation.joints[{i}]") for i, j in enumerate(r.sequence(data["joints"], "actuation.joints"))
    )
    n = len(joints)
    if n == 0:
        r.fail("actuation.joints", [], "expected at least one actuated joint (or leave 'actuation' out)")
    matrix = r.matrix(data["matrix"], "actuation.matrix", n, n)
    motors = tuple(
        r.identifier(m, f"actuation.motors[{i}]")
        for i, m in enumerate(r.sequence(data.get("motors", [f"motor{k + 1}" for k in range(n)]), "actuation.motors"))
    )
    if len(motors) != n:
        r.fail("actuation.motors", list(motors), f"expected {n} motor names, one per actuated joint")
    for i, m in enumerate(motors):
        if m in motors[:i]:
            r.fail(f"actuation.motors[{i}]", m, "duplicate motor name")
    fr = r.sequence(data.get("friction", []), "actuation.friction")
    if fr and len(fr) != n:
        r.fail("actuation.friction", None, f"expected {n} entries, one per motor")
    friction = tuple(_friction(r, f, f"actuation.friction[{i}]") for i, f in enumerate(fr))
    lim = r.sequence(data.get("limits", []), "actuation.limits")
    if lim and len(lim) != n:
        r.fail("actuation.limits", None, f"expected {n} entries, one per motor")
    limits = tuple(_limits(r, x, f"actuation.limits[{i}]") for i, x in enumerate(lim))
    return Actuation(joints=joints, matrix=matrix, motors=motors, motor_friction=friction, motor_limits=limits)
