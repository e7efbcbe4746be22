"""Simulator speed and accuracy (run: PYTHONPATH=. python benchmarks/bench_sim.py).

Prints wall time per simulated second (target ≤ 0.1 s, 10× real time) for
1. seed000_finger in drive space with motor + joint friction (exact sticking), 1 kHz PD control;
2. the seed-003 scene: four planar arms at the paper's bases, batched kernels, 1 kHz control;
and, side by side, the accuracy of each step against an RK4 reference at 1e-5 s, plus the 10 s
energy drift of RK4 at 1 ms on seed000_finger (no friction, no input).
"""

import time

import numpy as np

from generated import seed000_finger as f, seed003_planar_arm as arm
from runtime.sim import MultiRigidPlant, Reference, RigidPlant, Simulator


class PD:
    output = "motor_torque"

    def __init__(self, kp, kd):
        self.kp, self.kd = kp, kd

    def reset(self):
        pass

    def update(self, t, y, ref):
        return self.kp * (ref.pos - y.q) - self.kd * y.qd


def timed(sim, T=1.0):
    t0 = time.perf_counter()
    log = sim.run(T)
    return time.perf_counter() - t0, log


def finger():
    target = f.ACTUATION @ np.array([0.1, 0.3, 0.2])
    ref = lambda t: Reference(target * min(t / 0.3, 1.0), 0 * target, 0 * target)
    mk = lambda integ, dt: Simulator(RigidPlant(f, space="drive"), PD(1.0, 0.01), reference=ref, dt=dt,
                                     control_period=1e-3, integrator=integ)
    _, ref_log = timed(mk("rk4", 1e-5))
    print("seed000_finger, drive space, friction, 1 kHz PD, 1 s simulated:")
    for integ, dt in (("semi_implicit", 1e-3), ("semi_implicit", 5e-4), ("rk4", 1e-3), ("rk4", 5e-4)):
        w, log = timed(mk(integ, dt))
        err = np.max(np.abs(log.x - ref_log.x))
        print(f"  {integ:14s} h={dt:.0e}: wall {w:.3f} s ({1 / w:5.1f}x real time), max |θ − θ_ref| {np.rad2deg(err):.4f} deg")


def four_arms():
    P = np.stack([arm.P0] * 4)
    bases = np.array([[-3.41, -2.41, 0], [-3.15, 1.44, 0], [3, 1.48, 0], [3.26, -2.45, 0]])
    q0 = np.tile([0.5, 1.0], (4, 1))
    ref = lambda t: Reference(q0 + 0.2 * (1 - np.exp(-t)), np.zeros((4, 2)), np.zeros((4, 2)))
    mk = lambda integ, dt: Simulator(MultiRigidPlant(arm, P, bases=bases, q0=q0), PD(200.0, 50.0), reference=ref,
                                     dt=dt, control_period=1e-3, integrator=integ)
    _, ref_log = timed(mk("rk4", 1e-5))
    print("seed003 scene, 4 planar arms (batched), 1 kHz PD, 1 s simulated:")
    for integ, dt in (("semi_implicit", 1e-3), ("rk4", 1e-3)):
        w, log = timed(mk(integ, dt))
        err = np.max(np.abs(log.x - ref_log.x))
        print(f"  {integ:14s} h={dt:.0e}: wall {w:.3f} s ({1 / w:5.1f}x real time), max |q − q_ref| {np.rad2deg(err):.5f} deg")


def energy():
    q0, qd0 = np.array([0.3, 0.1, -0.2, -0.4]), np.array([-0.5, 0.2, 0.3, 0.6])
    w, log = timed(Simulator(RigidPlant(f, friction=None, q0=q0, qd0=qd0), dt=1e-3, control_period=0.1), 10.0)
    K = np.array([0.5 * v @ f.M(q) @ v for q, v in zip(log.x, log.v)])
    print(f"seed000_finger RK4 1 ms, 10 s, no friction: wall {w:.2f} s; kinetic energy range {K.min():.3e}..{K.max():.3e} J"
          " (total-energy drift: tests/test_sim_physics.py, Pinocchio potential)")


if __name__ == "__main__":
    finger()
    four_arms()
    energy()
