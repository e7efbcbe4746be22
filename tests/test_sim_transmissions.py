"""Simulator physics of transmissions and contact: elastic joints, tendon backlash, stiff contact."""

import numpy as np
import pytest
from conftest import params

from generated import seed001_elastic_finger as ef
from generated import seed004_tendon_finger as tf
from runtime.sim.contact import Contact
from runtime.sim.plants import RigidPlant
from runtime.sim.simulator import Simulator
from runtime.sim.tendon import TendonPlant
from runtime.sim.transmissions import ElasticPlant


def _p_no_damping():
    return params(ef, Bm=0.0)


def test_elastic_clamped_link_sensor_reads_spring_torque():
    """Link clamped, motor damped, constant motor torque: sensor = K(θ − A q) → u."""
    u = np.array([0.05, -0.03, 0.04])
    plant = ElasticPlant(ef, friction=None, clamp_link=True, q0=[0.1, 0.2, -0.1])
    log = Simulator(plant, dt=2e-4, control_period=1e-3, u0=u).run(2.0)  # decay B/2J = 5 /s
    K = ef.elastic_params()[:, 0]
    n = ef.NQ
    expected = K * (log.x[:, n:] - log.x[:, :n] @ ef.ACTUATION.T)
    np.testing.assert_allclose(log.signals["y.tau_sensor"], expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(log.signals["y.tau_sensor"][-1], u, rtol=1e-3)
    np.testing.assert_allclose(log.signals["y.tau_joint"][-1], ef.ACTUATION.T @ u, rtol=1e-3)
    assert np.all(log.x[:, :n] == log.x[0, :n])


def _frequency(t, y):
    """Mean frequency [rad/s] from the upward zero crossings of y (linear interpolation)."""
    s = np.where((y[:-1] < 0) & (y[1:] >= 0))[0]
    tc = t[s] - y[s] * (t[s + 1] - t[s]) / (y[s + 1] - y[s])
    return 2 * np.pi * (len(tc) - 1) / (tc[-1] - tc[0])


def test_elastic_clamped_rings_at_sqrt_k_over_jm():
    plant = ElasticPlant(ef, p=_p_no_damping(), friction=None, clamp_link=True, theta0=[1e-3, 0, 0])
    log = Simulator(plant, dt=1e-4, control_period=1e-4).run(0.3)
    K, Jm = ef.elastic_params()[0, :2]
    w = _frequency(log.t, log.x[:, ef.NQ])
    assert abs(w / np.sqrt(K / Jm) - 1) < 0.01


def test_elastic_two_mass_rings_at_linearized_frequency():
    """Free link, no gravity or damping: a small motion started on one mode of the linearized
    two-mass system (M(0), J_m, K, ACTUATION) rings at that mode's frequency."""
    n, A = ef.NQ, ef.ACTUATION
    K, Jm = np.diag(ef.elastic_params()[:, 0]), np.diag(ef.elastic_params()[:, 1])
    Mass = np.block([[ef.M(np.zeros(n)), np.zeros((n, n))], [np.zeros((n, n)), Jm]])
    Stiff = np.block([[A.T @ K @ A, -A.T @ K], [-K @ A, K]])
    w2, V = np.linalg.eig(np.linalg.solve(Mass, Stiff))
    i = int(np.argmax(w2.real))
    mode = 1e-4 * V[:, i].real / np.max(np.abs(V[:, i].real))
    plant = ElasticPlant(ef, p=_p_no_damping(), friction=None, gravity=False, q0=mode[:n], theta0=mode[n:])
    log = Simulator(plant, dt=2e-5, control_period=2e-5).run(0.1)
    j = int(np.argmax(np.abs(mode)))
    w = _frequency(log.t, log.x[:, j])  # positions [q, θ]
    assert abs(w / np.sqrt(w2[i].real) - 1) < 0.01


def test_tendon_backlash_no_torque_while_reversing():
    """Link clamped; the actuator is pushed until the tendon is taut, then reversed: over the
    dead band (width b) the joint sees no torque at all."""
    p = params(tf, g=0.0)
    b = tf.tendon_params(p)[0, 1]
    plant = TendonPlant(tf, p=p, friction=None, clamp_link=True)

    class Sweep:
        output = "actuator_torque"

        def reset(self):
            pass

        def update(self, t, y, ref):
            return np.array([0.01 * np.cos(2 * np.pi * t), 0.0, 0.0])

    log = Simulator(plant, Sweep(), dt=1e-4, control_period=1e-3).run(1.0)
    delta = log.x[:, 3] - log.x[:, 0]
    tt = log.signals["tau_tendon"][:, 0]
    inside = np.abs(delta) < b / 2
    assert inside.any() and np.all(tt[inside] == 0.0)
    assert np.all(tt[delta > b / 2] > 0) and np.all(tt[delta < -b / 2] < 0)
    assert delta.max() > b / 2 and delta.min() < -b / 2  # it really reversed through the band
    first_neg = int(np.argmax(tt < 0))  # the first reversal: taut forward → taut backward
    last_pos = int(np.flatnonzero(tt[:first_neg] > 0)[-1])
    run = slice(last_pos + 1, first_neg)
    assert np.all(tt[run] == 0.0)
    travel = delta[first_neg] - delta[last_pos]  # actuator travel with no joint torque
    assert abs(-travel - b) < 0.1 * b


@pytest.mark.parametrize("integrator, dt", [("semi_implicit", 1e-4)])
def test_stiff_contact_settles(integrator, dt):
    """Tip pushed into a 27 kN/m surface with a constant force: settles at F = Jᵀ⁺-consistent
    static force, no blow-up."""
    p = params(tf, g=0.0)
    q0 = np.array([0.0, 0.5, 0.5])
    tip = tf.fk_reduced(q0, p)[:3, 3]
    normal = np.array([1.0, 0.0, 0.0])
    contact = Contact(point=tip, normal=-normal, stiffness=27e3, damping=5.0, mu=0.8)
    F_push = np.array([1.5, 0.0, 0.0])  # finger pushes the object with 1.5 N along +x
    J = tf.jacobian_reduced(q0, p)[:3]
    plant = RigidPlant(tf, space="reduced", p=p, friction=None, contact=contact, q0=q0, tau_ext=J.T @ F_push)
    log = Simulator(plant, dt=dt, control_period=1e-3, integrator=integrator).run(0.3)
    F = log.signals["y.force"]
    assert np.all(np.isfinite(F))
    np.testing.assert_allclose(F[-1], F_push, atol=0.02)
    assert np.ptp(F[-50:, 0]) < 1e-3 and log.signals["contact_sliding"][-1, 0] == 0.0


def test_contact_sticks_inside_cone_and_slides_outside():
    p = params(tf, g=0.0)
    q0 = np.array([0.0, 0.5, 0.5])
    tip = tf.fk_reduced(q0, p)[:3, 3]
    J = tf.jacobian_reduced(q0, p)[:3]
    out = {}
    for name, Ft in (("inside", 0.5), ("outside", 1.5)):
        contact = Contact(point=tip, normal=[-1.0, 0, 0], stiffness=27e3, damping=5.0, mu=0.5)
        F = np.array([1.5, 0.0, Ft])  # |F_t| / F_n = 0.33 (inside μ = 0.5) or 1.0 (outside)
        plant = RigidPlant(tf, space="reduced", p=p, friction=None, contact=contact, q0=q0, tau_ext=J.T @ F)
        log = Simulator(plant, dt=1e-4, control_period=1e-3, integrator="semi_implicit").run(0.2)
        out[name] = tf.fk_reduced(log.x[-1], p)[2, 3] - tip[2]
    assert abs(out["inside"]) < 1e-4 < abs(out["outside"])


def _two_mass_accel(q, qd, th, thd, u, p, gravity=True, link_load=0.0, f_link=0.0, f_motor=0.0):
    """Independent two-mass law from M, C, G and elastic_params (seed 001):
    M q̈ + C q̇ + G = Aᵀ K (θ − A q) + load − f_link, J_m θ̈ + B_m θ̇ + K (θ − A q) = u − f_motor."""
    A = np.asarray(ef.ACTUATION, dtype=float)
    K, Jm, Bm = np.asarray(ef.elastic_params(p)).T
    ts = K * (th - A @ q)
    rhs = A.T @ ts - ef.C(q, qd, p) @ qd - (ef.G(q, p) if gravity else 0.0) + link_load - f_link
    return np.concatenate([np.linalg.solve(ef.M(q, p), rhs), (u - Bm * thd - ts - f_motor) / Jm])


@pytest.mark.parametrize("backend", ["numpy", "c"])
@pytest.mark.parametrize("gravity", [True, False])
def test_elastic_plant_is_the_generated_law(backend, gravity):
    """ElasticPlant's v̇ (the generated elastic_state_derivative_nofriction) equals the two-mass
    law assembled here from M, C, G and elastic_params, without friction, with sliding
    friction (its force entering as tau_link and τ_m), and with a contact force; and the
    semi-implicit right-hand side diag(M, J_m) v̇ agrees too."""
    from runtime.sim.backend import select_backend

    try:
        select_backend(ef, backend)
    except Exception as exc:  # no C compiler on this machine
        pytest.skip(f"backend {backend}: {exc}")
    rng = np.random.default_rng(7)
    p = np.asarray(ef.P0, dtype=float)
    n = ef.NQ
    for friction in (None, "model"):
        plant = ElasticPlant(ef, friction=friction, gravity=gravity, backend=backend)
        for _ in range(5):
            x, v, u = rng.normal(size=2 * n), rng.normal(size=2 * n), rng.normal(size=n) * 0.1
            f = np.zeros(2 * n)
            if plant.friction is not None:
                plant.friction.begin_step(v, lambda: np.eye(2 * n), np.zeros(2 * n))  # |v| > 0: all slide
                assert not plant.friction.any_stuck
                f = plant.friction.force(v)
            ref = _two_mass_accel(x[:n], v[:n], x[n:], v[n:], u, p, gravity, f_link=f[:n], f_motor=f[n:])
            np.testing.assert_allclose(plant.accel(x, v, u), ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
            Mf, r = plant._mass_rhs(x, v, u)
            ref0 = _two_mass_accel(x[:n], v[:n], x[n:], v[n:], u, p, gravity)
            np.testing.assert_allclose(np.linalg.solve(Mf, r), ref0, rtol=1e-12, atol=1e-12 * np.abs(ref0).max())
    x, v, u = rng.normal(size=2 * n) * 0.3, rng.normal(size=2 * n), rng.normal(size=n) * 0.1
    tip = np.asarray(ef.fk(x[:n], p, "tip"))[:3, 3]
    contact = Contact(point=tip + [0.0, 0.0, 1e-3], normal=[0.0, 0.0, 1.0], stiffness=1e3, damping=1.0, mu=0.5)
    plant = ElasticPlant(ef, friction=None, gravity=gravity, contact=contact, backend=backend)
    pos, F = plant.contact_state(x, v)
    assert np.linalg.norm(F) > 0.1  # 1 mm deep: in contact
    J = np.asarray(ef.jacobian(x[:n], p, "tip"))[:3]
    ref = _two_mass_accel(x[:n], v[:n], x[n:], v[n:], u, p, gravity, link_load=J.T @ F)
    np.testing.assert_allclose(plant.accel(x, v, u), ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
    np.testing.assert_allclose(pos, np.asarray(ef.fk(x[:n], p, "tip"))[:3, 3], rtol=0, atol=1e-15)
