"""Build the Pinocchio reference of a spec at given parameter values.

YAML specs are rebuilt joint by joint (``addJoint`` + ``appendBodyToJoint``); URDF specs go
through Pinocchio's own URDF parser with every joint the spec does not move locked, so our
URDF reader is checked too. The reference is expressed in the spec's base frame.

Couplings are read independently of our reader: the URDF's ``<mimic>`` tags with ElementTree
(q = multiplier·q_master + offset, chains composed here again) and the YAML couplings of the
spec. They give the reference's own reduction q = T x + c over the independent joints and the
value at which each locked mimic joint is held (multiplier·q_master + offset, its master locked:
q_master = 0 unless it mimics too); every other locked joint is held at zero. The lock
configuration is built with ``pin.integrate`` from a velocity vector, so continuous joints
((cos, sin) in Pinocchio) are placed right.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from modelgen.rotation import rpy_matrix
from modelgen.spec.expr import evaluate
from modelgen.spec.types import RobotSpec


@dataclass
class Reference:
    """A Pinocchio model whose joint order may differ from ours.

    ``q_pin(q)`` converts, ``perm[k]`` is Pinocchio's velocity index of our coordinate k. ``T``, ``c``:
    the reference's own reduction q = T x + c over ``independent`` (identity without couplings);
    ``A``: the actuation map θ = A x (None without actuation).

    Parameters
    ----------
    model : pinocchio.Model
        The Pinocchio model.
    perm : numpy.ndarray
        Shape (n,): Pinocchio's velocity index of each of our coordinates.
    X_root_base : pinocchio.SE3
        Pose of the spec's base frame in Pinocchio's world frame.
    T : numpy.ndarray, optional
        Shape (n, m): the reduction matrix.
    c : numpy.ndarray, optional
        Shape (n,): the reduction offset (rad or m).
    independent : tuple of str, optional
        Names of the m independent joints.
    A : numpy.ndarray or None, optional
        The actuation map, None without actuation.
    """

    model: pin.Model
    perm: np.ndarray
    X_root_base: pin.SE3
    T: np.ndarray = field(default=None)
    c: np.ndarray = field(default=None)
    independent: tuple[str, ...] = ()
    A: np.ndarray | None = None

    def q_pin(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio's configuration vector of our joint coordinates ``q``.

        Parameters
        ----------
        q : numpy.ndarray
            Shape (n,): our joint coordinates (rad or m).

        Returns
        -------
        numpy.ndarray
            Shape (model.nq,): integrated from the neutral configuration (continuous joints as (cos, sin)).
        """
        v = np.zeros(self.model.nv)
        v[self.perm] = q
        return pin.integrate(self.model, pin.neutral(self.model), v)

    def v_pin(self, v: np.ndarray) -> np.ndarray:
        """Pinocchio's velocity (or acceleration, torque) vector of ours, ``v``.

        Parameters
        ----------
        v : numpy.ndarray
            Shape (n,): one value per our coordinate.

        Returns
        -------
        numpy.ndarray
            Shape (model.nv,): the values in Pinocchio's order, zero for the joints we do not move.
        """
        out = np.zeros(self.model.nv)
        out[self.perm] = v
        return out


def reference_model(spec: RobotSpec, params: dict[str, float] | None = None) -> Reference:
    """Build the Pinocchio reference of ``spec`` (see the module docstring).

    Parameters
    ----------
    spec : RobotSpec
        The loaded spec.
    params : dict of str to float or None, optional
        Parameter values overriding the spec's defaults.

    Returns
    -------
    Reference
        The reference model, its joint permutation, base pose, reduction and actuation map.
    """
    env = dict(spec.parameters)
    env.update(params or {})
    mimics = _urdf_mimics(_urdf_path(spec)) if spec.urdf is not None else {}
    ref = _from_urdf(spec, env, mimics) if spec.urdf is not None else _from_spec(spec, env)
    ref.T, ref.c, ref.independent = _reduction(spec, mimics)
    ref.A = _actuation(spec, ref.independent)
    return ref


def _urdf_path(spec: RobotSpec):
    from pathlib import Path

    from modelgen.spec.urdf import resolve_urdf

    return resolve_urdf(spec.urdf, Path(spec.source).resolve())


def _urdf_mimics(path) -> dict[str, tuple[str, float, float]]:
    """{joint: (master, multiplier, offset)} of every non-fixed ``<joint>`` with a ``<mimic>``."""
    out = {}
    for j in ET.parse(path).getroot().findall("joint"):  # direct children (<transmission> has <joint> too)
        m = j.find("mimic")
        if m is not None and j.get("type") != "fixed":
            out[j.get("name")] = (m.get("joint"), float(m.get("multiplier", "1")), float(m.get("offset", "0")))
    return out


