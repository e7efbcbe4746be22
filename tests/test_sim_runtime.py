"""Simulator machinery: README example, determinism, logs, divergence, timing and delay, backends."""

import re
import types
from pathlib import Path

import numpy as np
import pytest

from generated import seed000_finger
from generated.seed000_finger._c_support import CompilerNotFound
from runtime.sim import Encoder, ForceSensor, Log, RigidPlant, Sensors, SimulationDiverged, Simulator, VelocityEstimator

ROOT = Path(__file__).resolve().parents[1]


def test_readme_simulation_example_runs(capsys):
    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Simulation") :]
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
    sensors = Sensors(
        encoder=Encoder(resolution=np.deg2rad(0.2), noise_std=1e-3), velocity=VelocityEstimator(cutoff=50.0)
    )
    return Simulator(
        RigidPlant(seed000_finger, space="drive"),
        _PD(),
        dt=5e-4,
        control_period=1e-3,
        sensors=sensors,
        seed=seed,
        delay_steps=1,
    )


def test_same_seed_same_log_and_npz_roundtrip(tmp_path):
    a, b, c = _noisy_sim(3).run(0.3), _noisy_sim(3).run(0.3), _noisy_sim(4).run(0.3)
    assert a.equals(b) and not a.equals(c)
    a.save(tmp_path / "run.npz")
    back = Log.load(tmp_path / "run.npz")
    assert back.equals(a) and back.meta["seed"] == 3 and back.meta["dt"] == 5e-4


def test_delay_and_hold():
    sim = Simulator(RigidPlant(seed000_finger, space="drive"), _PD(), dt=2.5e-4, control_period=1e-3, delay_steps=1)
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
    logs = [
        Simulator(RigidPlant(seed000_finger, space="drive", backend=b), _PD(), dt=5e-4, control_period=1e-3).run(0.3)
        for b in ("numpy", "c")
    ]
    np.testing.assert_allclose(logs[0].x, logs[1].x, rtol=0, atol=1e-12)
    assert np.ptp(logs[0].x[:, 0]) > 1e-3


def test_multi_simulator_steps_each_plant_as_the_simulator_does():
    """Two independent plants in one MultiSimulator give, bit for bit, the logs of two
    Simulator runs (same seeds, no delay); the coupling hook sees every physics step's end time
    and the new states, the monitor every control instant's true outputs."""
    from runtime.sim import MultiSimulator
    from runtime.sim.simulator import zero_reference

    def sensors():
        return Sensors(
            encoder=Encoder(resolution=np.deg2rad(0.2), noise_std=1e-3), velocity=VelocityEstimator(cutoff=50.0)
        )

    def plant(q0):
        return RigidPlant(seed000_finger, space="drive", q0=q0)

    q0s = ([0.0, 0.1, 0.0], [0.05, -0.1, 0.2])
    single = [
        Simulator(plant(q0), _PD(), dt=5e-4, control_period=1e-3, sensors=sensors(), seed=i).run(0.2)
        for i, q0 in enumerate(q0s)
    ]
    steps, instants = [], []

    def coupling(t, plants, xs, vs):
        steps.append((t, [x.copy() for x in xs]))

    multi = MultiSimulator(
        [plant(q0) for q0 in q0s],
        [_PD(), _PD()],
        references=[zero_reference((3,))] * 2,
        dt=5e-4,
        control_period=1e-3,
        sensors=[sensors(), sensors()],
        coupling=coupling,
        monitor=lambda t, outs: instants.append((t, [o["q"].copy() for o in outs])),
    )
    logs = multi.run(0.2)
    for a, b in zip(single, logs):
        for key in ("t", "x", "v", "y_q", "y_qd", "u"):
            assert np.array_equal(getattr(a, key), getattr(b, key)), key
    assert len(steps) == 400 and np.isclose(steps[0][0], 5e-4) and np.isclose(steps[-1][0], 0.2)
    assert np.array_equal(steps[1][1][0], logs[0].x[1])  # after the 2nd step = the next control instant
    assert [t for t, _ in instants] == list(logs[0].t)
    assert np.array_equal(instants[3][1][1], logs[1].x[3])
    with pytest.raises(ValueError, match="one controller"):
        MultiSimulator([plant(q0s[0])], [], references=[])


def test_every_plant_follows_the_plant_protocol():
    """Every plant class of runtime/sim subclasses api.Plant and implements the required members
    itself (the optional ones may keep the protocol's defaults)."""
    import inspect

    import runtime.sim as sim
    from runtime.sim.api import Plant

    required = ("reset", "initial_state", "begin_step", "accel", "implicit_accel", "end_step", "outputs", "signals")
    plants = [c for c in vars(sim).values() if inspect.isclass(c) and c.__name__.endswith("Plant") and c is not Plant]
    assert {c.__name__ for c in plants} == {"RigidPlant", "MultiRigidPlant", "ElasticPlant", "TendonPlant"}
    for cls in plants:
        assert Plant in cls.__mro__, cls
        for name in required:
            assert getattr(cls, name) is not getattr(Plant, name), (cls.__name__, name)
    plant = RigidPlant(seed000_finger, space="drive")
    assert plant.nu_accepted == (plant.nu,) and np.array_equal(plant.default_command(), np.zeros(plant.nu))
    assert plant.full_command(np.ones(3)) is not None and plant.on_physics_step(0.0, None, None, None) is None
