"""Simulator machinery: README example, determinism, logs, divergence, timing and delay, backends."""

import re
import types
from pathlib import Path

import numpy as np
import pytest

from generated import seed000_finger
from generated._c_support import CompilerNotFound
from runtime.sim import (Encoder, ForceSensor, Log, RigidPlant, Sensors, SimulationDiverged,
                         Simulator, VelocityEstimator)

ROOT = Path(__file__).resolve().parents[1]


def test_readme_simulation_example_runs(capsys):
    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Simulation"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    exec(compile(code, "README.md:Simulation", "exec"), {})
    out = capsys.readouterr().out
    err = np.array([float(v) for v in re.findall(r"-?\d+\.?\d*", out.split(":")[-1])])
    assert err.shape == (3,) and np.all(np.isfinite(err)) and np.max(np.abs(err)) < 1.5


class _PD:
    output = "motor_torque"

    def __init__(self):
        self.calls = []

    def reset(self):
        self.calls = []

    def update(self, t, y, ref):
        self.calls.append(t)
        return 0.1 * (np.array([0.1, 0.2, 0.3]) - y.q) - 0.003 * y.qd


def _noisy_sim(seed):
    sensors = Sensors(encoder=Encoder(resolution=np.deg2rad(0.2), noise_std=1e-3),
                      velocity=VelocityEstimator(cutoff=50.0))
    return Simulator(RigidPlant(seed000_finger, space="drive"), _PD(), dt=5e-4, control_period=1e-3,
                     sensors=sensors, seed=seed, delay_steps=1)


def test_same_seed_same_log_and_npz_roundtrip(tmp_path):
    a, b, c = _noisy_sim(3).run(0.3), _noisy_sim(3).run(0.3), _noisy_sim(4).run(0.3)
    assert a.equals(b) and not a.equals(c)
    a.save(tmp_path / "run.npz")
    back = Log.load(tmp_path / "run.npz")
    assert back.equals(a) and back.meta["seed"] == 3 and back.meta["dt"] == 5e-4


def test_delay_and_hold():
    sim = Simulator(RigidPlant(seed000_finger, space="drive"), _PD(), dt=2.5e-4, control_period=1e-3,
                    delay_steps=1)
    log = sim.run(0.05)
    np.testing.assert_array_equal(log.u[1:], log.cmd[:-1])  # applied one period later
    np.testing.assert_array_equal(log.u[0], 0.0)
    assert np.allclose(np.diff(log.t), 1e-3)


def test_quantized_encoder_and_force_resolution():
    rng = np.random.default_rng(0)
    enc, fs = Encoder(resolution=0.01), ForceSensor(resolution=0.02, noise_std=0.0)
    enc.reset(rng), fs.reset(rng)
    q = rng.uniform(-1, 1, 50)
    assert np.max(np.abs(enc.read(q) - q)) <= 0.005 + 1e-15
    assert np.allclose(np.round(fs.read(q) / 0.02), fs.read(q) / 0.02)


def test_divergence_names_time_and_state():
    plant = RigidPlant(seed000_finger, space="drive", friction=None)
    sim = Simulator(plant, dt=1e-3, u0=[1e6, 0, 0], limit=1e3)
    with pytest.raises(SimulationDiverged, match=r"diverged at t=0\.001 s: q\[motor1\]=-?[0-9.e+]+ "):
        sim.run(1.0)


def test_bad_timing_rejected():
    plant = RigidPlant(seed000_finger, space="drive")
    with pytest.raises(ValueError, match="control_period"):
        Simulator(plant, dt=1e-3, control_period=1.5e-3)


class _NoCompiler(types.ModuleType):
    """seed000_finger as seen on a machine without a C compiler: ``c_backend`` raises the
    c_support's CompilerNotFound (as importing it does when the library must be compiled)."""

    def __getattr__(self, name):
        if name == "c_backend":
            raise CompilerNotFound("seed000_finger: no C compiler found (test)")
        return getattr(seed000_finger, name)


def test_backend_auto_falls_back_to_numpy_without_a_compiler():
    fake = _NoCompiler(seed000_finger.__name__)
    assert RigidPlant(fake, space="drive", backend="auto").backend == "numpy"
    assert RigidPlant(fake, space="drive", backend="numpy").backend == "numpy"
    with pytest.raises(CompilerNotFound):
        RigidPlant(fake, space="drive", backend="c")
    with pytest.raises(ValueError, match="backend='fortran'"):
        RigidPlant(seed000_finger, backend="fortran")


def test_backends_give_the_same_run():
    """C and NumPy kernels: the same trajectory (the kernels agree to rounding; here bitwise)."""
    logs = [Simulator(RigidPlant(seed000_finger, space="drive", backend=b), _PD(), dt=5e-4,
                      control_period=1e-3).run(0.3) for b in ("numpy", "c")]
    np.testing.assert_allclose(logs[0].x, logs[1].x, rtol=0, atol=1e-12)
    assert np.ptp(logs[0].x[:, 0]) > 1e-3
