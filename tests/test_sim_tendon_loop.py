"""Closed-loop tests of the tendon plant's inner JointPositionLoop (seed 004): step tracking to
within the position dead band, τ_max saturation, and backlash in a reversal.

Gains (not the experiment's): K_p_pos 10 /s, K_p_vel 0.003 N·m·s/rad, K_i_vel 0.2 N·m/rad,
dz_pos 0.01 rad; the integral on the velocity error carries the loop through the tendon-path
and joint stiction, which otherwise stalls a small proportional loop short of the band.
Gravity off (g = 0), model friction on, RK4 at 0.2 ms, loop and control at 1 kHz (every loop
sample is logged).
"""

import numpy as np
import pytest
from conftest import params

from generated import seed004_tendon_finger as tf
from runtime.sim import JointPositionLoop, Simulator, TendonPlant

LOOP = dict(K_p_pos=10.0, K_p_vel=0.003, K_i_vel=0.2, dz_pos=0.01)
RES = np.deg2rad(0.2)  # the loop's joint sensor resolution (default)


def _p():
    return params(tf, g=0.0)


class _Command:
    output = "position_setpoint"

    def __init__(self, fn):
        self.fn = fn

    def reset(self):
        pass

    def update(self, t, y, ref):
        return np.asarray(self.fn(t), dtype=float)


def _run(fn, duration, **loop):
    plant = TendonPlant(tf, p=_p(), inner_loop=JointPositionLoop(3, **{**LOOP, **loop}))
    return Simulator(plant, _Command(fn), dt=2e-4, control_period=1e-3).run(duration)


def test_step_settles_inside_the_position_dead_band():
    q_d = np.array([0.3, 0.2, 0.1])
    log = _run(lambda t: q_d, 1.5)
    q = log.x[:, :3]
    assert np.all(np.abs(q[-1]) > 0.5 * q_d)  # it moved most of the way
    # settled (held by stiction over the last 0.3 s) within the band plus half a sensor count
    assert np.ptp(q[-300:], axis=0).max() == 0.0
    err = np.abs(q_d - q[-1])
    assert np.all(err <= LOOP["dz_pos"] + RES / 2 + 1e-12), err


@pytest.mark.parametrize("tau_max", [0.01, 0.0])
def test_actuator_torque_never_exceeds_tau_max(tau_max):
    """τ_max set by the outer command [q_d, τ_max]: |τ_a| ≤ τ_max at every loop sample, the
    limit is reached (the test can fail), and τ_max = 0 drives nothing at all."""
    log = _run(lambda t: np.r_[0.3, 0.2, 0.1, [tau_max] * 3], 0.5)
    ta = log.signals["tau_actuator"]
    np.testing.assert_array_equal(log.signals["tau_max"][-1], tau_max)
    assert np.all(np.abs(ta) <= tau_max)
    if tau_max > 0:
        assert np.all(np.max(np.abs(ta), axis=0) == tau_max)  # saturated on every joint
        assert np.all(np.abs(log.x[-1, :3]) > 1e-3)  # and still drives
    else:
        assert np.all(ta == 0.0)
        assert np.all(log.x == log.x[0]) and np.all(log.v == 0.0)  # no drive: nothing moves


def test_backlash_in_a_reversal():
    """Joint 0 to 0.2 rad, then back to 0 at t = 0.6 s: after the reversal the actuator crosses
    the whole dead band (width b) with no torque on the joint, and the joint does not move until
    the opposite tendon is taut."""
    b = tf.tendon_params(_p())[0, 1]
    log = _run(lambda t: [0.2 if t < 0.6 else 0.0, 0.0, 0.0], 1.2)
    tt = log.signals["tau_tendon"][:, 0]
    q, delta = log.x[:, 0], log.x[:, 3] - log.x[:, 0]
    k0 = 600  # the reversal command
    assert tt[k0 - 1] > 0  # still pulled forward at the reversal
    first_neg = k0 + int(np.argmax(tt[k0:] < 0))
    assert first_neg > k0 and tt[first_neg] < 0
    last_pos = int(np.flatnonzero(tt[:first_neg] > 0)[-1])
    run = slice(last_pos + 1, first_neg)
    assert first_neg - last_pos > 5 and np.all(tt[run] == 0.0)
    travel = delta[first_neg] - delta[last_pos]  # actuator travel relative to the joint, slack tendon
    assert abs(-travel - b) < 0.1 * b
    assert np.all(q[last_pos:first_neg] == q[last_pos])  # joint held by stiction while slack
    assert q[-1] < 0.5 * q[k0]  # and then followed the command back


