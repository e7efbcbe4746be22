"""Semantic checks shared by YAML and URDF specs: names, tree structure, physics of inertias,
coupling and actuation maps. Values with parameters are checked at their defaults."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from modelgen.errors import SpecError, did_you_mean
from modelgen.spec.expr import evaluate
from modelgen.spec.names import frame_kernel_names
from modelgen.spec.reader import Reader
from modelgen.spec.types import Frame, RobotSpec

AXIS_TOL = 1e-6
MAX_MOVING_JOINTS = 64
MAX_JOINTS = 1000
MAX_FRAMES = 1000


def check_spec(r: Reader, spec: RobotSpec) -> list[str]:
    """Raise SpecError for the first problem found (see module docstring).

    For URDF sources a physically impossible inertia is a warning (returned), not an error:
    shipped URDFs often carry degenerate inertias (a rod with izz = 0) that Pinocchio accepts.

    Parameters
    ----------
    r : Reader
        Reader of the spec file (locates and raises the errors).
    spec : RobotSpec
        The spec as read.

    Returns
    -------
    list of str
        Warnings (URDF inertias that are physically impossible).

    Raises
    ------
    SpecError
        The first problem found.
    """
    env = dict(spec.parameters)
    warnings: list[str] = []
    _check_size(r, spec)
    _check_tree(r, spec)
    for i, j in enumerate(spec.joints):
        p = f"joints[{i}]"
        if j.type != "fixed":
            norm = math.hypot(*j.axis)  # no overflow warning for huge components
            if norm < AXIS_TOL:
                r.fail(f"{p}.axis", list(j.axis), "axis must be non-zero")
            if abs(norm - 1.0) > AXIS_TOL:
                r.fail(f"{p}.axis", list(j.axis), f"axis must be a unit vector (its norm is {norm:.6g})")
        for key in ("viscous", "coulomb", "static"):
            val = evaluate(getattr(j.friction, key), env)
            if val < 0:
                r.fail(f"{p}.friction.{key}", val, "must be >= 0")
        for key, v in j.transmission.values:
            val = evaluate(v, env)
            if val < 0 or (key == "stiffness" and val <= 0):
                r.fail(f"{p}.transmission.{key}", val, "must be > 0" if key == "stiffness" else "must be >= 0")
        if evaluate(j.armature, env) < 0:
            r.fail(f"{p}.armature", evaluate(j.armature, env), "must be >= 0")
        inertial = spec.links.get(j.child)
        if inertial is not None:
            if spec.urdf is None:
                _check_inertial(r, f"{p}.inertial", inertial, env)
            else:
                try:
                    _check_inertial(r, f"{p}.inertial", inertial, env)
                except SpecError as exc:
                    warnings.append(f"{r.file}: URDF link '{j.child}': {exc.reason}")
    _check_moves_mass(r, spec, env)
    _check_couplings(r, spec)
    _check_actuation(r, spec)
    for i, name in enumerate(spec.kinematic_parameters):
        if name not in spec.parameters:
            r.fail(
                f"kinematic_parameters[{i}]",
                name,
                f"not a parameter{did_you_mean(name, spec.parameters)}; declare it under 'parameters'",
            )
        if name in spec.kinematic_parameters[:i]:
            r.fail(f"kinematic_parameters[{i}]", name, "listed twice")
    return warnings


def _check_moves_mass(r: Reader, spec: RobotSpec, env) -> None:
    """Every moving joint must move some mass (a link below it with an inertial) or have an armature:
    otherwise M(q) is singular and forward dynamics undefined."""
    children: dict[str, list] = {}
    for j in spec.joints:
        children.setdefault(j.parent, []).append(j.child)
    massive: dict[str, bool] = {}
    for j in reversed(spec.joints):  # parents first in the list: children are decided before parents
        massive[j.child] = spec.links.get(j.child) is not None or any(
            massive.get(c, False) for c in children.get(j.child, ())
        )
    for i, j in enumerate(spec.joints):
        if j.type != "fixed" and not massive[j.child] and not evaluate(j.armature, env) > 0:
            where = f"URDF joint '{j.name}'" if spec.urdf is not None else f"joint '{j.name}'"
            r.fail(
                f"joints[{i}]" if spec.urdf is None else "urdf",
                j.name if spec.urdf is None else spec.urdf,
                f"{where} moves no mass (no link below it has an inertial with mass > 0, and it has no "
                "armature): M(q) would be singular; give a link below it an inertial",
            )


def with_default_tip(spec: RobotSpec) -> RobotSpec:
    """Add the frame ``tip`` where the spec has none.

    For a URDF spec at ``spec.urdf_tip`` (the first named tip link, see :mod:`modelgen.spec.urdf`);
    for a hand-written spec that names none (no frame or link ``tip``) at the last joint's child link.

    Parameters
    ----------
    spec : RobotSpec
        A checked spec.

    Returns
    -------
    RobotSpec
        ``spec`` with the frame ``tip`` added, or ``spec`` itself when it has or needs none.
    """
    if spec.urdf is not None:
        link = spec.urdf_tip
    elif any(f.name == "tip" for f in spec.frames) or not spec.joints:
        return spec
    else:
        link = spec.joints[-1].child
    if link is None or "tip" in spec.links:
        return spec
    tip = Frame("tip", link, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    return dataclasses.replace(spec, frames=spec.frames + (tip,))


def _check_tree(r: Reader, spec: RobotSpec) -> None:
    if not spec.moving_joints:
        r.fail("joints", None, "the model needs at least one revolute or prismatic joint")
    seen: dict[str, int] = {}
    for i, j in enumerate(spec.joints):
        if j.name in seen:
            r.fail(f"joints[{i}].name", j.name, f"duplicate joint name (also joints[{seen[j.name]}])")
        seen[j.name] = i
    parent_of = {j.child: j.parent for j in spec.joints}
    defined = {spec.base}
    for i, j in enumerate(spec.joints):
        if j.child == spec.base:
            r.fail(f"joints[{i}].child", j.child, "the base link cannot be a child (cycle)")
        if j.parent not in spec.links:
            r.fail(f"joints[{i}].parent", j.parent, f"unknown link{did_you_mean(j.parent, spec.links)}")
        if j.parent not in defined:
            node, path = j.parent, [j.child]
            while node in parent_of and node not in path:
                path.append(node)
                node = parent_of[node]
            if node in path:
                r.fail(f"joints[{i}].parent", j.parent, f"cycle in the kinematic tree: {' -> '.join(path + [node])}")
            r.fail(f"joints[{i}].parent", j.parent, "list joints parents first: this link is defined by a later joint")
        defined.add(j.child)
    names = set(spec.links)
    for i, f in enumerate(spec.frames):
        if f.parent not in spec.links:
            r.fail(f"frames[{i}].parent", f.parent, f"unknown link{did_you_mean(f.parent, spec.links)}")
        if f.name in names:
            r.fail(f"frames[{i}].name", f.name, "duplicate frame name (links are frames too)")
        names.add(f.name)
    _check_kernel_names(r, spec)


def _check_size(r: Reader, spec: RobotSpec) -> None:
    """Bound the derivation: see MAX_MOVING_JOINTS, MAX_JOINTS and MAX_FRAMES."""
    if len(spec.moving_joints) > MAX_MOVING_JOINTS:
        r.fail("joints", None, f"{len(spec.moving_joints)} moving joints; at most {MAX_MOVING_JOINTS} are supported")
    if len(spec.joints) > MAX_JOINTS:
        r.fail("joints", None, f"{len(spec.joints)} joints; at most {MAX_JOINTS} are supported")
    if len(spec.links) + len(spec.frames) > MAX_FRAMES:
        r.fail("frames", None, f"{len(spec.links) + len(spec.frames)} links and frames; at most {MAX_FRAMES}")


def _check_kernel_names(r: Reader, spec: RobotSpec) -> None:
    """Two frames (links included) whose kernels would get the same name are an error."""
    where = {spec.base: "base"}
    where.update({j.child: f"joints[{i}].child" for i, j in enumerate(spec.joints)})
    where.update({f.name: f"frames[{i}].name" for i, f in enumerate(spec.frames)})
    where.setdefault("tip", "tip" if spec.urdf is not None else "frames")  # the default frame, added later
    owner: dict[str, str] = {}
    for frame, path in where.items():
        for kernel in sorted(frame_kernel_names(frame)):
            if kernel in owner and owner[kernel] != frame:
                r.fail(
                    path,
                    frame,
                    f"its kernel {kernel} would have the same name as one of frame "
                    f"'{owner[kernel]}'; rename one of them",
                )
            owner[kernel] = frame


def _check_inertial(r: Reader, p: str, inertial, env) -> None:
    mass = evaluate(inertial.mass, env)
    if not mass > 0:
        r.fail(f"{p}.mass", mass, "must be > 0")
    ixx, iyy, izz, ixy, ixz, iyz = (evaluate(v, env) for v in inertial.inertia)
    inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    eig = np.linalg.eigvalsh(inertia)
    shown = dict(ixx=ixx, iyy=iyy, izz=izz, ixy=ixy, ixz=ixz, iyz=iyz)
    if eig[0] <= 0:
        r.fail(f"{p}.inertia", shown, f"inertia must be positive definite (smallest eigenvalue {eig[0]:.3g})")
    tol = 1e-12 + 1e-9 * eig[-1]
    if eig[0] + eig[1] < eig[2] - tol:
        r.fail(
            f"{p}.inertia",
            shown,
            "principal moments violate the triangle inequality "
            f"({eig[0]:.3g} + {eig[1]:.3g} < {eig[2]:.3g}): no mass distribution has them",
        )


def _check_couplings(r: Reader, spec: RobotSpec) -> None:
    moving = {j.name: j for j in spec.moving_joints}
    coupled = {}
    for i, c in enumerate(spec.couplings):
        p = f"couplings[{i}]"
        for key in ("joint", "master"):
            name = getattr(c, key)
            if name not in moving:
                hint = (
                    " (a fixed joint cannot be coupled)"
                    if any(j.name == name for j in spec.joints)
                    else did_you_mean(name, moving)
                )
                r.fail(f"{p}.{key}", name, f"unknown moving joint{hint}")
        if c.joint == c.master:
            r.fail(f"{p}.master", c.master, "a joint cannot be coupled to itself")
        if c.joint in coupled:
            r.fail(f"{p}.joint", c.joint, f"already coupled by couplings[{coupled[c.joint]}]")
        if c.ratio == 0.0:
            r.fail(f"{p}.ratio", c.ratio, "a zero ratio makes the coupling map singular; use a fixed joint")
        coupled[c.joint] = i
    for i, c in enumerate(spec.couplings):
        if c.master in coupled:
            r.fail(
                f"couplings[{i}].master",
                c.master,
                f"the master is itself coupled (couplings[{coupled[c.master]}]); couple to an independent joint",
            )


def _check_actuation(r: Reader, spec: RobotSpec) -> None:
    a = spec.actuation
    if a is None:
        return
    independent = [j.name for j in spec.independent_joints]
    for i, name in enumerate(a.joints):
        if name not in independent:
            coupled = any(c.joint == name for c in spec.couplings)
            reason = (
                "is coupled; actuate its master"
                if coupled
                else f"unknown independent joint{did_you_mean(name, independent)}"
            )
            r.fail(f"actuation.joints[{i}]", name, reason)
        if name in a.joints[:i]:
            r.fail(f"actuation.joints[{i}]", name, "listed twice")
    matrix = np.array(a.matrix, dtype=float)
    s = np.linalg.svd(matrix, compute_uv=False)
    if s[-1] <= 1e-12 * max(s[0], 1.0):
        r.fail(
            "actuation.matrix",
            [list(row) for row in a.matrix],
            f"actuation matrix is singular (singular values {', '.join(f'{x:.3g}' for x in s)})",
        )
