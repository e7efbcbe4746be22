"""Sensors: encoder quantization, velocity estimation, force/torque resolution and noise.

Every sensor is seeded through the simulator's ``numpy.random.Generator`` (one per run,
``Simulator(seed=...)``), so the same seed gives the same log. A sensor with all options at
their defaults is ideal (passes the true value through).
"""

from __future__ import annotations

import numpy as np


def quantize(x, resolution):
    """Round to the sensor's resolution (a mid-tread quantizer).

    Parameters
    ----------
    x : array_like
        True value (any shape and unit).
    resolution : float
        Step of the quantizer in the unit of x; 0 passes x unchanged.

    Returns
    -------
    array_like
        round(x / resolution) · resolution, or x.
    """
    return x if not resolution else np.round(np.asarray(x) / resolution) * resolution


class Encoder:
    """Position sensor: q_meas = quantize(q + noise, resolution) [rad].

    Parameters
    ----------
    resolution : float
        rad per count, ≥ 0 (seed 004: 0.2° = 0.00349 rad); 0 is exact.
    noise_std : float
        Standard deviation of the Gaussian noise [rad], ≥ 0.
    """

    def __init__(self, *, resolution=0.0, noise_std=0.0):
        if resolution < 0 or noise_std < 0:
            raise ValueError(f"{type(self).__name__} resolution={resolution!r}, noise_std={noise_std!r}: must be >= 0")
        self.resolution, self.noise_std = float(resolution), float(noise_std)

    def reset(self, rng) -> None:
        """Take the run's random generator (noise is drawn from it).

        Parameters
        ----------
        rng : numpy.random.Generator
            The simulator's generator for this run.
        """
        self.rng = rng

    def read(self, q):
        """Return the measured value.

        Parameters
        ----------
        q : array_like
            True value, any shape.

        Returns
        -------
        numpy.ndarray
            quantize(q + noise, resolution), same shape.
        """
        if self.noise_std:
            q = q + self.rng.normal(0.0, self.noise_std, np.shape(q))
        return quantize(q, self.resolution)


class VelocityEstimator:
    """Filtered backward difference of the measured position.

    v_k = α v_{k−1} + (1 − α)(q_k − q_{k−1}) / T,   α = exp(−2π f_c T): a first-order low-pass
    at cutoff f_c [Hz] on the difference (plain difference without a cutoff). T is the control
    period; the first sample returns zero velocity.

    Parameters
    ----------
    cutoff : float or None
        f_c [Hz], > 0; None for the plain difference.
    """

    def __init__(self, *, cutoff=None):
        if cutoff is not None and not cutoff > 0:
            raise ValueError(f"VelocityEstimator cutoff={cutoff!r}: must be > 0 Hz (or None)")
        self.cutoff = cutoff

    def reset(self, rng=None) -> None:
        """Forget the previous sample.

        Parameters
        ----------
        rng : numpy.random.Generator or None
            Unused (the estimator is deterministic); accepted like every sensor's reset.
        """
        self.q_prev, self.v = None, None

    def estimate(self, q, T):
        """Return the velocity estimate from the new position sample.

        Parameters
        ----------
        q : array_like
            Measured position (n,) [rad].
        T : float
            Control period [s].

        Returns
        -------
        numpy.ndarray
            v_k (n,) [rad/s] (zeros at the first sample).
        """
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
    """Force / torque sensor: quantize(F + noise, resolution).

    Same as :class:`Encoder` with N (or N·m) for rad (seed 004: ATI Nano 17, resolution 0.02 N).

    Parameters
    ----------
    resolution : float
        N (or N·m) per count, ≥ 0; 0 is exact.
    noise_std : float
        Standard deviation of the Gaussian noise [N or N·m], ≥ 0.
    """


class Sensors:
    """What the controller sees, built from the plant's true outputs.

    Parameters
    ----------
    encoder : Encoder or None
        Sensor for 'q' (None: exact).
    velocity : VelocityEstimator or None
        Estimator for 'qd' from the measured q (None: the true velocity).
    extra : dict or None
        {name: ForceSensor-like} for named outputs ('force', 'tau_sensor', ...); outputs
        without a sensor pass through exactly.
    """

    def __init__(self, *, encoder=None, velocity=None, extra=None):
        self.encoder, self.velocity, self.extra = encoder, velocity, dict(extra or {})

    def reset(self, rng) -> None:
        """Reset every sensor with the run's random generator.

        Parameters
        ----------
        rng : numpy.random.Generator
            The simulator's generator for this run.
        """
        for s in [self.encoder, self.velocity, *self.extra.values()]:
            if s is not None:
                s.reset(rng)

    def measure(self, out: dict, T: float):
        """Return what the controller sees of the plant outputs.

        Parameters
        ----------
        out : dict
            The plant's true outputs ('q', 'qd' and named extras).
        T : float
            Control period [s] (velocity estimation).

        Returns
        -------
        tuple
            (q, qd, extra): measured positions, velocity estimates (numpy arrays) and the dict of
            the other measured outputs.
        """
        q = out["q"] if self.encoder is None else self.encoder.read(out["q"])
        qd = out["qd"] if self.velocity is None else self.velocity.estimate(q, T)
        extra = {}
        for name, val in out.items():
            if name in ("q", "qd"):
                continue
            s = self.extra.get(name)
            extra[name] = np.array(val, dtype=float) if s is None else s.read(val)
        return np.array(q, dtype=float), np.array(qd, dtype=float), extra
