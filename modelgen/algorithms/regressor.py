"""Slotine–Li dynamic regressor Y^d: M(q) q̈_r + C(q, q̇) q̇_r + G(q) = Y^d(q, q̇, q̇_r, q̈_r) θ^d,
with C the Christoffel Coriolis matrix (Ṁ − 2C skew), by a Newton–Euler pass in the style of
Niemeyer & Slotine (1991).

Spatial vectors in link frames, at the link origin: motion (ω, v), force (n, f). Forward pass
with the actual rates q̇ and the reference rates/accelerations q̇_r, q̈_r (S_i the joint axis):
  v_i = X_ip v_p + S_i q̇_i,   v_r,i = X_ip v_r,p + S_i q̇_r,i,
  a_r,i = X_ip a_r,p + S_i q̈_r,i + v_r,i × S_i q̇_i        (= d/dt(J_i) q̇_r + J_i q̈_r),
  a_r,0 = (0, −g).
Body wrench (linear in the body's inertia I_i):
  f_i = I_i a_r,i + ½[v_i ×* (I_i v_r,i) + v_r,i ×* (I_i v_i) + I_i (v_i × v_r,i)],
which is I a + v ×* I v for q̇_r = q̇ (the RNEA). Summed as τ_j = Σ_i S_jᵀ X*_ji f_i it gives
C q̇_r with the Christoffel C: the Christoffel C is the one factorization whose bilinear form
C(q, x) y is symmetric in (x, y) (Γ_ijk = Γ_ikj), and +½ I (v × v_r) cancels the antisymmetric
part of I J̇ q̇_r (a plain RNEA with mixed rates, or the sign −½, does not; checked against
``coriolis_matrix`` in tests). Cf. Niemeyer & Slotine (1991); Echeandia & Wensing (2021).
Because f_i is linear in I_i, column k of body i is
  Y[j, (i, k)] = (X_ij S_j)ᵀ f_i(e_k):
the ancestor axis S_j carried down to frame i (one motion transform per ancestor pair), dotted
with the closed-form wrench of a unit inertia parameter (:func:`unit_wrenches`, sparse).

θ^d per moving body (its link plus every link rigidly attached to it, merged as Pinocchio does;
still linear in each link's parameters), Pinocchio's dynamic-parameter order
  [m, m·c_x, m·c_y, m·c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]   (inertia about the link origin,
link axes), so the columns equal computeJointTorqueRegressor's; then per coordinate with a declared
armature its rotor inertia (column q̈_r,k), then per coordinate with declared friction viscous
(column q̇_r,k) and Coulomb (column sign(q̇_k)).
"""

from __future__ import annotations

import casadi as ca

from modelgen.algorithms.inertia import armatures, link_inertias
from modelgen.algorithms.spatial import compose, cross, moved_inertia, sx3
from modelgen.model.tree import Tree

INERTIA_KEYS = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
_SYM = {"Ixx": (0, 0), "Ixy": (0, 1), "Iyy": (1, 1), "Ixz": (0, 2), "Iyz": (1, 2), "Izz": (2, 2)}


def _is_zero(x) -> bool:
    return isinstance(x, float) and x == 0.0


def _mcross(a, b):
    return cross(a[0], b[0]), cross(a[0], b[1]) + cross(a[1], b[0])


def _add(a, b, k=1.0):
    return a[0] + k * b[0], a[1] + k * b[1]


def _to_child(placement, mv):
    """Motion vector of the parent frame expressed in the child frame: (Rᵀω, Rᵀ(v + ω × p))."""
    rot, p = placement
    return ca.mtimes(rot.T, mv[0]), ca.mtimes(rot.T, mv[1] + cross(mv[0], p))


def _axis(body) -> tuple:
    a = sx3(body.joint.axis)
    z = ca.SX.zeros(3, 1)
    return (a, z) if body.joint.type == "revolute" else (z, a)


