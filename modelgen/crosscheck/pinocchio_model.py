"""Build the Pinocchio reference of a spec at given parameter values.

YAML specs are rebuilt joint by joint (``addJoint`` + ``appendBodyToJoint``); URDF specs go
through Pinocchio's own URDF parser with every joint off the chain locked at zero, so our
URDF reader is checked too. The reference is expressed in the spec's base frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from modelgen.spec.expr import evaluate
from modelgen.spec.rotation import rpy_matrix
from modelgen.spec.types import RobotSpec


@dataclass
class Reference:
    """A Pinocchio model whose joint order may differ from ours: ``q_pin(q)`` converts,
    ``perm[k]`` is Pinocchio's velocity index of our coordinate k."""

    model: pin.Model
    perm: np.ndarray
    X_root_base: pin.SE3

    def q_pin(self, q: np.ndarray) -> np.ndarray:
        v = np.zeros(self.model.nv)
        v[self.perm] = q
        return pin.integrate(self.model, pin.neutral(self.model), v)

    def v_pin(self, v: np.ndarray) -> np.ndarray:
        out = np.zeros(self.model.nv)
        out[self.perm] = v
        return out


def reference_model(spec: RobotSpec, params: dict[str, float] | None = None) -> Reference:
    env = dict(spec.parameters)
    env.update(params or {})
    if spec.urdf is not None:
        return _from_urdf(spec, env)
    return _from_spec(spec, env)


def _val(v, env):
    return float(evaluate(v, env))


def _placement(xyz, rpy, env) -> pin.SE3:
    return pin.SE3(rpy_matrix(*[_val(a, env) for a in rpy]), np.array([_val(a, env) for a in xyz]))


def _inertia(inertial, env) -> pin.Inertia:
    ixx, iyy, izz, ixy, ixz, iyz = (_val(v, env) for v in inertial.inertia)
    return pin.Inertia(_val(inertial.mass, env), np.array([_val(c, env) for c in inertial.com]),
                       np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]))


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
            jm = pin.JointModelRevoluteUnaligned(axis) if j.type == "revolute" else pin.JointModelPrismaticUnaligned(axis)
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


def _from_urdf(spec: RobotSpec, env) -> Reference:
    from modelgen.spec.urdf import resolve_urdf
    from pathlib import Path
    path = resolve_urdf(spec.urdf, Path(spec.source).resolve())
    full = pin.buildModelFromUrdf(str(path))
    chain = {j.name for j in spec.moving_joints}
    lock = [i for i in range(1, full.njoints) if full.names[i] not in chain]
    model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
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
    return _frame_index(ref.model, name)


def _frame_index(model, name: str) -> int:
    """Index of frame ``name``, the BODY frame where a link and another frame share the name."""
    if model.existFrame(name, pin.FrameType.BODY):
        return model.getFrameId(name, pin.FrameType.BODY)
    return model.getFrameId(name)


def _velocity_order(model, spec: RobotSpec) -> np.ndarray:
    """perm[i] = Pinocchio's velocity index of our i-th moving joint."""
    return np.array([model.joints[model.getJointId(j.name)].idx_v for j in spec.moving_joints], dtype=int)
