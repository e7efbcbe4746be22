"""Simulator speed and accuracy, NumPy and C kernels side by side
(run: PYTHONPATH=. python benchmarks/bench_sim.py).

Prints wall time per simulated second (target ≤ 0.1 s, 10× real time, with RK4 at 1 ms, the
step the accuracy tests use) for each plant backend ('numpy': the package's NumPy kernels, 'c':
its compiled C kernels, the default 'auto' when a C compiler exists), best of REPEAT runs, for
1. seed000_finger in drive space with motor + joint friction (exact sticking), 1 kHz PD control;
2. the seed-003 scene: four planar arms at the paper's bases, 1 kHz PD control;
with, per row, the error against an RK4 reference at 1e-5 s and the largest difference between
the two backends' trajectories; then the 10 s total-energy drift (generated kinetic_energy +
potential_energy) of RK4 at 1 ms on seed000_finger (no friction, no input).
"""

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from anywhere
from generated import seed000_finger as f
from generated import seed003_planar_arm as arm
from runtime.sim import MultiRigidPlant, Reference, RigidPlant, Simulator
from runtime.sim.backend import select_backend

REPEAT = 5
BACKENDS = ("numpy", "c")


class PD:
    output = "motor_torque"

    def __init__(self, kp, kd):
        self.kp, self.kd = kp, kd

    def reset(self):
        pass

    def update(self, t, y, ref):
        return self.kp * (ref.pos - y.q) - self.kd * y.qd


def timed(sim, T=1.0, repeat=REPEAT):
    best, log = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        log = sim.run(T)
        best = min(best, time.perf_counter() - t0)
    return best, log


def rows(name, unit_deg_digits, mk, cases):
    _, ref_log = timed(mk("rk4", 1e-5, "c"), repeat=1)
    print(name)
    print(
        f"  {'integrator':14s} {'h':>6s}  {'numpy [s]':>9s}  {'C [s]':>7s}  {'C × real time':>13s}  {'NumPy/C':>7s}"
        f"  {'max err vs ref [deg]':>20s}  {'|C − NumPy| [deg]':>17s}"
    )
    for integ, dt in cases:
        w, logs = {}, {}
        for b in BACKENDS:
            w[b], logs[b] = timed(mk(integ, dt, b))
        err = np.rad2deg(np.max(np.abs(logs["c"].x - ref_log.x)))
        diff = np.rad2deg(np.max(np.abs(logs["c"].x - logs["numpy"].x)))
        print(
            f"  {integ:14s} {dt:6.0e}  {w['numpy']:9.3f}  {w['c']:7.3f}  {1 / w['c']:12.1f}x  "
            f"{w['numpy'] / w['c']:6.1f}x"
            f"  {err:20.{unit_deg_digits}f}  {diff:17.1e}"
        )


def finger():
    target = f.ACTUATION @ np.array([0.1, 0.3, 0.2])
    ref = lambda t: Reference(target * min(t / 0.3, 1.0), 0 * target, 0 * target)
    mk = lambda integ, dt, b: Simulator(
        RigidPlant(f, space="drive", backend=b),
        PD(1.0, 0.01),
        reference=ref,
        dt=dt,
        control_period=1e-3,
        integrator=integ,
    )
    rows(
        "seed000_finger, drive space, friction, 1 kHz PD, 1 s simulated:",
        4,
        mk,
        (("rk4", 1e-3), ("rk4", 5e-4), ("semi_implicit", 1e-3), ("semi_implicit", 5e-4)),
    )


def four_arms():
    P = np.stack([arm.P0] * 4)
    bases = np.array([[-3.41, -2.41, 0], [-3.15, 1.44, 0], [3, 1.48, 0], [3.26, -2.45, 0]])
    q0 = np.tile([0.5, 1.0], (4, 1))
    ref = lambda t: Reference(q0 + 0.2 * (1 - np.exp(-t)), np.zeros((4, 2)), np.zeros((4, 2)))
    mk = lambda integ, dt, b: Simulator(
        MultiRigidPlant(arm, P, bases=bases, q0=q0, backend=b),
        PD(200.0, 50.0),
        reference=ref,
        dt=dt,
        control_period=1e-3,
        integrator=integ,
    )
    rows("seed003 scene, 4 planar arms, 1 kHz PD, 1 s simulated:", 5, mk, (("rk4", 1e-3), ("semi_implicit", 1e-3)))


def energy():
    q0, qd0 = np.array([0.3, 0.1, -0.2, -0.4]), np.array([-0.5, 0.2, 0.3, 0.6])
    print("seed000_finger RK4 1 ms, 10 s, no friction, no input (total energy from the generated kernels):")
    for b in BACKENDS:
        w, log = timed(
            Simulator(RigidPlant(f, friction=None, q0=q0, qd0=qd0, backend=b), dt=1e-3, control_period=0.1),
            10.0,
            repeat=1,
        )
        K = f.kinetic_energy(log.x, log.v)
        E = K + f.potential_energy(log.x)
        print(
            f"  {b:5s}: wall {w:.2f} s; max |E − E0| / max(|E0|, K0) = "
            f"{np.max(np.abs(E - E[0])) / max(abs(E[0]), K[0]):.1e}"
        )


if __name__ == "__main__":
    print(f"C backend: {'available' if select_backend(f, 'auto')[1] == 'c' else 'NOT available (no C compiler)'}")
    finger()
    four_arms()
    energy()