def unit_wrenches(v, vr, ar) -> dict:
    """Compute the wrench (n, f) of each unit inertia parameter from f_i above.

      m:      n = 0,            f = γ,  γ = a_r,lin + ω × v_r,lin
      m·c:    n = h × γ,        f = α_r × h + ω × (ω_r × h)
      I_o:    n = I_o (α_r + ½ ω × ω_r) + ½[ω × I_o ω_r + ω_r × I_o ω],  f = 0
    (the Jacobi identity removes the rest; v = (ω, ·), v_r = (ω_r, v_r,lin), a_r = (α_r, a_r,lin)).

    Parameters
    ----------
    v, vr, ar : tuple
        Spatial velocity, reference velocity and reference acceleration (angular, linear), (3, 1) SX each.

    Returns
    -------
    dict
        Inertia key → (n, f), (3, 1) SX each or None where identically zero.
    """
    w, u = v
    wr, ur = vr
    al, be = ar
    gam = be + cross(w, ur)
    out = {"m": (None, gam)}
    for a, key in enumerate(("mcx", "mcy", "mcz")):
        e = sx3([1.0 if k == a else 0.0 for k in range(3)])
        out[key] = (cross(e, gam), cross(al, e) + cross(w, cross(wr, e)))
    y = al + 0.5 * cross(w, wr)
    for key, (r, c) in _SYM.items():
        e = ca.SX.zeros(3, 3)
        e[r, c] = 1.0
        e[c, r] = 1.0
        out[key] = (ca.mtimes(e, y) + 0.5 * (cross(w, ca.mtimes(e, wr)) + cross(wr, ca.mtimes(e, w))), None)
    return out


def supports(tree: Tree, local: list) -> tuple[list[int], list]:
    """Find every body's support and its placement in the support's parent-side frame.

    The support is the body itself if it moves, else the nearest moving ancestor (0 for the
    base); the placement is X_ps for moving bodies (p the parent's support), the constant X_sb
    for fixed ones. Fixed links are merged into their support as Pinocchio merges them.

    Parameters
    ----------
    tree : Tree
        The model's tree.
    local : list
        Placements (R, p) of every link in its parent (:func:`modelgen.algorithms.kinematics.link_placements`).

    Returns
    -------
    supports : list of int
        Per body, its support.
    placements : list of tuple
        Per body, (R, p) as above.
    """
    place = [local[0]]
    for b in tree.bodies[1:]:
        inner = tree.bodies[b.parent].coordinate is None and b.parent != 0
        place.append(compose(place[b.parent], local[b.index]) if inner else local[b.index])
    return tree.supports(), place


def regressor_bodies(tree: Tree) -> list[int]:
    """List the moving bodies that carry θ^d columns: their link or a link fixed to it has an inertia.

    Parameters
    ----------
    tree : Tree
        The model's tree.

    Returns
    -------
    list of int
        Body indices, in tree order.
    """
    sup = tree.supports()
    massive = {sup[b.index] for b in tree.bodies[1:] if b.inertia is not None}
    return [b.index for b in tree.bodies[1:] if b.coordinate is not None and b.index in massive]


def rigid_body_regressor(
    tree: Tree, local: list, qd: ca.SX, qdr: ca.SX, qddr: ca.SX, gravity: ca.SX, keys: tuple[str, ...] = INERTIA_KEYS
) -> ca.SX:
    """Compute the rigid-body block of Y^d (module docstring; Niemeyer & Slotine 1991).

    Parameters
    ----------
    tree : Tree
        The model's tree.
    local : list
        Placements (R, p) of every link in its parent (:func:`modelgen.algorithms.kinematics.link_placements`).
    qd, qdr, qddr : casadi.SX
        (nq, 1) rates, reference rates and reference accelerations.
    gravity : casadi.SX
        (3, 1) g [m/s²] in base axes.
    keys : tuple of str, optional
        Inertia columns per body (the gravity regressor uses the mass and first moments only).

    Returns
    -------
    casadi.SX
        (nq, len(keys)·nbodies) over :func:`regressor_bodies`.
    """
    nb = len(tree.bodies)
    sup, place = supports(tree, local)
    zero = ca.SX.zeros(3, 1)
    v, vr, ar = [(zero, zero)] * nb, [(zero, zero)] * nb, [(zero, zero)] * nb
    ar[0] = (zero, -gravity)
    carried: list[dict] = [dict() for _ in range(nb)]  # carried[i] = {j: X_ij S_j}, j moving ancestors
    for b in tree.bodies[1:]:
        if b.coordinate is None:
            continue
        x, par, k = place[b.index], sup[b.parent], b.coordinate
        s = _axis(b)
        vi = _add(_to_child(x, v[par]), s, qd[k])
        vri = _add(_to_child(x, vr[par]), s, qdr[k])
        ari = _add(_add(_to_child(x, ar[par]), s, qddr[k]), _mcross(vri, s), qd[k])
        v[b.index], vr[b.index], ar[b.index] = vi, vri, ari
        carried[b.index] = {j: _to_child(x, sj) for j, sj in carried[par].items()}
        carried[b.index][b.index] = s
    bodies = regressor_bodies(tree)
    Y = ca.SX.zeros(tree.nq, len(keys) * len(bodies))
    for col, i in enumerate(bodies):
        wrenches = unit_wrenches(v[i], vr[i], ar[i])
        for kk, key in enumerate(keys):
            n, f = wrenches[key]
            for j, (sw, sv) in carried[i].items():
                terms = ([ca.dot(sw, n)] if n is not None else []) + ([ca.dot(sv, f)] if f is not None else [])
                Y[tree.bodies[j].coordinate, col * len(keys) + kk] = (
                    terms[0] + terms[1] if len(terms) == 2 else terms[0]
                )
    return Y


