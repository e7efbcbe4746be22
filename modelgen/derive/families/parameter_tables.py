"""Parameter tables (functions of p only):
friction_params(p) → nq×3 [viscous N·m·s/rad, Coulomb N·m, static N·m] per joint;
motor_friction_params(p) → n_drive×3 per drive coordinate (when an actuation map exists);
elastic_params(p) → n_ind×3 [stiffness N·m/rad, motor inertia kg·m², motor damping N·m·s/rad];
tendon_params(p) → n_ind×4 [pretension N·m, backlash rad, stiffness N·m/rad, friction N·m].
Rows of elastic/tendon tables follow the drive coordinates (MOTOR_NAMES) when an actuation map
exists, else the independent joints.
"""

from __future__ import annotations

import casadi as ca

from modelgen.algorithms.friction import friction_parameters
from modelgen.derive.context import DerivationContext

TABLES = {
    "elastic": ("stiffness", "motor_inertia", "motor_damping"),
    "tendon": ("pretension", "backlash", "stiffness", "friction"),
}


def emit(ctx: DerivationContext) -> None:
    """Add this family's routines (module docstring) to the context.

    Parameters
    ----------
    ctx : DerivationContext
        The shared derivation state.

    Returns
    -------
    None
        Nothing: no manifest entries.
    """
    tree, p = ctx.tree, [(ctx.parg, ctx.sym.p)]
    coords = [b for b in tree.bodies if b.coordinate is not None]
    rows = friction_parameters([b.joint.friction for b in coords])
    ctx.add(
        "friction_params",
        p,
        _table(rows),
        (tree.nq, 3),
        "viscous, Coulomb, static friction per joint",
        "friction_params",
        api_doc="Friction per joint, (..., NQ, 3): [viscous N·m·s/rad, Coulomb N·m, static N·m].",
    )
    drive = next((cs for cs in ctx.coordinates if cs.kind == "drive"), None)
    if drive is not None and drive.extra_friction:
        rows = friction_parameters(list(drive.extra_friction))
        ctx.add(
            "motor_friction_params",
            p,
            _table(rows),
            (drive.n, 3),
            "friction per drive coordinate",
            "motor_friction_params",
            api_doc="Friction acting on each drive coordinate (MOTOR_NAMES), (..., NQ_DRIVE, 3): "
            "[viscous, Coulomb, static].",
        )
    independent = tree.independent_joints
    kinds = {j.transmission.kind for j in independent}
    for kind, keys in TABLES.items():
        if kind in kinds:
            rows = [[j.transmission.get(k) if j.transmission.kind == kind else 0.0 for k in keys] for j in independent]
            ctx.add(
                f"{kind}_params",
                p,
                _table(rows),
                (len(independent), len(keys)),
                f"{kind} transmission per independent joint",
                f"{kind}_params",
                api_doc=f"{kind.capitalize()} transmission per drive coordinate (or independent joint), "
                f"(..., n, {len(keys)}): [{', '.join(keys)}] (SI).",
            )


def _table(rows) -> ca.SX:
    return ca.vertcat(*[ca.horzcat(*[ca.SX(v) if isinstance(v, float) else v for v in row]) for row in rows])
