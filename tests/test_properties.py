"""Model properties on random chains (hypothesis): agreement with Pinocchio, M SPD,
Ṁ − 2C skew-symmetric (Ṁ by the chain rule through Pinocchio's analytic RNEA derivatives),
and the Jacobian against finite differences of fk."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from chains import random_chain_spec
from hypothesis import HealthCheck, given, settings

from modelgen.crosscheck.pinocchio_model import reference_model
from modelgen.crosscheck.verify import failures, verify_package
from modelgen.spec.load import load_spec

SETTINGS = settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


@SETTINGS
@given(random_chain_spec())
def test_random_chain_matches_pinocchio(build_spec, chain):
    text, _ = chain
    pkg, path = build_spec(text)
    errors = verify_package(pkg, load_spec(path), n_states=4, seed=1)
    assert errors and not failures(errors), failures(errors)


def _mdot_chain_rule(spec, q, qd):
    """Ṁ = Σ_k ∂M/∂q_k q̇_k from Pinocchio's analytic derivatives: column k of M is
    τ(q, 0, e_k) − G(q), so ∂M[:, k]/∂q = ∂τ/∂q(q, 0, e_k) − ∂G/∂q."""
    ref = reference_model(spec)
    m, d = ref.model, ref.model.createData()
    n = len(q)
    qp = ref.q_pin(q)
    nv = m.nv
    dG = np.array(pin.computeGeneralizedGravityDerivatives(m, d, qp)).reshape(nv, nv)
    P = ref.perm
    out = np.zeros((n, n))
    for k in range(n):
        e = np.zeros(n)
        e[k] = 1.0
        dtau_dq, _, _ = pin.computeRNEADerivatives(m, d, qp, np.zeros(m.nv), ref.v_pin(e))
        out[:, k] = ((np.array(dtau_dq).reshape(nv, nv) - dG)[np.ix_(P, P)]) @ qd
    return out


@SETTINGS
@given(random_chain_spec())
def test_mass_matrix_spd_and_skew_property(build_spec, chain):
    text, n = chain
    pkg, path = build_spec(text)
    spec = load_spec(path)
    rng = np.random.default_rng(n)
    for _ in range(3):
        q, qd = rng.uniform(-3, 3, n), rng.normal(size=n)
        M = pkg.M(q)
        assert np.allclose(M, M.T, rtol=0, atol=1e-14 * np.abs(M).max())
        assert np.linalg.eigvalsh(M).min() > 0
        N = _mdot_chain_rule(spec, q, qd) - 2 * pkg.C(q, qd)
        assert np.abs(N + N.T).max() <= 1e-9 * max(1.0, np.abs(N).max())


@SETTINGS
@given(random_chain_spec())
def test_jacobian_matches_finite_differences_of_fk(build_spec, chain):
    text, n = chain
    pkg, _ = build_spec(text)
    rng = np.random.default_rng(n + 100)
    q = rng.uniform(-3, 3, n)
    J = pkg.jacobian(q)
    h = 1e-6
    for k in range(n):
        e = np.zeros(n)
        e[k] = h
        Xp, Xm = pkg.fk(q + e), pkg.fk(q - e)
        lin = (Xp[:3, 3] - Xm[:3, 3]) / (2 * h)
        W = (Xp[:3, :3] - Xm[:3, :3]) / (2 * h) @ pkg.fk(q)[:3, :3].T  # Ṙ Rᵀ = [ω]×
        ang = np.array([W[2, 1], W[0, 2], W[1, 0]])
        assert np.allclose(J[:3, k], lin, atol=1e-7)
        assert np.allclose(J[3:, k], ang, atol=1e-7)
