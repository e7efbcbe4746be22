"""Link inertias as (m, h = m·c, I_o) about the link origin, in link axes (SI units)."""

from __future__ import annotations

import casadi as ca

from modelgen.algorithms.spatial import origin_inertia, sx3
from modelgen.model.tree import Tree


def link_inertias(tree: Tree) -> list:
    """Compute every link's inertia about its origin, in link axes.

    Parameters
    ----------
    tree : Tree
        The model's tree.

    Returns
    -------
    list
        Per body, (m [kg], h = m c (3, 1) [kg·m], I_o (3, 3) [kg·m²]) or None for a massless link.
    """
    out = []
    for b in tree.bodies:
        inertial = b.inertia
        if inertial is None:
            out.append(None)
            continue
        ixx, iyy, izz, ixy, ixz, iyz = inertial.inertia
        ic = ca.vertcat(ca.horzcat(ixx, ixy, ixz), ca.horzcat(ixy, iyy, iyz), ca.horzcat(ixz, iyz, izz))
        out.append(origin_inertia(inertial.mass, sx3(inertial.com), ic))
    return out


def armatures(tree: Tree) -> list:
    """List the reflected rotor inertia of each coordinate (added to M's diagonal).

    Parameters
    ----------
    tree : Tree
        The model's tree.

    Returns
    -------
    list
        Per coordinate in q order, the armature [kg·m² or kg] (float or SX of p).
    """
    return [b.joint.armature for b in tree.bodies if b.coordinate is not None]
