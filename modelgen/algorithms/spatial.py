"""3-D helpers on CasADi SX: rotations, placements, composite rigid-body inertia.

A placement is (R, p): ``x_parent = R · x_child + p``. Vectors are 3×1 SX, matrices 3×3 SX.
Constant coefficients are folded while building so that zero terms never reach the graph.
"""

from __future__ import annotations

import math

import casadi as ca

from modelgen.rotation import rpy_entries

# A constant angle within ANGLE_SNAP of a multiple of π/2 is that multiple: URDFs print π/2 and π
# with 12 digits (1.57079632679, 3.14159265359: 5e-12 and 2e-13 off), which leaves first moments
# that no motion excites at 1e-13 instead of exactly 0. The rotation moves by at most ANGLE_SNAP,
# well inside the 1e-9 Pinocchio gate (the gate error is about the angle change: allegro's
# 1.5707963259, 9e-10 off, would cost 8.9e-10, so coarser prints such as 1.5708 are kept as written).
ANGLE_SNAP = 1e-10


def sx3(values) -> ca.SX:
    """Stack three numbers or SX scalars as a column.

    Parameters
    ----------
    values : sequence
        Floats or SX scalars.

    Returns
    -------
    casadi.SX
        (len(values), 1).
    """
    return ca.vertcat(*[ca.SX(v) if isinstance(v, (int, float)) else v for v in values])


def skew(v: ca.SX) -> ca.SX:
    """Build the cross-product matrix [v]×.

    Parameters
    ----------
    v : casadi.SX
        (3, 1) vector.

    Returns
    -------
    casadi.SX
        (3, 3) with [v]× w = v × w.
    """
    return ca.vertcat(ca.horzcat(0, -v[2], v[1]), ca.horzcat(v[2], 0, -v[0]), ca.horzcat(-v[1], v[0], 0))


