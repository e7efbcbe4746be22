"""Fingertip contact: a spring–damper half-space with Coulomb friction and real sticking.

The environment surface is the plane through ``point`` with outward unit normal ``normal``
(pointing from the object into free space). For a fingertip at p with velocity ṗ (base
frame, m, m/s):

    penetration  δ = (point − p)·n           (contact while δ > 0)
    normal       F_n = max(0, k δ − d ṗ·n)   [N], along +n (pushes the finger out)
    tangential   F_t = −k_t (p − a)_t − d_t ṗ_t, limited to |F_t| ≤ μ F_n

where a is the *stick anchor*, the surface point where the fingertip stuck. Inside the friction
cone the tangential spring holds the fingertip at the anchor (sticking, up to the small
tangential spring deflection |F_t|/k_t); on the cone boundary the force is scaled onto the cone
and, at the end of the physics step, the anchor is dragged so that the spring carries exactly
μ F_n (sliding). ``force`` is the force of the environment on the finger; sensors report the
force of the finger on the object, −force.

Stiffness: the seed-004 objects span k = 400 N/m (foam orange) to 27 kN/m (ceramic mug).
"""

from __future__ import annotations

import numpy as np


class Contact:
    """Spring–damper half-space with stick/slip Coulomb friction at the fingertip.

    Parameters
    ----------
    point : array_like
        (3,) a point on the surface, base frame [m].
    normal : array_like
        (3,) outward normal (normalized here).
    stiffness : float
        Normal stiffness k [N/m], > 0.
    damping : float
        Normal damping d [N·s/m], ≥ 0.
    mu : float
        Coulomb friction coefficient, ≥ 0.
    tangential_stiffness : float or None
        k_t [N/m] of the stick spring (default k).
    tangential_damping : float or None
        d_t [N·s/m] of the stick spring (default d).
    """

    def __init__(
        self, *, point, normal, stiffness, damping=0.0, mu=0.5, tangential_stiffness=None, tangential_damping=None
    ):
        n = np.asarray(normal, dtype=float)
        if n.shape != (3,) or not np.linalg.norm(n) > 0:
            raise ValueError(f"contact normal={normal!r}: expected a nonzero 3-vector")
        self.n = n / np.linalg.norm(n)
        self.point = np.asarray(point, dtype=float).reshape(3)
        for name, v, pos in (("stiffness", stiffness, True), ("damping", damping, False), ("mu", mu, False)):
            if not np.isfinite(v) or (v <= 0 if pos else v < 0):
                raise ValueError(f"contact {name}={v!r}: must be {'> 0' if pos else '>= 0'}")
        self.k, self.d, self.mu = float(stiffness), float(damping), float(mu)
        self.k_t = float(stiffness if tangential_stiffness is None else tangential_stiffness)
        self.d_t = float(damping if tangential_damping is None else tangential_damping)
        self.P_t = np.eye(3) - np.outer(self.n, self.n)
        self.reset()

    def reset(self) -> None:
        """Forget the stick anchor (out of contact, not sliding)."""
        self.anchor = None  # (3,) stick point on the surface while in contact
        self.sliding = False

    def turn(self, R, center) -> None:
        """Move the surface with its object: rotate point, normal and stick anchor.

        Parameters
        ----------
        R : array_like
            (3, 3) rotation, base frame.
        center : array_like
            (3,) center of the rotation [m], base frame.
        """
        R, center = np.asarray(R, dtype=float), np.asarray(center, dtype=float)
        self.point = center + R @ (self.point - center)
        self.n = R @ self.n
        self.P_t = np.eye(3) - np.outer(self.n, self.n)
        if self.anchor is not None:
            self.anchor = center + R @ (self.anchor - center)

    def force(self, p, pd) -> np.ndarray:
        """Return the force of the environment on the fingertip.

        F = f_n n + f_t with f_n = max(0, k δ − d ṗ·n) for the depth δ = (point − p)·n > 0, and the
        stick spring f_t = −k_t P_t (p − anchor) − d_t P_t ṗ limited to μ f_n.

        Parameters
        ----------
        p : numpy.ndarray
            (3,) fingertip position [m], base frame.
        pd : numpy.ndarray
            (3,) fingertip velocity [m/s].

        Returns
        -------
        numpy.ndarray
            F (3,) [N], base axes (zero out of contact).
        """
        delta = (self.point - p) @ self.n
        if delta <= 0:
            return np.zeros(3)
        fn = max(0.0, self.k * delta - self.d * (pd @ self.n))
        vt = self.P_t @ pd
        a = p if self.anchor is None else self.anchor
        ft = -self.k_t * (self.P_t @ (p - a)) - self.d_t * vt
        lim = self.mu * fn
        nt = np.linalg.norm(ft)
        if nt > lim:
            ft = ft * (lim / nt)
        return fn * self.n + ft

    def stiffness_matrices(self, p):
        """Return the linearization the semi-implicit integrator treats implicitly.

        Parameters
        ----------
        p : numpy.ndarray
            (3,) fingertip position [m].

        Returns
        -------
        tuple or None
            (K, D) 3×3 [N/m, N·s/m] of the contact law at p, None out of contact.
        """
        if (self.point - p) @ self.n <= 0:
            return None
        nn = np.outer(self.n, self.n)
        return self.k * nn + self.k_t * self.P_t, self.d * nn + self.d_t * self.P_t

    def end_step(self, p, pd) -> None:
        """Update the stick anchor after a physics step.

        Parameters
        ----------
        p : numpy.ndarray
            (3,) fingertip position [m] after the step.
        pd : numpy.ndarray
            (3,) fingertip velocity [m/s] after the step.
        """
        delta = (self.point - p) @ self.n
        if delta <= 0:
            self.anchor, self.sliding = None, False
            return
        if self.anchor is None:
            self.anchor = p - (p - self.point) @ self.n * self.n  # projection onto the surface
            return
        fn = max(0.0, self.k * delta - self.d * (pd @ self.n))
        spring = -self.k_t * (self.P_t @ (p - self.anchor))
        lim = self.mu * fn
        ns = np.linalg.norm(spring)
        self.sliding = ns > lim
        if self.sliding:  # drag the anchor so the spring carries exactly μ F_n
            pt = p - (p - self.point) @ self.n * self.n
            self.anchor = pt + spring * (lim / ns) / self.k_t
