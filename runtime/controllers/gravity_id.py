"""Gravity identification and quasi-static gravity compensation (seed 001, "Optimized Gravity
Compensation").

Least squares (seed 001): G(θ) = H(θ)(M ×) g with H the COM geometry and M the link masses;
from N static poses with measured torques Ḡ(θ_i):

    M̂ = argmin_M ½ Σ_i ‖H(θ_i) M − Ḡ(θ_i)‖²,

H(θ) (n, k) the mass regressor: with the COMs known (the paper's assumption), G is linear in the
masses and column j is G(θ) with mass j set to 1 and every other mass 0 (:func:`mass_regressor`,
from the generated G, or from the gravity regressor Y_g with θ_g = [m, m c] per link:
H_j = Y_g[:, m_j] + Y_g[:, m c_j] c_j). Masses whose column vanishes at every pose (a link whose
COM lies on its joint axis chain, e.g. the seed-001 yaw link) are not identifiable and are
reported as NaN.

Quasi-static compensation (seed 001): the link position behind a loaded elastic joint,

    φ̂_{n+1} = θ − K⁻¹ g(φ̂_n),  φ̂_0 = θ,

a fixed point iteration contracting while ‖K⁻¹ ∂g/∂φ‖ < 1 (for seed 001 about 1e-3, so each
iteration gains ~3 digits).
"""

from __future__ import annotations

import numpy as np


def quasi_static_link(theta, gravity, stiffness, iterations=4, tol=0.0):
    """Link positions φ̂ from motor positions θ by the fixed point φ̂ ← θ − K⁻¹ g(φ̂).

    Parameters
    ----------
    theta : array_like
        (n,) motor positions [rad].
    gravity : callable
        φ -> g (n,) [N·m] (e.g. model.G_drive).
    stiffness : array_like
        K (n,) [N·m/rad].
    iterations : int
        Maximum number of iterations.
    tol : float
        Stop when a step is ≤ tol [rad].

    Returns
    -------
    tuple
        (φ̂ (n,) [rad], steps) with steps[i] = ‖φ̂_{i+1} − φ̂_i‖_∞ [rad].
    """
    th = np.asarray(theta, dtype=float)
    K = np.asarray(stiffness, dtype=float)
    phi, steps = th.copy(), []
    for _ in range(int(iterations)):
        new = th - gravity(phi) / K
        steps.append(float(np.max(np.abs(new - phi))))
        phi = new
        if steps[-1] <= tol:
            break
    return phi, steps


def mass_regressor(G, q, p, mass_index):
    """Mass regressor H(q): column j = G(q, p with mass j = 1 and the other listed masses 0).

    Exact because G is linear in the masses when the COM positions are fixed.

    Parameters
    ----------
    G : callable
        The generated gravity function G(q, p) (any coordinates).
    q : array_like
        Positions (n,) [rad].
    p : array_like
        Parameter vector.
    mass_index : list of int
        Indices of the k masses in p.

    Returns
    -------
    numpy.ndarray
        H (n, k) [N·m/kg].
    """
    p = np.array(p, dtype=float)
    cols = []
    for j in mass_index:
        pj = p.copy()
        pj[list(mass_index)] = 0.0
        pj[j] = 1.0
        cols.append(np.asarray(G(q, pj), dtype=float))
    return np.stack(cols, axis=-1)


def mass_regressor_from_Yg(Yg, coms):
    """Mass regressor from the gravity regressor: H_j = Y_g[:, 4j] + Y_g[:, 4j+1:4j+4] c_j.

    Parameters
    ----------
    Yg : array_like
        (n, 4k) gravity regressor with θ_g = [m, m c_x, m c_y, m c_z] per link.
    coms : array_like
        (k, 3) known centres of mass [m].

    Returns
    -------
    numpy.ndarray
        H (n, k) [N·m/kg].
    """
    Yg = np.asarray(Yg, dtype=float)
    coms = np.asarray(coms, dtype=float)
    k = coms.shape[0]
    if Yg.shape[-1] != 4 * k:
        raise ValueError(f"Yg: expected {4 * k} columns (4 per link), got {Yg.shape[-1]}")
    return np.stack([Yg[..., 4 * j] + Yg[..., 4 * j + 1 : 4 * j + 4] @ coms[j] for j in range(k)], axis=-1)


def identify_masses(H_list, tau_list, rcond=1e-9):
    """Least-squares masses from N static poses (seed 001 gravity identification).

    Parameters
    ----------
    H_list : array_like
        (N, n, k) mass regressors [N·m/kg].
    tau_list : array_like
        (N, n) measured gravity torques [N·m].
    rcond : float
        Cut-off of the least-squares solve.

    Returns
    -------
    tuple
        (M̂ (k,) [kg], residual_rms [N·m], identifiable (k,) bool); unidentifiable masses
        (zero regressor column) are NaN.
    """
    H = np.asarray(H_list, dtype=float)
    tau = np.asarray(tau_list, dtype=float)
    if H.ndim != 3 or tau.shape != H.shape[:2]:
        raise ValueError(f"identify_masses: H (N, n, k) and tau (N, n) expected, got {H.shape} and {tau.shape}")
    A, b = H.reshape(-1, H.shape[2]), tau.reshape(-1)
    if A.shape[0] < A.shape[1]:
        raise ValueError(f"identify_masses: {A.shape[0]} equations for {A.shape[1]} masses; need more poses")
    ok = np.linalg.norm(A, axis=0) > 1e-12 * max(1.0, np.abs(A).max())
    m = np.full(A.shape[1], np.nan)
    sol, *_ = np.linalg.lstsq(A[:, ok], b, rcond=rcond)
    m[ok] = sol
    res = float(np.sqrt(np.mean((A[:, ok] @ sol - b) ** 2)))
    return m, res, ok