def inertial_parameters(tree: Tree, local: list, keys: tuple[str, ...] = INERTIA_KEYS) -> tuple[list, list[str]]:
    """List θ^d of :func:`regressor_bodies`.

    Each entry is the inertia of a moving link plus every link fixed to it, about its origin, in
    its axes.

    Parameters
    ----------
    tree : Tree
        The model's tree.
    local : list
        Placements (R, p) of every link in its parent (:func:`modelgen.algorithms.kinematics.link_placements`).
    keys : tuple of str, optional
        Inertia keys per body (INERTIA_KEYS order).

    Returns
    -------
    values : list
        θ entries, floats or SX of p (SI: kg, kg·m, kg·m²).
    names : list of str
        "link.key" per entry.
    """
    inertias = link_inertias(tree)
    sup, place = supports(tree, local)
    merged: dict[int, tuple] = {}
    for b in tree.bodies[1:]:
        if inertias[b.index] is None or sup[b.index] == 0:
            continue
        s = sup[b.index]
        if b.coordinate is not None:
            merged[s] = inertias[b.index]
        else:  # a link fixed to its moving support s: moved into s's frame and added
            merged[s] = moved_inertia(place[b.index], inertias[b.index], onto=merged.get(s))
    values, names = [], []
    for i in regressor_bodies(tree):
        m, h, io = merged[i]
        full = {"m": m, "mcx": h[0], "mcy": h[1], "mcz": h[2]}
        full.update({k: io[r, c] for k, (r, c) in _SYM.items()})
        values += [full[k] for k in keys]
        names += [f"{tree.bodies[i].name}.{k}" for k in keys]
    return values, names


def joint_columns(
    tree: Tree, frictions: list, qd: ca.SX, qdr: ca.SX, qddr: ca.SX, names: tuple[str, ...], with_armature: bool = True
) -> tuple[list, list, list[str]]:
    """Build the armature and friction columns of Y^d over a set of coordinates.

    Only declared (non-zero) terms get a column: armature ⇒ q̈_r,k;  viscous ⇒ q̇_r,k;
    Coulomb ⇒ sign(q̇_k).

    Parameters
    ----------
    tree : Tree
        The model's tree.
    frictions : list of Friction
        One per coordinate.
    qd, qdr, qddr : casadi.SX
        (n, 1) rates, reference rates, reference accelerations of the coordinates.
    names : tuple of str
        Coordinate names (column labels).
    with_armature : bool, optional
        Add the joints' armature columns.

    Returns
    -------
    columns : list of casadi.SX
        (n, 1) each.
    theta : list
        The matching θ entries (floats or SX of p).
    labels : list of str
        "name.armature", "name.viscous", "name.coulomb".
    """
    n = len(names)
    cols, theta, labels = [], [], []

    def unit(k, x):
        c = ca.SX.zeros(n, 1)
        c[k] = x
        return c

    if with_armature:
        for k, arm in enumerate(armatures(tree)):
            if not _is_zero(arm):
                cols.append(unit(k, qddr[k]))
                theta.append(arm)
                labels.append(f"{names[k]}.armature")
    for k, fr in enumerate(frictions):
        b, c = fr.viscous, fr.coulomb
        if not _is_zero(b):
            cols.append(unit(k, qdr[k]))
            theta.append(b)
            labels.append(f"{names[k]}.viscous")
        if not _is_zero(c):
            cols.append(unit(k, ca.sign(qd[k])))
            theta.append(c)
            labels.append(f"{names[k]}.coulomb")
    return cols, theta, labels
