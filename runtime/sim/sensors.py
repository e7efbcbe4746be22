"""Sensors: encoder quantization, velocity estimation, force/torque resolution and noise.

Every sensor is seeded through the simulator's ``numpy.random.Generator`` (one per run,
``Simulator(seed=...)``), so the same seed gives the same log. A sensor with all options at
their defaults is ideal (passes the true value through).
"""

from __future__ import annotations

import numpy as np


def quantize(x, resolution):
    """Round to the sensor's resolution (a mid-tread quantizer); resolution 0 passes x."""
    return x if not resolution else np.round(np.asarray(x) / resolution) * resolution


class Encoder:
    """Position sensor: q_meas = quantize(q + noise, resolution) [rad].

    resolution : rad per count (seed 004: 0.2° = 0.00349 rad). noise_std : rad (Gaussian).
    """

    def __init__(self, *, resolution=0.0, noise_std=0.0):
        if resolution < 0 or noise_std < 0:
            raise ValueError(f"{type(self).__name__} resolution={resolution!r}, noise_std={noise_std!r}: must be >= 0")
        self.resolution, self.noise_std = float(resolution), float(noise_std)

    def reset(self, rng) -> None:
        self.rng = rng

    def read(self, q):
        if self.noise_std:
            q = q + self.rng.normal(0.0, self.noise_std, np.shape(q))
        return quantize(q, self.resolution)


class VelocityEstimator:
    """Filtered backward difference of the measured position:

        v_k = α v_{k−1} + (1 − α)(q_k − q_{k−1}) / T,   α = exp(−2π f_c T)

    (a first-order low-pass at cutoff f_c [Hz] on the difference; cutoff=None: plain
    difference). T is the control period. The first sample returns zero velocity.
    """

    def __init__(self, *, cutoff=None):
        if cutoff is not None and not cutoff > 0:
            raise ValueError(f"VelocityEstimator cutoff={cutoff!r}: must be > 0 Hz (or None)")
        self.cutoff = cutoff

    def reset(self, rng=None) -> None:
        self.q_prev, self.v = None, None

    def estimate(self, q, T):
        q = np.asarray(q, dtype=float)
        if self.q_prev is None:
            self.q_prev, self.v = q.copy(), np.zeros_like(q)
            return self.v.copy()
        diff = (q - self.q_prev) / T
        a = 0.0 if self.cutoff is None else np.exp(-2 * np.pi * self.cutoff * T)
        self.v = a * self.v + (1 - a) * diff
        self.q_prev = q.copy()
        return self.v.copy()


class ForceSensor(Encoder):
    """Force / torque sensor: quantize(F + noise, resolution) (seed 004: ATI Nano 17,
    resolution 0.02 N); same as :class:`Encoder` with N (or N·m) for rad."""


class Sensors:
    """What the controller sees, built from the plant's true outputs.

    encoder : Encoder for 'q' (None: exact). velocity : VelocityEstimator for 'qd' from the
    measured q (None: the true velocity). extra : {name: ForceSensor-like} for named outputs
    ('force', 'tau_sensor', ...); outputs without a sensor pass through exactly.
    """

    def __init__(self, *, encoder=None, velocity=None, extra=None):
        self.encoder, self.velocity, self.extra = encoder, velocity, dict(extra or {})

    def reset(self, rng) -> None:
        for s in [self.encoder, self.velocity, *self.extra.values()]:
            if s is not None:
                s.reset(rng)

    def measure(self, out: dict, T: float):
        q = out["q"] if self.encoder is None else self.encoder.read(out["q"])
        qd = out["qd"] if self.velocity is None else self.velocity.estimate(q, T)
        extra = {}
        for name, val in out.items():
            if name in ("q", "qd"):
                continue
            s = self.extra.get(name)
            extra[name] = np.array(val, dtype=float) if s is None else s.read(val)
        return np.array(q, dtype=float), np.array(qd, dtype=float), extra
