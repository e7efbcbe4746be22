"""Compare a generated package with Pinocchio at random states (the build gate).

For each kernel the error is max|ours − ref| / max(max|ref|, 1e-6) over all sampled states (a
relative error on the kernel's own scale). Reduced and drive-space kernels are checked through the chain
rule against the full reference: M_x = Tᵀ M(Tx + c) T, C_x = Tᵀ C(q, T ẋ) T, G_x = Tᵀ G,
τ_x = Tᵀ τ, J_x = J T, ∂τ_x/∂x = Tᵀ ∂τ/∂q T (derivative_pairs). T and c are the reference's own (from
the URDF's <mimic> tags and the
spec's couplings, not the package's REDUCTION_MAP), and so is the actuation map A (T_drive = T A⁻¹):
a wrong coupling shows as errors of the reduced and drive kernels, and the entries ``REDUCTION_MAP``
(max |T_pkg − T| + max |c_pkg − c|, inf when the coordinates differ) and ``ACTUATION`` compare the
package's constants directly.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from modelgen.crosscheck.pinocchio_model import Reference, frame_id, reference_model
from modelgen.spec.types import RobotSpec

TOLERANCE = 1e-9
# A kernel whose reference is (numerically) zero, e.g. C of a single joint, is compared
# absolutely: errors are divided by max(max|ref|, SCALE_FLOOR).
SCALE_FLOOR = 1e-6


def reference_terms(ref: Reference, q, qd, qdd, frames) -> dict:
    """Full-coordinate M, C, G, tau, fk and jacobian of every frame from Pinocchio.

    Parameters
    ----------
    ref : Reference
        The Pinocchio reference.
    q : numpy.ndarray
        Shape (n,): joint coordinates (rad or m), our order.
    qd : numpy.ndarray
        Shape (n,): joint velocities (rad/s or m/s).
    qdd : numpy.ndarray
        Shape (n,): joint accelerations (rad/s² or m/s²).
    frames : iterable of str
        Frame names.

    Returns
    -------
    dict
        ``M``, ``C`` (n, n), ``G``, ``tau`` (n,), ``fk:<frame>`` (4, 4) and ``jacobian:<frame>``
        (6, n; [linear; angular] in the spec's base axes), in our joint order.
    """
    m = ref.model
    d = m.createData()
    qp, vp, ap = ref.q_pin(q), ref.v_pin(qd), ref.v_pin(qdd)
    P = ref.perm
    nv = m.nv  # Eigen → NumPy drops unit dimensions: reshape everything explicitly
    out = {
        "M": _crba(ref, d, qp),
        "C": np.array(pin.computeCoriolisMatrix(m, d, qp, vp)).reshape(nv, nv)[np.ix_(P, P)],
        "G": np.array(pin.computeGeneralizedGravity(m, d, qp)).reshape(nv)[P],
        "tau": np.array(pin.rnea(m, d, qp, vp, ap)).reshape(nv)[P],
    }
    pin.computeJointJacobians(m, d, qp)
    pin.framesForwardKinematics(m, d, qp)
    Xinv = ref.X_root_base.inverse()
    R = ref.X_root_base.rotation.T
    for f in frames:
        fid = frame_id(ref, f)
        out[f"fk:{f}"] = (Xinv * d.oMf[fid]).homogeneous
        J = np.array(pin.getFrameJacobian(m, d, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)).reshape(6, nv)[:, P]
        out[f"jacobian:{f}"] = _rotate_rows(R, J)
    return out


def _crba(ref: Reference, d, qp) -> np.ndarray:
    """Pinocchio's M (crba fills the upper triangle), symmetrized, in our joint order."""
    nv = ref.model.nv
    M = np.array(pin.crba(ref.model, d, qp)).reshape(nv, nv)
    return (np.triu(M) + np.triu(M, 1).T)[np.ix_(ref.perm, ref.perm)]


def _rotate_rows(R: np.ndarray, J: np.ndarray) -> np.ndarray:
    """[linear; angular] rows of a 6×n Jacobian turned into the spec's base axes."""
    return np.vstack([R @ J[:3], R @ J[3:]])


def reference_extras(ref: Reference, q, qd, frames) -> dict:
    """Pinocchio's Jdot and classical bias Jdot qd of every frame, M, nle = C qd + G and the energies.

    Jdot and the bias are LOCAL_WORLD_ALIGNED, turned into the spec's base axes; the kinetic energy
    includes the armature's ½ Σ a qd², which Pinocchio omits.

    Parameters
    ----------
    ref : Reference
        The Pinocchio reference.
    q : numpy.ndarray
        Shape (n,): joint coordinates (rad or m), our order.
    qd : numpy.ndarray
        Shape (n,): joint velocities (rad/s or m/s).
    frames : iterable of str
        Frame names.

    Returns
    -------
    dict
        ``M``, ``nle``, ``kinetic``, ``potential`` (J) and, per frame, ``jacobian_dot:<frame>``,
        ``jacobian_dot_qd:<frame>`` and ``jacobian_scale:<frame>`` (max |J|).
    """
    m = ref.model
    d = m.createData()
    qp, vp = ref.q_pin(q), ref.v_pin(qd)
    P, R = ref.perm, ref.X_root_base.rotation.T
    nv = m.nv
    out = {
        "M": _crba(ref, d, qp),
        "nle": np.array(pin.nonLinearEffects(m, d, qp, vp)).reshape(nv)[P],
        "kinetic": pin.computeKineticEnergy(m, d, qp, vp) + 0.5 * np.sum(m.armature[P] * qd**2),
        "potential": pin.computePotentialEnergy(m, d, qp) - _potential_offset(ref),
    }
    pin.computeJointJacobiansTimeVariation(m, d, qp, vp)
    pin.forwardKinematics(m, d, qp, vp, np.zeros(m.nv))
    pin.updateFramePlacements(m, d)
    for f in frames:
        fid = frame_id(ref, f)
        dJ = np.array(pin.getFrameJacobianTimeVariation(m, d, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)).reshape(
            6, nv
        )[:, P]
        out[f"jacobian_dot:{f}"] = _rotate_rows(R, dJ)
        a = pin.getFrameClassicalAcceleration(m, d, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        out[f"jacobian_dot_qd:{f}"] = np.concatenate([R @ a.linear, R @ a.angular])
        out[f"jacobian_scale:{f}"] = np.max(
            np.abs(pin.getFrameJacobian(m, d, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)), initial=0.0
        )
    return out


def extra_pairs(pkg, ref: Reference, s: str, T, c, x, xd, p, frames) -> dict:
    """(ours, reference) for jacobian_dot, jacobian_dot_qd, forward dynamics and energies.

    In the coordinate set with suffix ``s``: Jdot_x = Jdot(q, T xd) T, and
    xdd = (Tᵀ M T)⁻¹ (tau_x − Tᵀ nle − friction_x) (Pinocchio's aba itself in joint space).

    Parameters
    ----------
    pkg : module
        The generated package.
    ref : Reference
        The Pinocchio reference.
    s : str
        Suffix of the coordinate set: "", "_reduced" or "_drive".
    T : numpy.ndarray
        Shape (n, m): q = T x + c.
    c : numpy.ndarray
        Shape (n,): the offset of the map (rad or m).
    x : numpy.ndarray
        Shape (m,): coordinates of the set.
    xd : numpy.ndarray
        Shape (m,): their velocities.
    p : numpy.ndarray
        Parameter vector of the package.
    frames : iterable of str
        Frame names.

    Returns
    -------
    dict
        Kernel name → ``(ours, reference)`` or, for the Jdot kernels, ``(ours, reference, scale)``
        (the scale of the terms, for a bias that is zero by structure).
    """
    r = reference_extras(ref, T @ x + c, T @ xd, frames)
    tau = np.random.default_rng(len(x)).normal(size=len(x))
    fr = getattr(pkg, f"friction{s}")(xd, p)
    if s == "":
        d = ref.model.createData()
        qp, vp = ref.q_pin(x), ref.v_pin(xd)
        fd = {
            k: np.array(pin.aba(ref.model, d, qp, vp, ref.v_pin(tau - f))).reshape(-1)[ref.perm]
            for k, f in (("", fr), ("_nofriction", 0 * fr))
        }
    else:
        Mx = T.T @ r["M"] @ T
        fd = {k: np.linalg.solve(Mx, tau - T.T @ r["nle"] - f) for k, f in (("", fr), ("_nofriction", 0 * fr))}
    pairs = {
        f"forward_dynamics{k}{s}": (getattr(pkg, f"forward_dynamics{k}{s}")(x, xd, tau, p), v) for k, v in fd.items()
    }
    pairs[f"kinetic_energy{s}"] = (getattr(pkg, f"kinetic_energy{s}")(x, xd, p), np.array([r["kinetic"]]))
    pairs[f"potential_energy{s}"] = (getattr(pkg, f"potential_energy{s}")(x, p), np.array([r["potential"]]))
    v = np.max(np.abs(T @ xd), initial=0.0)
    for f in frames:  # a bias that is zero by structure (a link on a prismatic joint) is summed from terms |J| v²
        scale = r[f"jacobian_scale:{f}"]
        pairs[f"jacobian_dot{s}:{f}"] = (
            getattr(pkg, f"jacobian_dot{s}")(x, xd, p, frame=f),
            r[f"jacobian_dot:{f}"] @ T,
            scale * v,
        )
        pairs[f"jacobian_dot_qd{s}:{f}"] = (
            getattr(pkg, f"jacobian_dot_qd{s}")(x, xd, p, frame=f),
            r[f"jacobian_dot_qd:{f}"],
            scale * v * v,
        )
    return pairs


def _viscous_matrix(pkg, s: str, T, xd, p) -> np.ndarray:
    """B = d friction_x / d xd of the package's own friction kernel (like the forward-dynamics reference).

    Central differences with a step that keeps the sign of every joint rate T xd (and of xd, the
    motor rates in drive space), so the Coulomb part cancels and the linear viscous part is exact.
    """
    fr = getattr(pkg, f"friction{s}")
    m = len(xd)
    floor = min(np.min(np.abs(T @ xd), initial=np.inf), np.min(np.abs(xd), initial=np.inf))
    t = 0.25 * floor / max(np.max(np.abs(T), initial=1.0), 1.0)
    E = np.eye(m) * t
    return np.column_stack([(fr(xd + E[j], p) - fr(xd - E[j], p)) / (2 * t) for j in range(m)])


def derivative_pairs(pkg, ref: Reference, s: str, T, c, x, xd, xdd, p) -> dict:
    """(ours, reference) for tau_derivatives, forward_dynamics_derivatives and the viscous model.

    Joint set: Pinocchio's computeRNEADerivatives (∂τ/∂q, ∂τ/∂v) and computeABADerivatives (∂q̈/∂q,
    ∂q̈/∂v, M⁻¹), in our joint order. Other sets through the chain rule: ∂τ_x/∂x = Tᵀ ∂τ/∂q T (and ẋ), and
    ∂ẍ/∂x = −M_x⁻¹ Tᵀ ∂τ/∂q T, ∂ẍ/∂ẋ = −M_x⁻¹ (Tᵀ ∂τ/∂v T + B), ∂ẍ/∂τ = M_x⁻¹ with ∂τ taken by
    computeRNEADerivatives at q̈ = T ẍ, ẍ the forward dynamics. Where the package has
    ``viscous_friction_matrix{s}`` (B), the smooth model ẍ = M_x⁻¹ (τ_x − Tᵀ nle − B ẋ) is checked too,
    ours composed as its docstring says (at τ − B ẋ, ∂ẍ/∂ẋ − M⁻¹ B), the reference with B from central
    differences of the package's ``friction{s}`` (entry ``viscous_friction_matrix{s}``). Entries are
    named ``tau_derivatives{s}:dtau_dq``, ``forward_dynamics_derivatives{s}+viscous:dqdd_dqd`` etc.

    Parameters
    ----------
    pkg : module
        The generated package.
    ref : Reference
        The Pinocchio reference.
    s : str
        Suffix of the coordinate set: "", "_reduced" or "_drive".
    T : numpy.ndarray
        Shape (n, m): q = T x + c.
    c : numpy.ndarray
        Shape (n,): the offset of the map (rad or m).
    x : numpy.ndarray
        Shape (m,): coordinates of the set.
    xd : numpy.ndarray
        Shape (m,): their velocities.
    xdd : numpy.ndarray
        Shape (m,): their accelerations.
    p : numpy.ndarray
        Parameter vector of the package.

    Returns
    -------
    dict
        Entry name → ``(ours, reference)``, or ``(ours, reference, scale)`` for ∂ẍ/∂x and ∂ẍ/∂ẋ
        (the scale of the terms M⁻¹ and ∂τ they are formed from).
    """
    m = ref.model
    d = m.createData()
    P = ref.perm
    nv = m.nv

    def rnea_d(q, v, a):
        out = pin.computeRNEADerivatives(m, d, ref.q_pin(q), ref.v_pin(v), ref.v_pin(a))
        return [T.T @ np.array(A).reshape(nv, nv)[np.ix_(P, P)] @ T for A in out[:2]]

    q = T @ x + c
    pairs = {}
    ours = getattr(pkg, f"tau_derivatives{s}")(x, xd, xdd, p)
    for k, o, r in zip(("dtau_dq", "dtau_dqd"), ours, rnea_d(q, T @ xd, T @ xdd)):
        pairs[f"tau_derivatives{s}:{k}"] = (o, r)
    tau = np.random.default_rng(len(x) + 1).normal(size=len(x))
    Mx = T.T @ _crba(ref, d, ref.q_pin(q)) @ T
    nle = np.array(pin.nonLinearEffects(m, d, ref.q_pin(q), ref.v_pin(T @ xd))).reshape(nv)[P]
    names = ("dqdd_dq", "dqdd_dqd", "dqdd_dtau")
    fn = getattr(pkg, f"forward_dynamics_derivatives{s}")
    for v in ("", "+viscous"):
        if v and not hasattr(pkg, f"viscous_friction_matrix{s}"):
            continue
        if v:  # the smooth viscous model through the identity of its docstring, against the package's friction
            B_pkg = getattr(pkg, f"viscous_friction_matrix{s}")(p)
            B = _viscous_matrix(pkg, s, T, xd, p)
            pairs[f"viscous_friction_matrix{s}"] = (B_pkg, B)
            dq_, dv_, mi_ = fn(x, xd, tau - B_pkg @ xd, p)
            ours = (dq_, dv_ - mi_ @ B_pkg, mi_)
        else:
            B = np.zeros((len(x), len(x)))
            ours = fn(x, xd, tau, p)
        if s == "" and not v:
            out = pin.computeABADerivatives(m, d, ref.q_pin(x), ref.v_pin(xd), ref.v_pin(tau))
            Minv = np.array(out[2]).reshape(nv, nv)
            Minv = np.triu(Minv) + np.triu(Minv, 1).T
            refs = [np.array(A).reshape(nv, nv) for A in out[:2]] + [Minv]
            refs = [A[np.ix_(P, P)] for A in refs]
        else:
            acc = np.linalg.solve(Mx, tau - T.T @ nle - B @ xd)
            dq, dv = rnea_d(q, T @ xd, T @ acc)
            Mi = np.linalg.inv(Mx)
            refs = [-Mi @ dq, -Mi @ (dv + B), Mi]
        # ∂ẍ/∂x and ∂ẍ/∂ẋ are M⁻¹ times τ-derivative terms D (refs = −M⁻¹ D). D is summed from terms
        # of size |M| |ẋ| (∂/∂ẋ) and |M| (|ẍ| + |ẋ|²) + |∂τ/∂x| (∂/∂x), and entries that cancel (zero by
        # structure, e.g. ∂ẍ/∂ẋ of one joint) are exact only to that: compared on max|M⁻¹| times it
        acc = np.linalg.solve(Mx, tau - T.T @ nle - B @ xd)
        m_inv, m_max = float(np.max(np.abs(refs[2]))), float(np.max(np.abs(Mx)))
        v_max, a_max = float(np.max(np.abs(xd), initial=0.0)), float(np.max(np.abs(acc), initial=0.0))
        terms = {"dqdd_dq": m_max * (a_max + v_max**2), "dqdd_dqd": m_max * v_max + float(np.max(np.abs(B)))}
        for k, o, r in zip(names, ours, refs):
            scale = [m_inv * max(terms[k], float(np.max(np.abs(Mx @ r))))] if k in terms else []
            pairs[f"forward_dynamics_derivatives{s}{v}:{k}"] = (o, r, *scale)
    return pairs


def _potential_offset(ref: Reference) -> float:
    """Pinocchio's potential is taken in the URDF root frame; ours in the spec's base frame.
    With the base at (R, t) in the root, P_pin = P_ours − Σ m g_rootᵀ t over the moving bodies."""
    t = ref.X_root_base.translation
    if not np.any(t):
        return 0.0
    mass = sum(ref.model.inertias[i].mass for i in range(1, ref.model.njoints))
    return float(-mass * ref.model.gravity.linear @ t)


def verify_package(pkg, spec: RobotSpec, n_states: int = 8, seed: int = 0, params: dict | None = None) -> dict:
    """Return {kernel: relative error} for every kernel of ``pkg`` against Pinocchio.

    Parameters
    ----------
    pkg : module
        The generated package (NumPy or C backend).
    spec : RobotSpec
        The spec it was generated from.
    n_states : int, optional
        Number of random states per coordinate set.
    seed : int, optional
        Seed of the random states.
    params : dict or None, optional
        Parameter values overriding the spec's defaults.

    Returns
    -------
    dict
        Kernel name (``<kernel><suffix>`` or ``<kernel><suffix>:<frame>``) → relative error, plus
        ``REDUCTION_MAP`` and (with actuation) ``ACTUATION``.
    """
    rng = np.random.default_rng(seed)
    env = dict(spec.parameters)
    env.update(params or {})
    p = np.array([env[k] for k in spec.parameters])
    ref = reference_model(spec, env)
    frames = list(pkg.FRAMES)
    coords = [("", np.eye(pkg.NQ), np.zeros(pkg.NQ))]
    T, c = ref.T, ref.c
    checks = {
        "REDUCTION_MAP": _map_error(
            (getattr(pkg, "REDUCTION_MAP", np.eye(pkg.NQ)), getattr(pkg, "REDUCTION_OFFSET", np.zeros(pkg.NQ))), (T, c)
        )
    }
    if tuple(getattr(pkg, "REDUCED_NAMES", pkg.JOINT_NAMES)) != ref.independent:
        checks["REDUCTION_MAP"] = np.inf
    if hasattr(pkg, "NQ_REDUCED") and checks["REDUCTION_MAP"] < np.inf:
        coords.append(("_reduced", T, c))
    if ref.A is not None or hasattr(pkg, "NQ_DRIVE"):
        A_pkg = getattr(pkg, "ACTUATION", None)
        checks["ACTUATION"] = _map_error((A_pkg,), (ref.A,)) if A_pkg is not None and ref.A is not None else np.inf
        if checks["ACTUATION"] < np.inf and checks["REDUCTION_MAP"] < np.inf:
            coords.append(("_drive", T @ np.linalg.inv(ref.A), c))
    errs: dict[str, list] = {}
    for _ in range(n_states):
        for s, T, c in coords:
            n = T.shape[1]
            x, xd, xdd = rng.uniform(-np.pi, np.pi, n), rng.normal(size=n) * 2, rng.normal(size=n) * 3
            r = reference_terms(ref, T @ x + c, T @ xd, T @ xdd, frames)
            pairs = {
                f"M{s}": (getattr(pkg, f"M{s}")(x, p), T.T @ r["M"] @ T),
                f"C{s}": (getattr(pkg, f"C{s}")(x, xd, p), T.T @ r["C"] @ T),
                f"G{s}": (getattr(pkg, f"G{s}")(x, p), T.T @ r["G"]),
                f"tau{s}": (getattr(pkg, f"tau{s}")(x, xd, xdd, p), T.T @ r["tau"]),
            }
            for f in frames:
                pairs[f"fk{s}:{f}"] = (getattr(pkg, f"fk{s}")(x, p, frame=f), r[f"fk:{f}"])
                pairs[f"jacobian{s}:{f}"] = (getattr(pkg, f"jacobian{s}")(x, p, frame=f), r[f"jacobian:{f}"] @ T)
            if hasattr(pkg, f"forward_dynamics{s}"):
                pairs.update(extra_pairs(pkg, ref, s, T, c, x, xd, p, frames))
            if hasattr(pkg, f"tau_derivatives{s}"):
                pairs.update(derivative_pairs(pkg, ref, s, T, c, x, xd, xdd, p))
            for k, (ours, theirs, *scale) in pairs.items():  # an optional third entry: the scale of the terms
                errs.setdefault(k, []).append(
                    (np.max(np.abs(ours - theirs), initial=0.0), max([np.max(np.abs(theirs), initial=0.0)] + scale))
                )
    out = {k: max(e for e, _ in v) / max(max(s for _, s in v), SCALE_FLOOR) for k, v in errs.items()}
    return {**out, **checks}


def _map_error(ours: tuple, theirs: tuple) -> float:
    """Σ max |ours_i − theirs_i| over matching arrays; inf when a shape differs."""
    total = 0.0
    for a, b in zip(ours, theirs):
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        if a.shape != b.shape:
            return np.inf
        total += float(np.max(np.abs(a - b), initial=0.0))
    return total


def failures(errors: dict, tol: float = TOLERANCE) -> dict:
    """The entries of ``errors`` above ``tol`` (NaN included).

    Parameters
    ----------
    errors : dict
        Kernel name → relative error, as :func:`verify_package` returns.
    tol : float, optional
        Tolerance.

    Returns
    -------
    dict
        The failing entries.
    """
    return {k: e for k, e in errors.items() if not e <= tol}


def error_table(errors: dict, tol: float = TOLERANCE) -> str:
    """``errors`` as a Markdown table: kernel, relative error and whether it is within ``tol``.

    Parameters
    ----------
    errors : dict
        Kernel name → relative error, as :func:`verify_package` returns.
    tol : float, optional
        Tolerance.

    Returns
    -------
    str
        The table, one row per kernel, sorted by name.
    """
    rows = ["| kernel | relative error | ok |", "|---|---|---|"]
    for k in sorted(errors):
        rows.append(f"| {k} | {errors[k]:.2e} | {'yes' if errors[k] <= tol else 'NO'} |")
    return "\n".join(rows)