def _affine(spec: RobotSpec, mimics: dict) -> tuple[callable, list[str]]:
    """(expr, independent): expr(joint) = ({independent joint: coefficient}, constant) with
    q_joint = Σ coefficient·x + constant; URDF mimics first, then the spec's YAML couplings."""
    moving = [j.name for j in spec.moving_joints]
    yaml = {c.joint: (c.master, c.ratio, c.offset) for c in spec.couplings if c.joint not in mimics}
    follows = {**yaml, **mimics}
    independent = [n for n in moving if n not in follows]
    memo: dict[str, tuple[dict, float]] = {}

    def expr(name: str, depth: int = 0):
        if name in memo:
            return memo[name]
        if depth > len(follows) + 1:
            raise ValueError(f"couplings or mimic joints form a cycle through '{name}'")
        if name in follows:
            master, k, c = follows[name]
            coef, const = expr(master, depth + 1)
            out = ({n: k * a for n, a in coef.items()}, k * const + c)
        elif name in moving:
            out = ({name: 1.0}, 0.0)
        else:  # locked (or fixed): held at 0 unless it mimics
            out = ({}, 0.0)
        memo[name] = out
        return out

    return expr, independent


def _reduction(spec: RobotSpec, mimics: dict) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    expr, independent = _affine(spec, mimics)
    col = {n: i for i, n in enumerate(independent)}
    moving = spec.moving_joints
    T, c = np.zeros((len(moving), len(independent))), np.zeros(len(moving))
    for row, j in enumerate(moving):
        coef, c[row] = expr(j.name)
        for n, a in coef.items():
            T[row, col[n]] = a
    return T, c, tuple(independent)


def _actuation(spec: RobotSpec, independent: tuple[str, ...]) -> np.ndarray | None:
    """θ = A x: the spec's matrix on its actuated joints, identity on the others."""
    act = spec.actuation
    if act is None:
        return None
    A = np.eye(len(independent))
    idx = [independent.index(j) for j in act.joints]
    A[np.ix_(idx, idx)] = np.array(act.matrix, dtype=float)
    return A


def _lock_configuration(
    full: pin.Model, spec: RobotSpec, mimics: dict, lock: list[int], original: dict[str, str]
) -> np.ndarray:
    """The full model's configuration at which the joints ``lock`` are held: 0, or a locked mimic
    joint's multiplier·q_master + offset (an error if it would follow a moving joint)."""
    expr, _ = _affine(spec, mimics)
    v = np.zeros(full.nv)
    for i in lock:
        name = original.get(full.names[i], full.names[i])
        coef, const = expr(name)
        moving = [n for n, a in coef.items() if a != 0.0]
        if moving:
            raise ValueError(f"joint '{name}' is locked in the spec but mimics the moving joint '{moving[0]}'")
        jm = full.joints[i]
        if jm.nv != 1 and const != 0.0:
            raise ValueError(f"joint '{name}' with {jm.nv} velocities cannot be held at {const}")
        if jm.nv == 1:
            v[jm.idx_v] = const
    return pin.integrate(full, pin.neutral(full), v)


def _val(v, env):
    return float(evaluate(v, env))


def _placement(xyz, rpy, env) -> pin.SE3:
    return pin.SE3(rpy_matrix(*[_val(a, env) for a in rpy]), np.array([_val(a, env) for a in xyz]))


def _inertia(inertial, env) -> pin.Inertia:
    ixx, iyy, izz, ixy, ixz, iyz = (_val(v, env) for v in inertial.inertia)
    return pin.Inertia(
        _val(inertial.mass, env),
        np.array([_val(c, env) for c in inertial.com]),
        np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]),
    )


