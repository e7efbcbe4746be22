"""Forward kinematics and the geometric Jacobian.

Conventions (Pinocchio's LOCAL_WORLD_ALIGNED): ``frame_jacobian`` is 6×nq with rows
[linear velocity of the frame origin; angular velocity], both in base-frame axes.
Column j: revolute  [z_j × (p_F − p_j); z_j],  prismatic [z_j; 0], z_j = R_0j a_j.
"""

from __future__ import annotations

import casadi as ca

from modelgen.algorithms.spatial import axis_rotation, compose, cross, rpy_rotation, scaled_axis, sx3
from modelgen.model.symbols import Symbols
from modelgen.model.tree import Tree, body_index


def joint_placement_parts(tree: Tree, sym: Symbols, body: int, q: ca.SX):
    """(origin, motion) of link ``body``: its placement in the parent is origin ∘ motion, with
    origin = (R(rpy), xyz) fixed and motion = (R_axis(q), 0) or (1, a q); None for fixed joints."""
    joint = tree.bodies[body].joint
    origin = (rpy_rotation([sym.value(v) for v in joint.rpy]), sx3([sym.value(v) for v in joint.xyz]))
    k = tree.bodies[body].coordinate
    if joint.type == "revolute":
        return origin, (axis_rotation(joint.axis, q[k]), ca.SX.zeros(3, 1))
    if joint.type == "prismatic":
        return origin, (ca.SX.eye(3), scaled_axis(joint.axis, q[k]))
    return origin, None


def joint_placement(tree: Tree, sym: Symbols, body: int, q: ca.SX):
    """Placement of link ``body`` in its parent: origin(xyz, rpy) ∘ motion(q)."""
    origin, motion = joint_placement_parts(tree, sym, body, q)
    return origin if motion is None else compose(origin, motion)


def link_placements(tree: Tree, sym: Symbols, q: ca.SX) -> list:
    """Placement of every link in its parent frame (index 0, the base: identity)."""
    return [(ca.SX.eye(3), ca.SX.zeros(3, 1))] + [joint_placement(tree, sym, b.index, q) for b in tree.bodies[1:]]


def world_placements(tree: Tree, local: list) -> list:
    out = [local[0]]
    for b in tree.bodies[1:]:
        out.append(compose(out[b.parent], local[b.index]))
    return out


def frame_placement(tree: Tree, sym: Symbols, world: list, frame: str):
    """(R_0F, p_0F) of a named frame."""
    f = tree.frames[frame]
    offset = (rpy_rotation([sym.value(v) for v in f.rpy]), sx3([sym.value(v) for v in f.xyz]))
    return compose(world[body_index(tree, f.parent)], offset)


def frame_pose(tree: Tree, sym: Symbols, world: list, frame: str) -> ca.SX:
    """Homogeneous 4×4 pose of ``frame`` in the base frame."""
    rot, pos = frame_placement(tree, sym, world, frame)
    return ca.vertcat(ca.horzcat(rot, pos), ca.horzcat(0, 0, 0, 1))


def frame_jacobian(tree: Tree, sym: Symbols, world: list, frame: str) -> ca.SX:
    """6×nq geometric Jacobian of ``frame`` (see module docstring)."""
    _, p_f = frame_placement(tree, sym, world, frame)
    jac = ca.SX.zeros(6, tree.nq)
    for b in tree.ancestors(body_index(tree, tree.frames[frame].parent)):
        body = tree.bodies[b]
        if body.coordinate is None:
            continue
        rot, p_j = world[b]
        z = ca.mtimes(rot, sx3(body.joint.axis))
        if body.joint.type == "revolute":
            jac[0:3, body.coordinate] = cross(z, p_f - p_j)
            jac[3:6, body.coordinate] = z
        else:
            jac[0:3, body.coordinate] = z
    return jac
