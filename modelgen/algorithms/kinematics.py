"""Forward kinematics and the geometric Jacobian.

Conventions (Pinocchio's LOCAL_WORLD_ALIGNED): ``frame_jacobian`` is 6×nq with rows
[linear velocity of the frame origin; angular velocity], both in base-frame axes.
Column j: revolute  [z_j × (p_F − p_j); z_j],  prismatic [z_j; 0], z_j = R_0j a_j.
"""

from __future__ import annotations

import casadi as ca

from modelgen.algorithms.spatial import axis_rotation, compose, cross, rpy_rotation, scaled_axis, sx3
from modelgen.model.tree import Tree, body_index


def joint_placement_parts(tree: Tree, body: int, q: ca.SX):
    """Split the placement of a link in its parent into origin ∘ motion.

    Parameters
    ----------
    tree : Tree
        The model's tree.
    body : int
        Index of a non-base body.
    q : casadi.SX
        (nq, 1) joint positions.

    Returns
    -------
    origin : tuple
        (R(rpy), xyz), fixed.
    motion : tuple or None
        (R_axis(q), 0) revolute, (1, a q) prismatic, None for a fixed joint.
    """
    joint = tree.bodies[body].joint
    origin = (rpy_rotation(joint.rpy), sx3(joint.xyz))
    k = tree.bodies[body].coordinate
    if joint.type == "revolute":
        return origin, (axis_rotation(joint.axis, q[k]), ca.SX.zeros(3, 1))
    if joint.type == "prismatic":
        return origin, (ca.SX.eye(3), scaled_axis(joint.axis, q[k]))
    return origin, None


def joint_placement(tree: Tree, body: int, q: ca.SX):
    """Compute the placement of a link in its parent: origin(xyz, rpy) ∘ motion(q).

    Parameters
    ----------
    tree : Tree
        The model's tree.
    body : int
        Index of a non-base body.
    q : casadi.SX
        (nq, 1) joint positions.

    Returns
    -------
    tuple
        (R (3, 3), p (3, 1)) with x_parent = R x_child + p [m].
    """
    origin, motion = joint_placement_parts(tree, body, q)
    return origin if motion is None else compose(origin, motion)


def link_placements(tree: Tree, q: ca.SX) -> list:
    """Compute the placement of every link in its parent frame.

    Parameters
    ----------
    tree : Tree
        The model's tree.
    q : casadi.SX
        (nq, 1) joint positions.

    Returns
    -------
    list of tuple
        (R, p) per body (index 0, the base: identity).
    """
    return [(ca.SX.eye(3), ca.SX.zeros(3, 1))] + [joint_placement(tree, b.index, q) for b in tree.bodies[1:]]


def world_placements(tree: Tree, local: list) -> list:
    """Compose the local placements into placements in the base frame.

    Parameters
    ----------
    tree : Tree
        The model's tree.
    local : list
        Placements (R, p) of every link in its parent (:func:`modelgen.algorithms.kinematics.link_placements`).

    Returns
    -------
    list of tuple
        (R_0i, p_0i) per body.
    """
    out = [local[0]]
    for b in tree.bodies[1:]:
        out.append(compose(out[b.parent], local[b.index]))
    return out


def frame_placement(tree: Tree, world: list, frame: str):
    """Compute the placement of a named frame in the base frame.

    Parameters
    ----------
    tree : Tree
        The model's tree.
    world : list
        Placements (R, p) of every link in the base frame (:func:`modelgen.algorithms.kinematics.world_placements`).
    frame : str
        A frame name (``tree.frames``).

    Returns
    -------
    tuple
        (R_0F (3, 3), p_0F (3, 1) [m]).
    """
    f = tree.frames[frame]
    offset = (rpy_rotation(f.rpy), sx3(f.xyz))
    return compose(world[body_index(tree, f.parent)], offset)


def frame_pose(tree: Tree, world: list, frame: str) -> ca.SX:
    """Compute the homogeneous pose of a frame in the base frame.

    Parameters
    ----------
    tree : Tree
        The model's tree.
    world : list
        Placements (R, p) of every link in the base frame (:func:`modelgen.algorithms.kinematics.world_placements`).
    frame : str
        A frame name (``tree.frames``).

    Returns
    -------
    casadi.SX
        (4, 4) X_0F [m].
    """
    rot, pos = frame_placement(tree, world, frame)
    return ca.vertcat(ca.horzcat(rot, pos), ca.horzcat(0, 0, 0, 1))


def frame_jacobian(tree: Tree, world: list, frame: str) -> ca.SX:
    """Compute the geometric Jacobian of a frame (LOCAL_WORLD_ALIGNED, see the module docstring).

    Parameters
    ----------
    tree : Tree
        The model's tree.
    world : list
        Placements (R, p) of every link in the base frame (:func:`modelgen.algorithms.kinematics.world_placements`).
    frame : str
        A frame name (``tree.frames``).

    Returns
    -------
    casadi.SX
        (6, nq): rows [linear velocity of the origin (m/s); angular velocity (rad/s)] per unit rate.
    """
    _, p_f = frame_placement(tree, world, frame)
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
