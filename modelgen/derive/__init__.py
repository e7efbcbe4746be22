"""Derive every kernel of a spec once, as IR routines (the one derivation all printers share).

The work is split into kernel families (one module each under ``modelgen/derive/families/``);
each family reads the shared :class:`DerivationContext` and adds routines. To add kernels,
write a family and list it in :data:`FAMILIES`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca

from modelgen.algorithms.friction import friction_torque
from modelgen.algorithms.inverse_dynamics import inverse_dynamics
from modelgen.algorithms.kinematics import frame_jacobian, link_placements, world_placements
from modelgen.algorithms.lagrangian import coriolis_matrix, gravity_vector
from modelgen.algorithms.mass_matrix import mass_matrix
from modelgen.derive.context import DerivationContext
from modelgen.derive.families import derivatives, dynamics, elastic, extra_kernels, parameter_tables, regressors
from modelgen.ir import Routine
from modelgen.model.coordinates import CoordinateSet, coordinate_sets
from modelgen.model.resolve import build_model
from modelgen.model.tree import Tree
from modelgen.spec.names import kernel_stem
from modelgen.spec.types import RobotSpec

FAMILIES = [
    dynamics.emit,
    parameter_tables.emit,
    extra_kernels.emit,
    elastic.emit,
    regressors.emit,
    derivatives.emit,
]


@dataclass
class DerivedModel:
    """Every routine of one spec, with the model they were derived from.

    Parameters
    ----------
    spec : RobotSpec
        The spec.
    tree : Tree
        Its resolved tree.
    coordinates : list of CoordinateSet
        Its coordinate sets (joint, reduced, drive).
    routines : list of Routine
        The IR routines, in build order.
    frame_kernels : dict of str to str
        Frame name → identifier stem used in kernel names.
    info : dict
        Extra manifest entries from the kernel families ("constants": module constants).
    """

    spec: RobotSpec
    tree: Tree
    coordinates: list[CoordinateSet]
    routines: list[Routine] = field(default_factory=list)
    frame_kernels: dict[str, str] = field(default_factory=dict)  # frame name -> kernel stem
    info: dict = field(default_factory=dict)  # extra manifest entries from families


def derive(spec: RobotSpec, progress=None) -> DerivedModel:
    """Derive all routines of a spec.

    Parameters
    ----------
    spec : RobotSpec
        A loaded spec.
    progress : callable, optional
        ``progress(kernel_name)`` is told of each kernel as it is lowered.

    Returns
    -------
    DerivedModel
        The routines of every family in :data:`FAMILIES` and the manifest extras.
    """
    tree, sym = build_model(spec)
    frames = {f: kernel_stem(f) for f in tree.frames}
    if len(set(frames.values())) != len(frames):
        raise ValueError("two frame names map to the same kernel name; rename one")
    local = link_placements(tree, sym.q)
    ctx = DerivationContext(
        spec, tree, sym, coordinate_sets(tree), frames, local, world_placements(tree, local), progress=progress
    )
    ctx.full["M"] = mass_matrix(tree, local, sym.q)
    ctx.full["C"] = coriolis_matrix(ctx.full["M"], sym.q, sym.qd)
    ctx.full["G"] = gravity_vector(tree, ctx.world, sym.q)
    ctx.full["tau"] = inverse_dynamics(tree, local, sym.qd, sym.qdd)
    ctx.full["h"] = ca.substitute([ctx.full["tau"]], [sym.qdd], [ca.SX.zeros(tree.nq)])[0]
    ctx.full.update({f"J:{f}": frame_jacobian(tree, ctx.world, f) for f in tree.frames})
    ctx.full["friction"] = friction_torque([b.joint.friction for b in tree.bodies if b.coordinate is not None], sym.qd)
    model = DerivedModel(spec, tree, ctx.coordinates, frame_kernels=frames)
    for family in FAMILIES:
        info = family(ctx)
        if info:
            constants = {**model.info.get("constants", {}), **info.get("constants", {})}
            model.info.update(info)
            if constants:  # module-level constants of the package (name -> repr-able value)
                model.info["constants"] = constants
    model.routines = ctx.routines
    names = [r.name for r in model.routines]
    clashes = sorted({n for n in names if names.count(n) > 1})
    if clashes:  # the spec checks rule this out; a new kernel family must not reintroduce it
        raise ValueError(f"two kernels would be named {', '.join(clashes)}; rename the frames involved")
    return model
