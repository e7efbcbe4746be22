"""Jacobian derivatives, forward dynamics, energies and the elastic two-mass model, against
Pinocchio (computeJointJacobiansTimeVariation, getFrameClassicalAcceleration, aba,
computeKineticEnergy, computePotentialEnergy), finite differences and the power balance along an
RK4-simulated trajectory."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from chains import random_chain_spec
from conftest import ROOT, build_and_import
from hypothesis import HealthCheck, given, settings

from modelgen.crosscheck.pinocchio_model import frame_id, reference_model
from modelgen.spec.load import load_spec

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
SHIPPED = ("seed000_finger", "seed001_elastic_finger", "seed003_planar_arm", "panda")


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    """{name: (package, spec)} of shipped specs built (without the gate) into a temporary folder."""
    out = tmp_path_factory.mktemp("gen")
    return {
        n: (build_and_import(ROOT / "specs" / f"{n}.yaml", out), load_spec(ROOT / "specs" / f"{n}.yaml"))
        for n in SHIPPED
    }


def coordinate_maps(pkg):
    """[(suffix, T, c)]: q = T x + c for every coordinate set of ``pkg``."""
    out = [("", np.eye(pkg.NQ), np.zeros(pkg.NQ))]
    T = getattr(pkg, "REDUCTION_MAP", np.eye(pkg.NQ))
    c = getattr(pkg, "REDUCTION_OFFSET", np.zeros(pkg.NQ))
    if hasattr(pkg, "NQ_REDUCED"):
        out.append(("_reduced", T, c))
    if hasattr(pkg, "NQ_DRIVE"):
        out.append(("_drive", T @ np.linalg.inv(pkg.ACTUATION), c))
    return out


def pin_terms(ref, q, qd, frame):
    """Pinocchio's Jdot (6×nq) and classical [p̈; ω̇] at q̈ = 0 of ``frame``, in the spec's base axes."""
    m, d = ref.model, ref.model.createData()
    qp, vp, P, R = ref.q_pin(q), ref.v_pin(qd), ref.perm, ref.X_root_base.rotation.T
    pin.computeJointJacobiansTimeVariation(m, d, qp, vp)
    pin.updateFramePlacements(m, d)
    dJ = np.reshape(pin.getFrameJacobianTimeVariation(m, d, frame_id(ref, frame), LWA), (6, -1))[:, P]
    pin.forwardKinematics(m, d, qp, vp, np.zeros(m.nv))
    a = pin.getFrameClassicalAcceleration(m, d, frame_id(ref, frame), LWA)
    return np.vstack([R @ dJ[:3], R @ dJ[3:]]), np.concatenate([R @ a.linear, R @ a.angular])


def rel(a, b):
    return np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-3)  # floor: references that are round-off


def check_against_pinocchio(pkg, spec, rng, n_states=3):
    ref = reference_model(spec)
    m, d = ref.model, ref.model.createData()
    for s, T, c in coordinate_maps(pkg):
        for _ in range(n_states):
            x, xd = rng.uniform(-np.pi, np.pi, T.shape[1]), rng.normal(size=T.shape[1]) * 2
            q, qd = T @ x + c, T @ xd
            for f in pkg.FRAMES:
                dJ, acc = pin_terms(ref, q, qd, f)
                assert rel(getattr(pkg, f"jacobian_dot{s}")(x, xd, frame=f), dJ @ T) < 1e-9, (s, f)
                assert rel(getattr(pkg, f"jacobian_dot_qd{s}")(x, xd, frame=f), acc) < 1e-9, (s, f)
            qp, vp = ref.q_pin(q), ref.v_pin(qd)
            arm = 0.5 * np.sum(m.armature[ref.perm] * qd**2)
            assert rel(getattr(pkg, f"kinetic_energy{s}")(x, xd), pin.computeKineticEnergy(m, d, qp, vp) + arm) < 1e-9
            assert rel(getattr(pkg, f"potential_energy{s}")(x), pin.computePotentialEnergy(m, d, qp)) < 1e-9
            tau_q = rng.normal(size=pkg.NQ)  # a joint torque, mapped to the set's forces, so that aba applies
            if s == "":
                fr = pkg.friction(xd)
                ref_fd = pin.aba(m, d, qp, vp, ref.v_pin(tau_q - fr))[ref.perm]
                assert rel(pkg.forward_dynamics(x, xd, tau_q), ref_fd) < 1e-9
                ref_fd0 = pin.aba(m, d, qp, vp, ref.v_pin(tau_q))[ref.perm]
                assert rel(pkg.forward_dynamics_nofriction(x, xd, tau_q), ref_fd0) < 1e-9


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_kernels_match_pinocchio(models, name):
    pkg, spec = models[name]
    check_against_pinocchio(pkg, spec, np.random.default_rng(3))


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(random_chain_spec(max_joints=6))
def test_random_chain_kernels_match_pinocchio(build_spec, chain):
    pkg, path = build_spec(chain[0])
    check_against_pinocchio(pkg, load_spec(path), np.random.default_rng(5), n_states=2)


@pytest.mark.parametrize("name", SHIPPED)
def test_jacobian_dot_against_finite_differences(models, name):
    """Along the straight line q(t) = q + t q̇ (q̈ = 0): J̇ = dJ/dt, p̈ = q̇ᵀ ∂²p q̇, ω̇ = d(J_ω q̇)/dt."""
    pkg, _ = models[name]
    rng = np.random.default_rng(7)
    for s, T, _c in coordinate_maps(pkg):
        x, xd = rng.uniform(-2, 2, T.shape[1]), rng.normal(size=T.shape[1])
        h = 1e-4
        for f in pkg.FRAMES:
            J = getattr(pkg, f"jacobian{s}")
            fk = getattr(pkg, f"fk{s}")
            fd_J = (J(x + h * xd, frame=f) - J(x - h * xd, frame=f)) / (2 * h)
            Jd = getattr(pkg, f"jacobian_dot{s}")(x, xd, frame=f)
            assert np.allclose(Jd, fd_J, atol=1e-6 * max(1.0, np.abs(Jd).max())), (s, f)
            p_dd = (fk(x + h * xd, frame=f)[:3, 3] - 2 * fk(x, frame=f)[:3, 3] + fk(x - h * xd, frame=f)[:3, 3]) / h**2
            bias = getattr(pkg, f"jacobian_dot_qd{s}")(x, xd, frame=f)
            assert np.allclose(bias[:3], p_dd, atol=1e-4 * max(1.0, np.abs(bias).max())), (s, f)
            assert np.allclose(bias[3:], fd_J[3:] @ xd, atol=1e-6 * max(1.0, np.abs(bias).max())), (s, f)


@pytest.mark.parametrize("name", SHIPPED)
def test_forward_dynamics_inverts_tau(models, name):
    """tau(q, q̇, forward_dynamics(q, q̇, τ)) + friction(q̇) = τ, and without friction tau(...) = τ."""
    pkg, _ = models[name]
    rng = np.random.default_rng(11)
    for s, T, _c in coordinate_maps(pkg):
        n = T.shape[1]
        x, xd, tau = rng.uniform(-3, 3, n), rng.normal(size=n), rng.normal(size=n)
        inv = getattr(pkg, f"tau{s}")
        qdd = getattr(pkg, f"forward_dynamics{s}")(x, xd, tau)
        assert rel(inv(x, xd, qdd) + getattr(pkg, f"friction{s}")(xd), tau) < 1e-9, s
        assert rel(inv(x, xd, getattr(pkg, f"forward_dynamics_nofriction{s}")(x, xd, tau)), tau) < 1e-9, s
        # batches broadcast like every other kernel
        X, XD, TAU = (np.stack([v, v]) for v in (x, xd, tau))
        assert np.allclose(getattr(pkg, f"forward_dynamics{s}")(X, XD, TAU)[1], qdd)


def rk4(f, y, dt, steps):
    for _ in range(steps):
        k1 = f(y)
        k2 = f(y + dt / 2 * k1)
        k3 = f(y + dt / 2 * k2)
        k4 = f(y + dt * k3)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return y


@pytest.mark.parametrize("friction", [False, True])
@pytest.mark.parametrize(
    "name,suffix",
    [("seed003_planar_arm", ""), ("seed000_finger", "_drive"), ("seed001_elastic_finger", ""), ("panda", "")],
)
def test_power_balance_along_trajectory(models, name, suffix, friction):
    """E = T + P changes by the work of τ − friction: ΔE = ∫ q̇ᵀ (τ − friction) dt (RK4, the work as
    an extra state), to 1e-7 of the work. The horizon is short enough that no rate changes sign (RK4
    is only first order across the Coulomb step); the test checks that it did not."""
    pkg, _ = models[name]
    n = getattr(pkg, f"NQ{suffix.upper()}")
    fd = getattr(pkg, f"forward_dynamics{suffix}" if friction else f"forward_dynamics_nofriction{suffix}")
    fr = getattr(pkg, f"friction{suffix}") if friction else (lambda xd: 0 * xd)
    energy = lambda x, xd: getattr(pkg, f"kinetic_energy{suffix}")(x, xd) + getattr(pkg, f"potential_energy{suffix}")(x)
    tau = np.linspace(-0.5, 0.7, n) * (np.abs(pkg.G(np.full(pkg.NQ, 0.3))).max() + 1e-3)
    signs = set()

    def rhs(y):
        x, xd = y[:n], y[n : 2 * n]
        signs.add(tuple(np.sign(xd)))
        return np.concatenate([xd, fd(x, xd, tau), [xd @ (tau - fr(xd))]])

    y0 = np.concatenate([np.linspace(0.2, -0.4, n), 3.0 * (-1.0) ** np.arange(n), [0.0]])
    # horizon: a tenth of the time the fastest-decelerating rate needs to reach zero
    horizon = min(0.05, 0.1 * 3.0 / np.abs(fd(y0[:n], y0[n : 2 * n], tau)).max())
    y1 = rk4(rhs, y0, horizon / 200, 200)
    dE = energy(y1[:n], y1[n : 2 * n]) - energy(y0[:n], y0[n : 2 * n])
    assert len(signs) == 1 or not friction
    assert abs(dE - y1[-1]) < 1e-7 * abs(y1[-1]), (dE, y1[-1])


def test_elastic_state_derivative_matches_pinocchio(models):
    """Link side ẍ = aba(q, q̇, Aᵀ K (θ − A q) − friction); motor side
    θ̈ = (τ_m − B_m θ̇ − friction_m − K (θ − A q)) / J_m, with K, J_m, B_m from elastic_params;
    the frictionless variant with an external link torque: aba(q, q̇, Aᵀ K (θ − A q) + τ_link)."""
    pkg, spec = models["seed001_elastic_finger"]
    ref = reference_model(spec)
    m, d = ref.model, ref.model.createData()
    n, A = pkg.NQ, pkg.ACTUATION
    K, Jm, Bm = pkg.elastic_params().T
    mf = pkg.motor_friction_params()
    rng = np.random.default_rng(2)
    for _ in range(3):
        q, th, qd, thd, tau_m = (rng.normal(size=n) for _ in range(5))
        out = pkg.elastic_state_derivative(np.concatenate([q, th, qd, thd]), tau_m)
        spring = K * (th - A @ q)
        qdd = pin.aba(m, d, ref.q_pin(q), ref.v_pin(qd), ref.v_pin(A.T @ spring - pkg.friction(qd)))[ref.perm]
        thdd = (tau_m - Bm * thd - (mf[:, 0] * thd + mf[:, 1] * np.sign(thd)) - spring) / Jm
        assert np.allclose(out[: 2 * n], np.concatenate([qd, thd]))
        assert rel(out[2 * n : 3 * n], qdd) < 1e-9 and rel(out[3 * n :], thdd) < 1e-9
        # without model friction, an external link torque enters like a joint torque
        tau_l = rng.normal(size=n)
        out = pkg.elastic_state_derivative_nofriction(np.concatenate([q, th, qd, thd]), tau_m, tau_l)
        qdd = pin.aba(m, d, ref.q_pin(q), ref.v_pin(qd), ref.v_pin(A.T @ spring + tau_l))[ref.perm]
        assert rel(out[2 * n : 3 * n], qdd) < 1e-9 and rel(out[3 * n :], (tau_m - Bm * thd - spring) / Jm) < 1e-9


def test_elastic_energy_is_conserved_without_input(models):
    """The spring sign is passive: with τ_m = 0 and no friction, E = T + P + ½ Σ K (θ − A q)² +
    ½ Σ J_m θ̇² only decreases by the motor damping, dE/dt = −Σ B_m θ̇² (checked with B_m in the work)."""
    pkg, _ = models["seed001_elastic_finger"]
    n, A = pkg.NQ, pkg.ACTUATION
    K, Jm, Bm = pkg.elastic_params().T

    def energy(s):
        q, th, qd, thd = np.split(s, 4)
        e = th - A @ q
        return (pkg.kinetic_energy(q, qd) + pkg.potential_energy(q)) + 0.5 * (K @ e**2 + Jm @ thd**2)

    def rhs(y):
        s = y[:-1]
        return np.concatenate(
            [pkg.elastic_state_derivative_nofriction(s, np.zeros(n), np.zeros(n)), [-(Bm @ s[3 * n :] ** 2)]]
        )

    y0 = np.concatenate([[0.3, -0.2, 0.5], [0.35, -0.1, 0.4], np.zeros(n), np.zeros(n), [0.0]])
    y1 = rk4(rhs, y0, 2e-5, 2000)
    dE = energy(y1[:-1]) - energy(y0[:-1])
    assert abs(y1[-1]) > 1e-6 and abs(dE - y1[-1]) < 1e-6 * abs(energy(y0[:-1]))


def test_unknown_frame_lists_known_frames(models):
    pkg, _ = models["seed000_finger"]
    q, x = np.zeros(pkg.NQ), np.zeros(pkg.NQ_REDUCED)
    for fn, args in (
        (pkg.fk, (q,)),
        (pkg.jacobian, (q,)),
        (pkg.jacobian_dot, (q, q)),
        (pkg.jacobian_dot_qd_reduced, (x, x)),
    ):
        with pytest.raises(ValueError, match=r"unknown frame 'nope'.*known frames: base, distal_link"):
            fn(*args, frame="nope")
