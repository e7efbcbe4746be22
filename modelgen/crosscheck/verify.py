"""Compare a generated package with Pinocchio at random states (the build gate).

For each kernel the error is max|ours − ref| / max|ref| over all sampled states (a relative
error on the kernel's own scale). Reduced and drive-space kernels are checked through the chain
rule against the full reference: M_x = Tᵀ M(Tx + c) T, C_x = Tᵀ C(q, T ẋ) T, G_x = Tᵀ G,
τ_x = Tᵀ τ, J_x = J T.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from modelgen.crosscheck.pinocchio_model import Reference, frame_id, reference_model
from modelgen.spec.types import RobotSpec

TOLERANCE = 1e-9


def reference_terms(ref: Reference, q, qd, qdd, frames) -> dict:
    """Full-coordinate M, C, G, tau, fk and jacobian of every frame from Pinocchio."""
    m = ref.model
    d = m.createData()
    qp, vp, ap = ref.q_pin(q), ref.v_pin(qd), ref.v_pin(qdd)
    P = ref.perm
    M = pin.crba(m, d, qp).copy()
    M = np.triu(M) + np.triu(M, 1).T
    out = {"M": M[np.ix_(P, P)],
           "C": pin.computeCoriolisMatrix(m, d, qp, vp)[np.ix_(P, P)].copy(),
           "G": pin.computeGeneralizedGravity(m, d, qp)[P].copy(),
           "tau": pin.rnea(m, d, qp, vp, ap)[P].copy()}
    pin.computeJointJacobians(m, d, qp)
    pin.framesForwardKinematics(m, d, qp)
    Xinv = ref.X_root_base.inverse()
    R = ref.X_root_base.rotation.T
    for f in frames:
        fid = frame_id(ref, f)
        out[f"fk:{f}"] = (Xinv * d.oMf[fid]).homogeneous
        J = pin.getFrameJacobian(m, d, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:, P]
        out[f"jacobian:{f}"] = np.vstack([R @ J[:3], R @ J[3:]])
    return out


def verify_package(pkg, spec: RobotSpec, n_states: int = 8, seed: int = 0, params: dict | None = None) -> dict:
    """Return {kernel: relative error} for every kernel of ``pkg`` against Pinocchio."""
    rng = np.random.default_rng(seed)
    env = dict(spec.parameters)
    env.update(params or {})
    p = np.array([env[k] for k in spec.parameters])
    ref = reference_model(spec, env)
    frames = list(pkg.FRAMES)
    coords = [("", np.eye(pkg.NQ), np.zeros(pkg.NQ))]
    if hasattr(pkg, "NQ_REDUCED"):
        coords.append(("_reduced", pkg.REDUCTION_MAP, pkg.REDUCTION_OFFSET))
    if hasattr(pkg, "NQ_DRIVE"):
        T = getattr(pkg, "REDUCTION_MAP", np.eye(pkg.NQ))
        c = getattr(pkg, "REDUCTION_OFFSET", np.zeros(pkg.NQ))
        coords.append(("_drive", T @ np.linalg.inv(pkg.ACTUATION), c))
    errs: dict[str, list] = {}
    for _ in range(n_states):
        for s, T, c in coords:
            n = T.shape[1]
            x, xd, xdd = rng.uniform(-np.pi, np.pi, n), rng.normal(size=n) * 2, rng.normal(size=n) * 3
            r = reference_terms(ref, T @ x + c, T @ xd, T @ xdd, frames)
            pairs = {f"M{s}": (getattr(pkg, f"M{s}")(x, p), T.T @ r["M"] @ T),
                     f"C{s}": (getattr(pkg, f"C{s}")(x, xd, p), T.T @ r["C"] @ T),
                     f"G{s}": (getattr(pkg, f"G{s}")(x, p), T.T @ r["G"]),
                     f"tau{s}": (getattr(pkg, f"tau{s}")(x, xd, xdd, p), T.T @ r["tau"])}
            for f in frames:
                pairs[f"fk{s}:{f}"] = (getattr(pkg, f"fk{s}")(x, p, frame=f), r[f"fk:{f}"])
                pairs[f"jacobian{s}:{f}"] = (getattr(pkg, f"jacobian{s}")(x, p, frame=f), r[f"jacobian:{f}"] @ T)
            for k, (ours, theirs) in pairs.items():
                errs.setdefault(k, []).append((np.max(np.abs(ours - theirs), initial=0.0),
                                               np.max(np.abs(theirs), initial=0.0)))
    return {k: max(e for e, _ in v) / max(max(s for _, s in v), 1e-300) if max(s for _, s in v) > 0
            else max(e for e, _ in v) for k, v in errs.items()}


def failures(errors: dict, tol: float = TOLERANCE) -> dict:
    return {k: e for k, e in errors.items() if not e <= tol}


def error_table(errors: dict, tol: float = TOLERANCE) -> str:
    rows = ["| kernel | relative error | ok |", "|---|---|---|"]
    for k in sorted(errors):
        rows.append(f"| {k} | {errors[k]:.2e} | {'yes' if errors[k] <= tol else 'NO'} |")
    return "\n".join(rows)
