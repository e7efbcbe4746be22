"""Regressors in every coordinate set (suffix "", "_reduced", "_drive"):

  Yd{s}(q, qd, qdr, qddr, p) → n×L,  theta_d{s}(p) → L:   Yd θ^d = M q̈_r + C(q, q̇) q̇_r + G
      (+ B q̇_r + F_c sign(q̇) for declared friction), C Christoffel (seed 003 Property 3);
  Yd_base{s}, theta_base{s}:  the same torque with the identifiable base parameters;
  Yg{s}(q, p) → n×4nb,  theta_g{s}(p):  G = Yg θ^g, θ^g = [m, m·c] per body (seed 001 LS);
  Yk{s}(q, qd, p) → 3×P,  theta_k{s}(p):  v_tip = J[:3] q̇ = Yk θ^k (seed 003 eq. (4)),
      only when the spec lists ``kinematic_parameters``.
In a coordinate set x with q = T x + c: Y_x = Tᵀ Y(T x + c, T ẋ, T ẋ_r, T ẍ_r) (+ motor friction
columns in drive space), Yk_x = Yk(T x + c, T ẋ). Parameter orders are module constants
(THETA_D_NAMES{S}, ...) and manifest entries; base parameters are listed as expressions.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from modelgen.algorithms.base_parameters import base_parameters
from modelgen.algorithms.kinematic_regressor import NotLinearError, kinematic_regressor
from modelgen.algorithms.kinematics import frame_jacobian
from modelgen.algorithms.regressor import INERTIA_KEYS, inertial_parameters, joint_columns, rigid_body_regressor
from modelgen.algorithms.spatial import sx3
from modelgen.derive.context import DerivationContext
from modelgen.derive.families.dynamics import COORD
from modelgen.errors import SpecError
from modelgen.ir import Arg, lower
from modelgen.symbolic import routine_to_sympy, sympy_number

GRAVITY_KEYS = INERTIA_KEYS[:4]
N_STATES = 40  # random states stacked for the base parameters (≥ L / n rows are needed)
TASK_FRAME = "tip"
NUMBER = {"max_den": 100, "digits": 12}  # readable numbers: a fraction p/q (q ≤ 100) when exact, else 12 digits


def _col(values) -> ca.SX:
    return ca.vertcat(*[ca.SX(v) if isinstance(v, float) else v for v in values]) if values else ca.SX.zeros(0, 1)


def emit(ctx: DerivationContext) -> dict:
    """Add this family's routines (module docstring) to the context.

    Parameters
    ----------
    ctx : DerivationContext
        The shared derivation state.

    Returns
    -------
    dict
        "regressors" (base parameters per coordinate set) and "constants" (column names).
    """
    tree, sym = ctx.tree, ctx.sym
    n = tree.nq
    qdr, qddr = ca.SX.sym("qdr", n), ca.SX.sym("qddr", n)
    g = sx3(tree.gravity)
    Y_rb = rigid_body_regressor(tree, ctx.local, sym.qd, qdr, qddr, g)
    th_rb, names_rb = inertial_parameters(tree, ctx.local)
    frictions = [b.joint.friction for b in tree.bodies if b.coordinate is not None]
    cols, th_j, names_j = joint_columns(tree, frictions, sym.qd, qdr, qddr, tree.joint_names)
    Yd = ca.horzcat(Y_rb, *cols)
    theta_d, names_d = th_rb + th_j, names_rb + names_j
    zero = ca.SX.zeros(n)
    Yg = rigid_body_regressor(tree, ctx.local, zero, zero, zero, g, GRAVITY_KEYS)
    theta_g, names_g = inertial_parameters(tree, ctx.local, GRAVITY_KEYS)
    kin = _kinematic(ctx)
    constants, info = {}, {}
    for cs in ctx.coordinates:
        s, S, nx = cs.suffix, cs.suffix.upper(), cs.n
        x, xd, _ = ctx.coordinate_symbols(cs)
        xdr, xddr = (
            (qdr, qddr) if cs.kind == "joint" else (ca.SX.sym(f"xdr_{cs.kind}", nx), ca.SX.sym(f"xddr_{cs.kind}", nx))
        )
        T, Tt = ca.DM(cs.T), ca.DM(cs.T).T
        src = [sym.q, sym.qd, qdr, qddr]
        dst = [ca.mtimes(T, x) + ca.DM(cs.c), ca.mtimes(T, xd), ca.mtimes(T, xdr), ca.mtimes(T, xddr)]
        Yx = ca.mtimes(Tt, Yd if cs.kind == "joint" else ca.substitute([Yd], src, dst)[0])
        th_x, nm_x = list(theta_d), list(names_d)
        if cs.extra_friction:
            mc, mth, mnm = joint_columns(tree, list(cs.extra_friction), xd, xdr, xddr, cs.names, with_armature=False)
            Yx = ca.horzcat(Yx, *mc)
            th_x, nm_x = th_x + mth, nm_x + [f"motor:{k}" for k in mnm]
        L = len(nm_x)
        coord = COORD[cs.kind]
        state = [
            (Arg("q", (nx,), "rad or m"), x),
            (Arg("qd", (nx,), "rad/s or m/s"), xd),
            (Arg("qdr", (nx,), "reference rates, rad/s or m/s"), xdr),
            (Arg("qddr", (nx,), "reference accelerations, rad/s² or m/s²"), xddr),
            (ctx.parg, sym.p),
        ]
        pin = [(ctx.parg, sym.p)]
        ctx.add(
            f"Yd{s}",
            state,
            Yx,
            (nx, L),
            "Slotine-Li dynamic regressor",
            f"Yd{s}",
            api_doc=f"Slotine-Li regressor Yd, (..., n, {L}): Yd @ theta_d{s}(p) = M qddr + C(q, qd) qdr + G "
            f"(+ viscous*qdr + coulomb*sign(qd) where friction is declared) [N·m or N], C the Christoffel "
            f"Coriolis matrix (seed 003 Property 3). Columns: THETA_D_NAMES{S} (per moving body "
            f"[m, mc_x, mc_y, mc_z, Ixx, Ixy, Iyy, Ixz, Iyz, Izz], inertia about the link origin in link "
            f"axes, fixed links merged; then armature, viscous, Coulomb). {coord}; qd its rates; qdr, "
            f"qddr reference rates and accelerations. Depends on p only through the geometry.",
        )
        ctx.add(
            f"theta_d{s}",
            pin,
            _col(th_x),
            (L,),
            "dynamic parameters",
            f"theta_d{s}",
            api_doc=f"Dynamic parameters theta_d, ({L},) in THETA_D_NAMES{S} order (SI: kg, kg·m, kg·m², "
            f"N·m·s/rad, N·m), linear in each link's mass, first moment and inertia.",
        )
        f = ca.Function("Y", [x, xd, xdr, xddr, sym.p], [Yx])
        basis, bp_info = _base(ctx, cs, f, Yx, th_x, nm_x)
        nb = len(basis.indep)
        ctx.add(
            f"Yd_base{s}",
            state,
            Yx[:, list(basis.indep)],
            (nx, nb),
            "base-parameter regressor",
            f"Yd_base{s}",
            api_doc=f"Base-parameter regressor, (..., n, {nb}): Yd_base @ theta_base{s}(p) = Yd @ theta_d "
            f"(columns THETA_BASE_NAMES{S}, the independent columns of Yd). Arguments as Yd{s}.",
        )
        ctx.add(
            f"theta_base{s}",
            pin,
            bp_info.pop("_expr"),
            (nb,),
            "base parameters",
            f"theta_base{s}",
            api_doc=f"Base (identifiable) parameters, ({nb},): theta_indep + K(p) theta_dep, "
            f"THETA_BASE_NAMES{S}; the expressions are in manifest.json 'regressors'.",
        )
        Ygx = ca.mtimes(Tt, ca.substitute([Yg], [sym.q], [dst[0]])[0])
        ctx.add(
            f"Yg{s}",
            ctx.args(cs, "q"),
            Ygx,
            (nx, len(names_g)),
            "gravity regressor",
            f"Yg{s}",
            api_doc=f"Gravity regressor, (..., n, {len(names_g)}): G{s}(q) = Yg @ theta_g{s}(p) [N·m or N] "
            f"(seed 001 least-squares gravity identification). Columns THETA_G_NAMES: [m, mc_x, mc_y, "
            f"mc_z] per moving body. {coord}.",
        )
        ctx.add(
            f"theta_g{s}",
            pin,
            _col(theta_g),
            (len(names_g),),
            "gravity parameters",
            f"theta_g{s}",
            api_doc=f"Gravity parameters theta_g, ({len(names_g)},): masses [kg] and first moments [kg·m] in "
            "THETA_G_NAMES order.",
        )
        constants[f"THETA_D_NAMES{S}"] = tuple(nm_x)
        constants[f"THETA_BASE_NAMES{S}"] = tuple(nm_x[k] for k in basis.indep)
        info[cs.kind or "joint"] = bp_info
        if kin is not None:
            Yk, idx, kn = kin
            Ykx = ca.substitute([Yk], [sym.q, sym.qd], dst[:2])[0]
            ctx.add(
                f"Yk{s}",
                ctx.args(cs, "q", "qd"),
                Ykx,
                (3, len(idx)),
                "kinematic regressor",
                f"Yk{s}",
                api_doc=f"Kinematic regressor of frame {TASK_FRAME!r}, (..., 3, {len(idx)}): "
                f"jacobian{s}(q)[:3] @ qd = Yk @ theta_k{s}(p) [m/s] (Cheah adaptive Jacobian, seed 003 "
                f"eq. (4)), columns THETA_K_NAMES. {coord}; qd its rates.",
            )
            ctx.add(
                f"theta_k{s}",
                pin,
                _col([sym.p[i] for i in idx]),
                (len(idx),),
                "kinematic parameters",
                f"theta_k{s}",
                api_doc=f"Kinematic parameters theta_k, ({len(idx)},) [m], THETA_K_NAMES order (kinematic_parameters).",
            )
    constants["THETA_G_NAMES"] = tuple(names_g)
    if kin is not None:
        constants["THETA_K_NAMES"] = tuple(kin[2])
    return {"regressors": info, "constants": constants}


def _kinematic(ctx: DerivationContext):
    """(Yk, parameter indices, names) for the task frame, or None without kinematic_parameters."""
    spec = ctx.spec
    if not spec.kinematic_parameters:
        return None
    names = list(spec.parameters)
    idx = [names.index(k) for k in spec.kinematic_parameters]
    J = frame_jacobian(ctx.tree, ctx.world, TASK_FRAME)
    v = ca.mtimes(J[0:3, :], ctx.sym.qd)
    try:
        Yk = kinematic_regressor(v, ctx.sym.p, idx, [ctx.sym.q, ctx.sym.qd])
    except NotLinearError as exc:
        if exc.index is None:
            raise SpecError(
                spec.source,
                None,
                "kinematic_parameters",
                list(spec.kinematic_parameters),
                f"frame {TASK_FRAME!r}: {exc.reason}",
            ) from None
        k = idx.index(exc.index)
        raise SpecError(
            spec.source, None, f"kinematic_parameters[{k}]", names[exc.index], f"frame {TASK_FRAME!r}: {exc.reason}"
        ) from None
    return Yk, idx, list(spec.kinematic_parameters)


def _base(ctx: DerivationContext, cs, f, Yx, theta, names):
    """Base parameters of one coordinate set: (BaseParameters, manifest entry with '_expr')."""
    sym = ctx.sym
    p0 = np.array([float(v) for v in ctx.spec.parameters.values()])
    geo = [k for k in range(sym.p.numel()) if ca.depends_on(Yx, sym.p[k])]
    rng = np.random.default_rng(12345)
    nx = cs.n
    states = [rng.uniform(-np.pi, np.pi, (4, nx)) for _ in range(N_STATES)]

    def stacked(gvals):
        p = p0.copy()
        p[geo] = gvals
        return np.vstack([np.asarray(f(*st, p)) for st in states])

    basis = base_parameters(stacked, len(names), p0[geo])
    theta_sx = _col(theta)
    gsym = [sym.p[k] for k in geo]
    K = ca.SX.zeros(len(basis.indep), len(basis.dep))
    for mono, c in zip(basis.monomials, basis.coef):
        factor = ca.SX(1.0)
        for k, e in enumerate(mono):
            for _ in range(e):
                factor = factor * gsym[k]
        K = K + ca.DM(c) * factor
    expr = theta_sx[list(basis.indep)]
    if basis.dep:
        expr = expr + ca.mtimes(K, theta_sx[list(basis.dep)])
    entry = {
        "names": [names[k] for k in basis.indep],
        "dependent": [names[k] for k in basis.dep],
        "exact_in_p": basis.exact_in_p,
        "n_states": N_STATES,
        "expressions": _readable(ctx, basis, names, geo, theta),
        "_expr": expr,
    }
    return basis, entry


def _readable(ctx, basis, names, geo, theta) -> dict:
    """Each base parameter as text in θ^d names and in the spec's parameters (sympy)."""
    import sympy

    psyms = [sympy.Symbol(k) for k in ctx.spec.parameters]
    tsyms = [sympy.Symbol(k) for k in names]
    g = [psyms[k] for k in geo]
    K = sympy.zeros(len(basis.indep), len(basis.dep))
    for mono, c in zip(basis.monomials, basis.coef):
        factor = sympy.Integer(1)
        for k, e in enumerate(mono):
            factor *= g[k] ** e
        K += sympy.Matrix(c.shape[0], c.shape[1], lambda i, j, c=c: sympy_number(c[i, j], **NUMBER)) * factor
    values = _theta_to_sympy(ctx, theta, psyms)
    out = {}
    for r, i in enumerate(basis.indep):
        terms = [(K[r, c], j) for c, j in enumerate(basis.dep) if K[r, c] != 0]
        in_theta = tsyms[i] + sympy.Add(*[k * tsyms[j] for k, j in terms])
        in_p = sympy.expand(values[i] + sympy.Add(*[k * values[j] for k, j in terms]))
        out[names[i]] = {"theta_d": sympy.sstr(in_theta), "parameters": sympy.sstr(in_p)}
    return out


def _theta_to_sympy(ctx, theta, psyms) -> list:
    """θ^d entries (floats or SX of p) as SymPy expressions of the parameter symbols ``psyms``:
    lowered to one IR routine and read back by :func:`modelgen.symbolic.routine_to_sympy`."""
    p = ctx.sym.p
    r = lower("theta_readable", [(Arg("p", (p.numel(),)), p)], [(Arg("out", (len(theta),)), _col(theta))])
    out = routine_to_sympy(r, [psyms], constant=lambda v: sympy_number(v, **NUMBER))[0][0]
    return [out[k, 0] for k in range(len(theta))]