def cross(a: ca.SX, b: ca.SX) -> ca.SX:
    """Compute the cross product a × b entry by entry.

    Parameters
    ----------
    a, b : casadi.SX
        (3, 1) vectors.

    Returns
    -------
    casadi.SX
        (3, 1) a × b.
    """
    return ca.vertcat(a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def rpy_rotation(rpy) -> ca.SX:
    """Build R = Rz(yaw)·Ry(pitch)·Rx(roll) (URDF convention).

    Float angles give a constant matrix, exact (0, ±1) within ANGLE_SNAP of multiples of π/2.

    Parameters
    ----------
    rpy : sequence of 3
        (roll, pitch, yaw) [rad], floats or SX.

    Returns
    -------
    casadi.SX
        (3, 3) rotation.
    """
    if all(isinstance(a, (int, float)) for a in rpy):
        return ca.SX([[_snap(x) for x in row] for row in rpy_entries(*rpy, sin=_sin, cos=_cos)])
    e = rpy_entries(*[ca.SX(a) if isinstance(a, (int, float)) else a for a in rpy], sin=ca.sin, cos=ca.cos)
    return ca.vertcat(*[ca.horzcat(*row) for row in e])


def _sin_cos(angle: float) -> tuple[float, float]:
    """(sin, cos) of a constant angle, exactly (0 or ±1) within ANGLE_SNAP of a multiple of π/2
    (only for |angle| ≤ 100 rad, which covers any written angle; huge floats are left to math)."""
    if abs(angle) <= 100.0:
        k = round(angle / (math.pi / 2))
        if abs(angle - k * (math.pi / 2)) <= ANGLE_SNAP:
            return ((0.0, 1.0), (1.0, 0.0), (0.0, -1.0), (-1.0, 0.0))[k % 4]
    return math.sin(angle), math.cos(angle)


def _sin(angle: float) -> float:
    return _sin_cos(angle)[0]


def _cos(angle: float) -> float:
    return _sin_cos(angle)[1]


def _snap(x: float) -> float:
    """Round entries within 1e-15 of 0 or ±1 (cos(π/2) = 6e-17 would block constant folding)."""
    for target in (0.0, 1.0, -1.0):
        if abs(x - target) < 1e-15:
            return target
    return x


def axis_rotation(axis: tuple[float, float, float], angle: ca.SX) -> ca.SX:
    """Build the rotation about a constant axis (Rodrigues), folded per entry.

    R_ij = a_i a_j + (δ_ij − a_i a_j) cos θ + [a]×_ij sin θ.

    Parameters
    ----------
    axis : tuple of 3 float
        Unit axis a.
    angle : casadi.SX
        θ [rad].

    Returns
    -------
    casadi.SX
        (3, 3) rotation.
    """
    c, s = ca.cos(angle), ca.sin(angle)
    a = axis
    sk = ((0.0, -a[2], a[1]), (a[2], 0.0, -a[0]), (-a[1], a[0], 0.0))
    rows = []
    for i in range(3):
        row = []
        for j in range(3):
            u = a[i] * a[j]
            v = (1.0 if i == j else 0.0) - u
            terms = [t for t in (_coef(u, None), _coef(v, c), _coef(sk[i][j], s)) if t is not None]
            row.append(sum(terms[1:], terms[0]) if terms else ca.SX(0))
        rows.append(ca.horzcat(*row))
    return ca.vertcat(*rows)


def _coef(k: float, x):
    if abs(k) < 1e-15:
        return None
    if x is None:
        return ca.SX(k)
    return x if k == 1.0 else (-x if k == -1.0 else k * x)


def compose(a, b):
    """Compose two placements: a∘b = (Ra Rb, Ra pb + pa).

    Parameters
    ----------
    a, b : tuple
        Placements (R (3, 3), p (3, 1)).

    Returns
    -------
    tuple
        The placement a∘b.
    """
    return ca.mtimes(a[0], b[0]), ca.mtimes(a[0], b[1]) + a[1]


def scaled_axis(axis, x: ca.SX) -> ca.SX:
    """Compute a x for a constant axis a, skipping zero and unit components.

    Parameters
    ----------
    axis : tuple of 3 float
        The axis a.
    x : casadi.SX
        Scalar.

    Returns
    -------
    casadi.SX
        (3, 1) a x.
    """
    return sx3([0.0 if k == 0.0 else (x if k == 1.0 else k * x) for k in axis])


def dot_axis(axis, v: ca.SX) -> ca.SX:
    """Compute aᵀ v for a constant axis a, skipping zero components.

    Parameters
    ----------
    axis : tuple of 3 float
        The axis a.
    v : casadi.SX
        (3, 1) vector.

    Returns
    -------
    casadi.SX
        Scalar aᵀ v.
    """
    terms = [v[i] if k == 1.0 else k * v[i] for i, k in enumerate(axis) if k != 0.0]
    return sum(terms[1:], terms[0])


def origin_inertia(mass, com: ca.SX, inertia_com: ca.SX) -> tuple:
    """Move an inertia to the link origin (parallel axes): I_o = I_c + m (cᵀc 1 − c cᵀ).

    Parameters
    ----------
    mass : Scalar
        m [kg].
    com : casadi.SX
        (3, 1) centre of mass c [m].
    inertia_com : casadi.SX
        (3, 3) inertia about c [kg·m²].

    Returns
    -------
    tuple
        (m, h (3, 1), I_o (3, 3)) with h = m c.
    """
    h = mass * com
    io = inertia_com + mass * (ca.mtimes(com.T, com) * ca.SX.eye(3) - ca.mtimes(com, com.T))
    return mass, h, io


def moved_inertia(placement, body: tuple, onto: tuple | None = None) -> tuple:
    """Express a child's (m, h, I_o) in its parent frame through a placement (R, p).

    Plus ``onto`` (a body already in the parent frame, e.g. the parent link itself), if given:
    h' = R h + m p;  I' = R I Rᵀ + m(pᵀp 1 − p pᵀ) + 2(pᵀRh) 1 − p (Rh)ᵀ − (Rh) pᵀ.

    Entry by entry, only the upper triangle (I' is symmetric): diagonal i gets m Σ_{k≠i} p_k² +
    2 Σ_{k≠i} p_k (Rh)_k, entry (i, j) gets −m p_i p_j − p_i (Rh)_j − p_j (Rh)_i. Constant terms
    (numeric inertias and offsets) are added first, so they fold into one constant per entry.

    Parameters
    ----------
    placement : tuple
        (R (3, 3), p (3, 1)) of the child in the parent.
    body : tuple
        (m, h (3, 1), I_o (3, 3)) of the child in its frame.
    onto : tuple or None, optional
        A body in the parent frame to add to.

    Returns
    -------
    tuple
        (m, h (3, 1), I_o (3, 3)) in the parent frame.
    """
    rot, p = placement
    m, h, io = body
    rh = ca.mtimes(rot, h)
    rio = ca.mtimes(rot, io)
    ent = {}
    for i in range(3):
        for j in range(i, 3):
            terms = [] if onto is None else [onto[2][i, j]]
            if i == j:
                others = [k for k in range(3) if k != i]
                terms += [
                    m * sum((p[k] * p[k] for k in others[1:]), p[others[0]] * p[others[0]]),
                    sum(((2 * p[k]) * rh[k] for k in others[1:]), (2 * p[others[0]]) * rh[others[0]]),
                ]
            else:  # factors ordered so that constant coefficients (−p_i, 2 p_k) fold
                terms += [-(m * (p[i] * p[j])), (-p[i]) * rh[j], (-p[j]) * rh[i]]
            terms.append(sum((rio[i, k] * rot[j, k] for k in range(1, 3)), rio[i, 0] * rot[j, 0]))
            ent[i, j] = sum_constants_first(terms)
    i_new = ca.vertcat(*[ca.horzcat(*[ent[min(i, j), max(i, j)] for j in range(3)]) for i in range(3)])
    h_new = ca.vertcat(
        *[sum_constants_first(([] if onto is None else [onto[1][i]]) + [m * p[i], rh[i]]) for i in range(3)]
    )
    return (m if onto is None else onto[0] + m), h_new, i_new


def sum_constants_first(terms: list) -> ca.SX:
    """Sum terms, the constant ones first (one folded constant), then the others in order.

    Parameters
    ----------
    terms : list
        Floats or SX scalars (at least one).

    Returns
    -------
    casadi.SX
        The sum.
    """
    terms = [ca.SX(t) for t in terms]
    const = [t for t in terms if t.is_constant()]
    rest = [t for t in terms if not t.is_constant()]
    ordered = ([sum(const[1:], const[0])] if const else []) + rest
    return sum(ordered[1:], ordered[0])
