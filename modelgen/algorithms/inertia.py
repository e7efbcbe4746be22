"""Link inertias as (m, h = m·c, I_o) about the link origin, in link axes (SI units)."""

from __future__ import annotations

import casadi as ca

from modelgen.algorithms.spatial import origin_inertia, sx3
from modelgen.model.symbols import Symbols
from modelgen.model.tree import Tree


def link_inertias(tree: Tree, sym: Symbols) -> list:
    """One (m, h, I_o) per body, or None for a massless link."""
    out = []
    for b in tree.bodies:
        inertial = tree.spec.links.get(b.name)
        if inertial is None:
            out.append(None)
            continue
        ixx, iyy, izz, ixy, ixz, iyz = (sym.value(v) for v in inertial.inertia)
        ic = ca.vertcat(ca.horzcat(ixx, ixy, ixz), ca.horzcat(ixy, iyy, iyz), ca.horzcat(ixz, iyz, izz))
        out.append(origin_inertia(sym.value(inertial.mass), sx3([sym.value(v) for v in inertial.com]), ic))
    return out


def armatures(tree: Tree, sym: Symbols) -> list:
    """Reflected rotor inertia per coordinate [kg·m² or kg], added to M's diagonal."""
    return [sym.value(b.joint.armature) for b in tree.bodies if b.coordinate is not None]