# -- the max-torque-force experiment's inner loop: stable and step-converged ----------------------
def _closed_loop_radius(loop, actuator_damping, T=1e-3, q0=(0.0, 0.5, 0.5)):
    """Spectral radius of the linearized inner loop (taut tendons, no friction, no contact,
    no quantization) sampled at T: the plant ZOH-discretized exactly (matrix exponential), the
    loop's backward-difference velocity and integrators as extra states. Independent of the
    simulator's integrators."""
    from scipy.linalg import expm

    p, n = _p(), 3
    M = np.asarray(tf.M_reduced(np.asarray(q0), p))
    k = tf.tendon_params(p)[:, 2]
    bq = np.asarray(tf.friction_params(p))[:n, 0]
    I, Z = np.eye(n), np.zeros((n, n))
    K = np.block([[np.diag(k), -np.diag(k)], [-np.diag(k), np.diag(k)]])
    D = np.block([[np.diag(bq), Z], [Z, actuator_damping * I]])
    Mi = np.linalg.inv(np.block([[M, Z], [Z, 1e-4 * I]]))  # TendonPlant's default actuator inertia
    A = np.block([[np.zeros((2 * n, 2 * n)), np.eye(2 * n)], [-Mi @ K, -Mi @ D]])
    B = np.vstack([np.zeros((2 * n, n)), Mi[:, n:]])
    E = expm(np.block([[A, B], [np.zeros((n, 5 * n))]]) * T)
    Ad, Bd = E[: 4 * n, : 4 * n], E[: 4 * n, 4 * n :]
    g = {key: loop.get(key, 0.0) for key in ("K_p_pos", "K_i_pos", "K_p_vel", "K_i_vel", "K_d_vel")}
    sel = lambda i: np.eye(8 * n)[i * n : (i + 1) * n] if i else np.eye(8 * n)[:n]
    q, xp = sel(0), np.eye(8 * n)[: 4 * n]
    qprev, iq, iw, ewp = (np.eye(8 * n)[(4 + j) * n : (5 + j) * n] for j in range(4))
    eq = -q
    ew = g["K_p_pos"] * eq + g["K_i_pos"] * iq - (q - qprev) / T
    tau = g["K_p_vel"] * ew + g["K_i_vel"] * iw + g["K_d_vel"] * (ew - ewp) / T
    S = np.vstack([Ad @ xp + Bd @ tau, q, iq + T * eq, iw + T * ew, ew])
    ev = np.linalg.eigvals(S)
    return np.abs(ev[np.abs(ev - 1) > 1e-7]).max()  # an unused integrator (gain 0) stays at 1


def test_experiment_inner_loop_linearly_stable_with_gain_margin():
    """The max-torque-force inner loop is stable with a 6 dB margin on the velocity gains; the
    earlier gains (K_p_vel 0.02, b_a 1e-3) are not (they oscillated by ±1 rad under RK4)."""
    from experiments.max_torque_force import LOOP, PLANT

    ba = PLANT.get("actuator_damping", 1e-3)
    assert _closed_loop_radius(LOOP, ba) < 0.999
    double = {**LOOP, "K_p_vel": 2 * LOOP["K_p_vel"], "K_i_vel": 2 * LOOP.get("K_i_vel", 0.0)}
    assert _closed_loop_radius(double, ba) < 1.0
    assert _closed_loop_radius(dict(K_p_pos=30.0, K_i_pos=200.0, K_p_vel=0.02), 1e-3) > 1.01


def test_default_and_test_loops_are_linearly_stable():
    """The defaults (K_p_vel 2e-3, K_i_vel 1, actuator damping 1e-2 N·m·s/rad) and this file's LOOP
    are stable sampled loops: with actuator damping 1e-3 both were not (radius > 1)."""
    d = JointPositionLoop(3)
    default = dict(K_p_pos=float(d.K_p_pos[0]), K_p_vel=float(d.K_p_vel[0]), K_i_vel=float(d.K_i_vel[0]))
    assert _closed_loop_radius(default, 1e-2) < 0.995
    assert _closed_loop_radius(LOOP, 1e-2) < 0.999
    assert _closed_loop_radius(LOOP, 1e-3) > 1.0


def _free_step(integrator, dt, duration=1.2):
    from experiments.max_torque_force import LOOP, PLANT, Q0

    plant = TendonPlant(tf, p=_p(), inner_loop=JointPositionLoop(3, **LOOP), q0=Q0, **PLANT)
    u = np.r_[Q0 + 0.1, [0.3] * 3]  # 0.1 rad on every joint at the experiment's τ_max ceiling
    log = Simulator(plant, _Command(lambda t: u), dt=dt, control_period=1e-3, integrator=integrator).run(duration)
    return log.x[:, :3] - Q0


def test_experiment_inner_loop_step_converged():
    """Free (no contact, g = 0) 0.1 rad step with the experiment's gains and plant: under the
    experiment's scheme and step (semi-implicit, 1 ms) and under RK4 at 0.1 ms the joints settle
    (no motion over the last 0.3 s), inside the dead band plus half a sensor count, overshoot
    < 30 %, and the two agree to the band's width."""
    from experiments.max_torque_force import DT, INTEGRATOR, LOOP

    band = LOOP["dz_pos"] + RES / 2 + 1e-9
    ends = []
    for integ, dt in ((INTEGRATOR, DT), ("rk4", 1e-4)):
        q = _free_step(integ, dt)
        assert np.ptp(q[-300:], axis=0).max() < 1e-6, integ
        assert np.all(np.abs(q[-1] - 0.1) <= band), (integ, q[-1])
        assert np.all(np.abs(q).max(axis=0) < 0.13), (integ, np.abs(q).max(axis=0))
        ends.append(q[-1])
    assert np.all(np.abs(ends[0] - ends[1]) <= 2 * band), ends
