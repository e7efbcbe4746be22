"""Seed 001 / 004 compliance and force controllers: hand-computed one-step values, the EKF's
Jacobian against finite differences, gain and covariance validation, NaN-freedom."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import params

from generated import seed001_elastic_finger as F1
from generated import seed004_tendon_finger as F4
from runtime.controllers.ekf_friction import FrictionEKF, FrictionObserverBank
from runtime.controllers.gravity_id import identify_masses, mass_regressor, mass_regressor_from_Yg, quasi_static_link
from runtime.controllers.impedance import CartesianImpedance, JointImpedance, series_stiffness
from runtime.controllers.max_torque_force import MaxTorqueForce, OneSidedPI, PseudoStiffnessGrasp
from runtime.controllers.position_force import PositionForce
from runtime.sim.api import Measurement, Reference

EKF_KW = dict(inertia=2e-4, period=1e-3, Q=[1e-10, 1e-6, 1e-6, 1e-12, 1e-11], R=[1e-10, 1e-8], smoothing=0.02)
A1 = np.asarray(F1.ACTUATION)
K1, JM1, BM1 = np.asarray(F1.elastic_params()).T
P4 = params(F4, g=0.0)


def _fd_jacobian(ekf, x, u, h=1e-7):
    return np.column_stack([(ekf.transition(x + h * e, u) - ekf.transition(x - h * e, u)) / (2 * h) for e in np.eye(5)])


# -- EKF ----------------------------------------------------------------------------------------
def test_ekf_jacobian_matches_finite_differences():
    rng = np.random.default_rng(0)
    for damping in (0.0, 2e-3):
        ekf = FrictionEKF(damping=damping, **EKF_KW)
        for _ in range(60):
            x = np.array(
                [
                    rng.normal(),
                    rng.normal() * rng.choice([0.01, 0.3, 3.0]),
                    rng.normal() * 0.02,
                    abs(rng.normal()) * 0.005,
                    abs(rng.normal()) * 0.02,
                ]
            )
            u = rng.normal() * 0.03
            F, Ffd = ekf.transition_jacobian(x, u), _fd_jacobian(ekf, x, u)
            assert np.allclose(F, Ffd, rtol=1e-6, atol=1e-8), (x, F - Ffd)


def test_ekf_transition_hand_values():
    I, T = 2e-4, 1e-3
    ekf = FrictionEKF(**EKF_KW)
    th, v, tau, u = 0.1, 0.5, 0.004, 0.01
    # no friction: free rigid body under constant torque w = u − τ
    x = ekf.transition([th, v, tau, 0.0, 0.0], u)
    w = u - tau
    assert x[0] == pytest.approx(th + v * T + w * T * T / (2 * I), rel=1e-12)
    assert x[1] == pytest.approx(v + w * T / I, rel=1e-12)
    # viscous only: exact first-order response, b counted once (not as in x⁺ = A_k x)
    b = 3e-3
    x = ekf.transition([th, v, tau, b, 0.0], u)
    e = np.exp(-b * T / I)
    assert x[1] == pytest.approx(e * v + (1 - e) / b * w, rel=1e-12)
    assert x[0] == pytest.approx(th + I / b * (1 - e) * v + I / b**2 * (e - 1 + b * T / I) * w, rel=1e-10)
    # the τ column opposes the motor: more load torque, less acceleration
    F = ekf.transition_jacobian([th, v, tau, b, 0.0], u)
    assert F[1, 2] < 0 and F[0, 2] < 0
    assert F[1, 2] == pytest.approx(-(1 - e) / b, rel=1e-10)


def test_ekf_rejects_bad_covariances():
    bad = [
        dict(Q=[1, 1, -1, 1, 1]),
        dict(Q=np.eye(5) + np.triu(np.ones((5, 5)), 1)),
        dict(R=0.0),
        dict(R=[1e-8, -1.0]),
        dict(Q=[np.nan, 1, 1, 1, 1]),
        dict(Q=[1, 1, 1]),
    ]
    for over in bad:
        with pytest.raises(ValueError, match="covariance"):
            FrictionEKF(**{**EKF_KW, **over})
    for name, val in (("inertia", 0.0), ("period", -1e-3), ("smoothing", 0.0)):
        with pytest.raises(ValueError, match=name):
            FrictionEKF(**{**EKF_KW, name: val})
    with pytest.raises(ValueError, match="sign"):
        FrictionObserverBank(inertia=[2e-4], sign="soft", **{k: v for k, v in EKF_KW.items() if k != "inertia"})
    with pytest.raises(ValueError, match="gain"):
        FrictionObserverBank(inertia=[2e-4], gain=3.0, **{k: v for k, v in EKF_KW.items() if k != "inertia"})


def test_ekf_finite_and_projected_for_wild_inputs():
    rng = np.random.default_rng(1)
    ekf = FrictionEKF(freeze_below=0.05, **EKF_KW)
    for _ in range(2000):
        ekf.step(rng.normal() * 10, rng.normal() * 100, rng.normal() * 10)
        assert np.all(np.isfinite(ekf.x)) and np.all(np.isfinite(ekf.P))
        assert ekf.x[3] >= 0 and ekf.x[4] >= 0
        assert np.isfinite(ekf.compensation()) and np.isfinite(ekf.compensation(sign="hard"))


def test_ekf_freeze_keeps_b_c_at_rest():
    ekf = FrictionEKF(freeze_below=0.1, x0=[0, 0, 0, 0.003, 0.015], **EKF_KW)
    for _ in range(200):
        ekf.step(0.0, 0.0, 0.0)
    assert ekf.x[3] == 0.003 and ekf.x[4] == 0.015


# -- impedance ----------------------------------------------------------------------------------
def test_joint_impedance_one_step_hand_value():
    Kd, Dd = 0.5, 0.01
    c = JointImpedance(model=F1, K_q=Kd, D_q=Dd)
    q_d, qd_d = np.array([0.1, 0.3, 0.5]), np.array([0.0, 0.2, -0.1])
    th, thd = np.array([0.25, 0.35, 0.48]), np.array([0.1, 0.2, 0.0])
    phi = A1 @ q_d
    th_s = phi + F1.G_drive(phi) / Kd
    Kc = 1.0 / (1.0 / Kd - 1.0 / 15.0)
    u_hand = -Kc * (th - th_s) - Dd * (thd - A1 @ qd_d)
    y = Measurement(q=np.zeros(3), qd=np.zeros(3), extra={"theta": th, "theta_d": thd})
    assert np.allclose(c.update(0.0, y, Reference(q_d, qd_d, np.zeros(3))), u_hand, rtol=1e-12)
    # joint-torque feedback u = J_m/J_c u_c + (1 − J_m/J_c) τ_s
    cf = JointImpedance(model=F1, K_q=Kd, D_q=Dd, J_c=1e-4)
    tau_s = np.array([0.01, -0.02, 0.005])
    y.extra["tau_sensor"] = tau_s
    r = JM1 / 1e-4
    assert np.allclose(cf.update(0.0, y, Reference(q_d, qd_d, np.zeros(3))), r * u_hand + (1 - r) * tau_s)


def test_joint_impedance_setpoint_is_the_loaded_equilibrium():
    """At the link target with the spring carrying gravity, the command equals the spring torque."""
    c = JointImpedance(model=F1, K_q=2.0, D_q=0.02)
    q_d = np.array([0.2, 0.6, 0.9])
    phi = A1 @ q_d
    tau_s = F1.G_drive(phi)  # link statics: spring torque = gravity (motor space)
    th = phi + tau_s / K1
    u = c.law(th, np.zeros(3), q_d, np.zeros(3))
    assert np.allclose(u, tau_s, atol=1e-12)


def test_impedance_rejects_bad_gains():
    with pytest.raises(ValueError, match="K_q"):
        JointImpedance(model=F1, K_q=15.0, D_q=0.01)
    with pytest.raises(ValueError, match="D_q"):
        JointImpedance(model=F1, K_q=1.0, D_q=-0.01)
    with pytest.raises(ValueError, match="K_x"):
        CartesianImpedance(model=F1, K_x=[1300, 0, 1300], D_x=5.0)
    with pytest.raises(ValueError, match="gravity"):
        CartesianImpedance(model=F1, K_x=1300, D_x=5.0, gravity="exact")
    with pytest.raises(ValueError, match="frame"):
        CartesianImpedance(model=F1, K_x=1300, D_x=5.0, frame="nail")


def test_cartesian_impedance_one_step_against_finite_difference_jacobian():
    Kx, Dx = np.array([1300.0, 900.0, 1100.0]), 8.0
    c = CartesianImpedance(model=F1, K_x=Kx, D_x=Dx, gravity="none")
    th, thd = A1 @ np.array([0.1, 0.35, 0.6]), np.array([0.2, -0.1, 0.3])
    x_d = F1.fk_drive(th)[:3, 3] + np.array([2e-3, -1e-3, 0.5e-3])
    f = lambda t: F1.fk_drive(t)[:3, 3]
    J = np.column_stack([(f(th + 1e-7 * e) - f(th - 1e-7 * e)) / 2e-7 for e in np.eye(3)])
    u_hand = -J.T @ (Kx * (f(th) - x_d) + Dx * (J @ thd))
    assert np.allclose(c.law(th, thd, x_d), u_hand, rtol=1e-6, atol=1e-9)
    cg = CartesianImpedance(model=F1, K_x=Kx, D_x=Dx, gravity="quasi_static", gravity_iterations=6)
    phi = th.copy()
    for _ in range(30):
        phi = th - F1.G_drive(phi) / K1
    assert np.allclose(cg.law(th, thd, x_d) - u_hand, F1.G_drive(phi), atol=1e-12)


def test_series_stiffness_one_axis():
    J = np.diag([0.1, 0.05, 0.08])
    k = series_stiffness(J, 1300.0, [15.0, 15.0, 15.0])
    assert np.allclose(
        np.diag(k), [1 / (1 / 1300 + 0.1**2 / 15), 1 / (1 / 1300 + 0.05**2 / 15), 1 / (1 / 1300 + 0.08**2 / 15)]
    )


def test_impedance_no_nan_for_finite_inputs():
    rng = np.random.default_rng(2)
    obs = FrictionObserverBank(
        inertia=JM1, damping=BM1, freeze_below=0.1, **{k: v for k, v in EKF_KW.items() if k != "inertia"}
    )
    for ctrl in (
        JointImpedance(model=F1, K_q=0.5, D_q=0.01, friction=obs),
        CartesianImpedance(model=F1, K_x=1300, D_x=8.0),
    ):
        for _ in range(200):
            y = Measurement(
                np.zeros(3),
                np.zeros(3),
                {"theta": rng.normal(size=3) * 3, "theta_d": rng.normal(size=3) * 30, "tau_sensor": rng.normal(size=3)},
            )
            u = ctrl.update(0.0, y, Reference(rng.normal(size=3) * 0.1, rng.normal(size=3), np.zeros(3)))
            assert u.shape == (3,) and np.all(np.isfinite(u))


# -- gravity ------------------------------------------------------------------------------------
def test_mass_regressor_reproduces_gravity_and_identification_is_exact():
    rng = np.random.default_rng(3)
    qs = rng.uniform(-1, 1, (8, 3))
    H = np.array([mass_regressor(F1.G, q, F1.P0, [2, 3, 4]) for q in qs])
    masses = np.asarray(F1.P0)[[2, 3, 4]]
    for q, h in zip(qs, H):
        assert np.allclose(h @ masses, F1.G(q), atol=1e-14)
    m, res, ok = identify_masses(H, np.array([F1.G(q) for q in qs]))
    assert not ok[0] and np.isnan(m[0])  # yaw-link COM on its axis: no gravity torque
    assert np.allclose(m[1:], masses[1:], rtol=1e-10) and res < 1e-12
    with pytest.raises(ValueError, match="expected"):
        identify_masses(H, np.zeros((8, 2)))


def test_mass_regressor_from_gravity_regressor_matches():
    b = np.asarray(F1.theta_g()).reshape(-1, 4)
    q = np.array([0.2, 0.5, 0.7])
    H = mass_regressor_from_Yg(F1.Yg(q), b[:, 1:] / b[:, :1])
    assert np.allclose(H, mass_regressor(F1.G, q, F1.P0, [2, 3, 4]), atol=1e-14)


def test_quasi_static_iteration_converges_to_the_fixed_point():
    th = A1 @ np.array([0.1, 0.8, 1.0])
    phi, steps = quasi_static_link(th, F1.G_drive, K1, iterations=6)
    assert np.allclose(phi, th - F1.G_drive(phi) / K1, atol=1e-14)
    assert all(b < 1e-2 * a for a, b in zip(steps, steps[1:]) if a > 1e-13)


# -- max-torque / position-based force control --------------------------------------------------
def test_one_sided_pi_hand_values_and_anti_windup():
    pi = OneSidedPI(K_p=0.2, K_i=20.0, period=0.01, limit=0.3, n=2)
    out = pi.step(np.array([0.05, -0.05]))
    assert np.allclose(out, [0.2 * 0.05 + 0.2 * 0.05, 0.0])
    assert np.all(pi.I >= 0)
    for _ in range(500):
        out = pi.step(np.array([1.0, -1.0]))  # long saturation both ways
    assert np.allclose(out, [0.3, 0.0]) and pi.I[0] <= 0.3 and pi.I[1] == 0.0
    out = pi.step(np.array([-0.2, 0.2]))  # error reverses: leaves saturation at once
    assert out[0] < 0.3 and out[1] > 0.0
    with pytest.raises(ValueError, match="K_i"):
        OneSidedPI(K_p=0.2, K_i=0.0, period=0.01, limit=0.3, n=2)
    with pytest.raises(ValueError, match="K_p"):
        OneSidedPI(K_p=-1.0, K_i=1.0, period=0.01, limit=0.3, n=2)


def test_max_torque_one_step_hand_value():
    c = MaxTorqueForce(model=F4, p=P4, K_f=4.0, K_p=0.2, K_i=20.0, period=0.01, tau_limit=0.3)
    q = np.array([0.0, 0.5, 0.5])
    n = np.array([1.0, 0.0, -0.3]) / np.linalg.norm([1.0, 0.0, -0.3])
    F_d, F_c = 1.2 * n, 0.7 * n
    q_d, tau_max = c.law(q, F_c, F_d)
    J = F4.jacobian_reduced(q, P4)[:3]
    tau_d = J.T @ F_d
    assert np.allclose((q_d - q)[1:], 4.0 * tau_d[1:], rtol=1e-3)  # q_d − q_c ≈ K_f Jᵀ F_d
    assert q_d[0] == q[0]  # j4 unloaded: held
    e = np.sign(tau_d) * (J.T @ (F_d - F_c))
    assert np.allclose(tau_max[1:], (0.2 + 20.0 * 0.01) * e[1:])
    assert tau_max[0] == 0.3


def test_max_torque_min_offset_and_nonnegative_tau_max():
    c = MaxTorqueForce(model=F4, p=P4, K_f=0.004, K_p=0.2, K_i=20.0, period=0.01, tau_limit=0.3, min_offset=0.02)
    q = np.array([0.0, 0.5, 0.5])
    q_d, _ = c.law(q, np.zeros(3), np.array([1.0, 0.0, -0.3]))
    assert np.all(np.abs(q_d - q)[1:] >= 0.02 - 1e-12)
    rng = np.random.default_rng(4)
    for _ in range(300):
        q_d, tau_max = c.law(rng.uniform(-0.3, 1.2, 3), rng.normal(size=3) * 5, rng.normal(size=3) * 3)
        assert np.all(tau_max >= 0) and np.all(tau_max <= 0.3) and np.all(np.isfinite(q_d))
    for bad in (dict(K_f=0.0), dict(K_i=-1.0), dict(tau_limit=[0.3, -0.1, 0.3]), dict(min_offset=-1.0)):
        with pytest.raises(ValueError, match=list(bad)[0]):
            MaxTorqueForce(**{**dict(model=F4, p=P4, K_f=4.0, K_p=0.2, K_i=20.0, period=0.01, tau_limit=0.3), **bad})


def test_position_force_one_step_hand_value():
    c = PositionForce(model=F4, p=P4, K_p=1e-4, K_i=3e-3, period=0.01, tau_limit=0.3)
    q = np.array([0.0, 0.5, 0.5])
    X0 = F4.fk_reduced(q, P4)[:3, 3]
    e = np.array([0.5, 0.0, -0.2])
    q_d, tau = c.law(q, np.zeros(3), e)
    assert np.allclose(F4.fk_reduced(q_d, P4)[:3, 3], X0 + 1e-4 * e, atol=1e-9)  # ΔX_0 = K_p e
    q_d, _ = c.law(q, np.zeros(3), e)
    assert np.allclose(F4.fk_reduced(q_d, P4)[:3, 3], X0 + 1e-4 * e + 3e-3 * 0.01 * e, atol=1e-9)
    assert np.allclose(tau, 0.3)
    with pytest.raises(ValueError, match="K_i"):
        PositionForce(model=F4, p=P4, K_p=0.0, K_i=0.0, period=0.01, tau_limit=0.3)


def test_pseudo_stiffness_force_law():
    inner = MaxTorqueForce(model=F4, p=P4, K_f=4.0, K_p=0.2, K_i=20.0, period=0.01, tau_limit=0.3)
    g = PseudoStiffnessGrasp(controller=inner, K_x=150.0)
    q = np.array([0.0, 0.5, 0.5])
    X0 = F4.fk_reduced(q, P4)[:3, 3] + np.array([8e-3, 0.0, 0.0])
    cmd = g.update(0.0, Measurement(q, np.zeros(3), {"force": np.zeros(3)}), Reference(X0, np.zeros(3), np.zeros(3)))
    assert np.allclose(g.last_F_d, [1.2, 0.0, 0.0]) and cmd.shape == (6,) and np.all(cmd[3:] >= 0)
    with pytest.raises(ValueError, match="K_x"):
        PseudoStiffnessGrasp(controller=inner, K_x=0.0)
