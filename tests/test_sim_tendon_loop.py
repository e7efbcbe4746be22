"""Closed-loop tests of the tendon plant's inner JointPositionLoop (seed 004): step tracking to
within the position dead band, τ_max saturation, and backlash in a reversal.

Gains (not the experiment's): kp_pos 10 /s, kp_vel 0.003 N·m·s/rad, ki_vel 0.2 N·m/rad,
dz_pos 0.01 rad; the integral on the velocity error carries the loop through the tendon-path
and joint stiction, which otherwise stalls a small proportional loop short of the band.
Gravity off (g = 0), model friction on, RK4 at 0.2 ms, loop and control at 1 kHz (every loop
sample is logged).
"""

import numpy as np
import pytest

from generated import seed004_tendon_finger as tf
from runtime.sim import JointPositionLoop, Simulator, TendonPlant

LOOP = dict(kp_pos=10.0, kp_vel=0.003, ki_vel=0.2, dz_pos=0.01)
RES = np.deg2rad(0.2)  # the loop's joint sensor resolution (default)


def _p():
    p = tf.P0.copy()
    p[list(tf.PARAM_NAMES).index("g")] = 0.0
    return p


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