def _from_spec(spec: RobotSpec, env) -> Reference:
    model = pin.Model()
    model.gravity.linear = np.array([_val(g, env) for g in spec.gravity])
    support = {spec.base: (0, pin.SE3.Identity())}  # link -> (joint id, placement in that joint)
    arm = {}
    for j in spec.joints:
        jid, X = support[j.parent]
        X = X * _placement(j.xyz, j.rpy, env)
        if j.type == "fixed":
            support[j.child] = (jid, X)
        else:
            axis = np.array(j.axis, dtype=float)
            jm = (
                pin.JointModelRevoluteUnaligned(axis)
                if j.type == "revolute"
                else pin.JointModelPrismaticUnaligned(axis)
            )
            jid = model.addJoint(jid, jm, X, j.name)
            support[j.child] = (jid, pin.SE3.Identity())
            arm[j.name] = _val(j.armature, env)
        inertial = spec.links.get(j.child)
        if inertial is not None:
            jid_c, X_c = support[j.child]
            model.appendBodyToJoint(jid_c, _inertia(inertial, env).se3Action(X_c), pin.SE3.Identity())
    for link, (jid, X) in support.items():
        model.addFrame(pin.Frame(link, jid, X, pin.FrameType.OP_FRAME))
    _add_named_frames(model, spec, env, lambda link: support[link])
    for name, a in arm.items():
        model.armature[model.joints[model.getJointId(name)].idx_v] = a
    return Reference(model, _velocity_order(model, spec), pin.SE3.Identity())


def _add_named_frames(model, spec, env, support_of):
    for f in spec.frames:
        if model.existFrame(f.name):
            continue
        jid, X = support_of(f.parent)
        model.addFrame(pin.Frame(f.name, jid, X * _placement(f.xyz, f.rpy, env), pin.FrameType.OP_FRAME))


def _parse_urdf(path) -> tuple[pin.Model, dict[str, str]]:
    """Pinocchio's model of the URDF at ``path``, and {Pinocchio joint name: URDF joint name}.

    URDF lets a joint and a link share a name (z1, so100, anymal do), but Pinocchio's
    ``buildReducedModel`` then finds two frames of that name and fails: such joints are parsed
    under a unique name (their mimic references follow), and the caller renames them back.
    """
    root = ET.parse(path).getroot()
    taken = {el.get("name") for el in root.iter() if el.tag in ("link", "joint")}
    clash = {j.get("name") for j in root.iter("joint")} & {ln.get("name") for ln in root.iter("link")}
    if not clash:
        return pin.buildModelFromUrdf(str(path)), {}
    renamed = {}
    for name in sorted(clash):
        alias = f"{name}_joint"
        while alias in taken:
            alias += "_"
        taken.add(alias)
        renamed[name] = alias
    for el in root.iter():
        if el.tag == "joint" and el.get("name") in renamed:
            el.set("name", renamed[el.get("name")])
        if el.tag == "mimic" and el.get("joint") in renamed:
            el.set("joint", renamed[el.get("joint")])
    model = pin.buildModelFromXML(ET.tostring(root, encoding="unicode"))
    return model, {alias: name for name, alias in renamed.items()}


def _from_urdf(spec: RobotSpec, env, mimics: dict) -> Reference:
    full, original = _parse_urdf(_urdf_path(spec))
    chain = {j.name for j in spec.moving_joints}
    lock = [i for i in range(1, full.njoints) if original.get(full.names[i], full.names[i]) not in chain]
    model = pin.buildReducedModel(full, lock, _lock_configuration(full, spec, mimics, lock, original)) if lock else full
    for i, name in enumerate(model.names):  # the URDF's joint names again (getJointId by our names)
        model.names[i] = original.get(name, name)
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    X_root_base = data.oMf[_frame_index(model, spec.base)].copy()
    g_base = np.array([_val(g, env) for g in spec.gravity])
    model.gravity.linear = X_root_base.rotation @ g_base

    def support_of(link):
        fr = model.frames[model.getFrameId(link, pin.FrameType.BODY)]
        return fr.parentJoint, fr.placement

    _add_named_frames(model, spec, env, support_of)
    return Reference(model, _velocity_order(model, spec), X_root_base)


def frame_id(ref: Reference, name: str) -> int:
    """Pinocchio index of frame ``name``, the BODY frame where a link and another frame share the name.

    Parameters
    ----------
    ref : Reference
        The reference model.
    name : str
        A frame or link name.

    Returns
    -------
    int
        The frame's index in ``ref.model.frames``.
    """
    return _frame_index(ref.model, name)


def _frame_index(model, name: str) -> int:
    """Index of frame ``name``, the BODY frame where a link and another frame share the name."""
    if model.existFrame(name, pin.FrameType.BODY):
        return model.getFrameId(name, pin.FrameType.BODY)
    return model.getFrameId(name)


def _velocity_order(model, spec: RobotSpec) -> np.ndarray:
    """perm[i] = Pinocchio's velocity index of our i-th moving joint."""
    return np.array([model.joints[model.getJointId(j.name)].idx_v for j in spec.moving_joints], dtype=int)
