"""Base (identifiable) parameters of a regressor: θ_base = θ_indep + K θ_dep, Y_base = Y[:, indep].

Y(x; g) θ with Y depending on the state x and on geometric parameters g. Over random states the
stacked W = [Y(x_1); …; Y(x_N)] (N·n × ncol) has rank r. Independent columns are chosen left to
right (a column is kept when it is not in the span of the kept ones), which keeps parent-link
parameters and groups child-link parameters into them (the classical grouping of Gautier &
Khalil); the dependent ones satisfy W_dep = W_indep K, so Y θ = Y_indep (θ_indep + K θ_dep).

K depends on g. Its entries are polynomials of degree ≤ 2 in the lengths that enter the
kinematics (an inertia moved by p picks up m·p and m·p·pᵀ), so K(g) is fitted on that monomial
basis from K at several g, with coefficients snapped to simple fractions, and checked at fresh g;
when the check fails, K is the constant K(g0) and the result says so (``exact_in_p`` False).
Everything is seeded: the same inputs give the same K, bit for bit.

Columns that are zero to round-off (terms that cancel in exact arithmetic but not in the expression
graph) are decided before any column is scaled to unit norm (:func:`zero_columns`): scaled, they
would be full-rank noise, kept as base parameters that no motion excites. They are dependent, with
K = 0.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from modelgen.symbolic import rational

TOL_DEPENDENT = 1e-8  # residual (unit-norm column) below which a column is in the span of the kept ones
RANK_RTOL = 1e-10  # singular values below RANK_RTOL·s_max (unit-norm columns) are round-off
ZERO_RTOL = 1e-12  # a column with norm ≤ ZERO_RTOL × the largest column norm is zero (round-off)
WEAK_RTOL = 1e-6  # columns below WEAK_RTOL × the largest norm join the greedy basis after the others


def numerical_rank(W: np.ndarray) -> int:
    """Return the rank of W with unit-norm columns, cutting singular values below RANK_RTOL·s_max.

    NumPy's default cut (s_max·max(m, n)·eps) counts round-off of structurally dependent columns
    as rank on tall regressors (seen on a kinova chain: s = 0.21 then 5.9e-14). Columns that are
    zero to round-off (:func:`zero_columns`) count as zero: scaled to unit norm they would be noise
    of full rank.

    Parameters
    ----------
    W : numpy.ndarray
        (rows, ncol) stacked regressor.

    Returns
    -------
    int
        The numerical rank.
    """
    s = np.linalg.svd(_normalized(W), compute_uv=False)
    return int(np.sum(s > RANK_RTOL * s[0])) if s.size and s[0] > 0 else 0


def zero_columns(W: np.ndarray) -> np.ndarray:
    """Find the columns of W that are zero to round-off: norm ≤ ZERO_RTOL × the largest one.

    A parameter that no motion excites can still have a column of round-off: its terms cancel in
    exact arithmetic but not in the expression graph (Panda's link 2 first moment along its own
    axis, which is perpendicular to the vertical joint 1: 1e-17 of the largest column). Such columns
    sit at ≤ 1e-15; the smallest genuine ones on the example-robot-data arms are ≥ 1e-7 (kinova's
    link-2 mass, 1.6 mm off the vertical joint 1; so100's first moments reached only through its
    3.14158 and 1.57079 prints of right angles, 2e-6).

    Parameters
    ----------
    W : numpy.ndarray
        (rows, ncol) stacked regressor.

    Returns
    -------
    numpy.ndarray
        (ncol,) boolean mask.
    """
    norms = np.linalg.norm(W, axis=0)
    return norms <= ZERO_RTOL * norms.max() if norms.size else np.zeros(0, dtype=bool)


@dataclass(frozen=True)
class BaseParameters:
    """Base parameters θ_base = θ[indep] + K(g) θ[dep] of a regressor.

    Parameters
    ----------
    indep, dep : tuple of int
        Independent and dependent column indices.
    monomials : tuple of tuple of int
        Exponent tuples over ``g`` (len(g) each; () the constant).
    coef : tuple of numpy.ndarray
        ``coef[m]``: (len(indep), len(dep)) coefficients of monomial m, K(g) = Σ coef[m]·g^m.
    exact_in_p : bool
        False when K is the constant K(g0) (the polynomial fit failed its check).
    """

    indep: tuple[int, ...]
    dep: tuple[int, ...]
    monomials: tuple[tuple[int, ...], ...]
    coef: tuple[np.ndarray, ...]
    exact_in_p: bool

    def K(self, g) -> np.ndarray:
        """Evaluate K(g) = Σ coef[m]·g^m.

        Parameters
        ----------
        g : array_like
            Geometric parameter values (len of each monomial).

        Returns
        -------
        numpy.ndarray
            (len(indep), len(dep)) K.
        """
        g = np.asarray(g, dtype=float)
        out = np.zeros((len(self.indep), len(self.dep)))
        for mono, c in zip(self.monomials, self.coef):
            out += c * float(np.prod(g ** np.array(mono))) if mono else c
        return out


def independent_columns(W: np.ndarray, tol: float = TOL_DEPENDENT) -> list[int]:
    """Choose a left-to-right greedy column basis of W (relative residual > tol keeps a column).

    Weakly excited columns (norm below WEAK_RTOL × the largest) are offered last: kept before the
    columns they nearly duplicate, they would carry those in K with huge coefficients that amplify
    their round-off (a joint axis 1.9e-4 off a link axis: Ixx at 4e-8 standing for Iyy and Izz,
    K ~ 3e7).

    Parameters
    ----------
    W : numpy.ndarray
        (rows, ncol) stacked regressor.
    tol : float, optional
        Residual of a unit-norm column below which it is in the span of the kept ones.

    Returns
    -------
    list of int
        The kept columns, in column order.
    """
    norms = np.linalg.norm(W, axis=0)
    weak = norms < WEAK_RTOL * norms.max() if norms.size else np.zeros(0, dtype=bool)
    W = _normalized(W)
    keep: list[int] = []
    Q = np.zeros((W.shape[0], 0))
    for j in [j for j in range(W.shape[1]) if not weak[j]] + [j for j in range(W.shape[1]) if weak[j]]:
        c = W[:, j]
        if not c.any():
            continue
        r = c - Q @ (Q.T @ c)
        r = r - Q @ (Q.T @ r)  # re-orthogonalize (classical Gram–Schmidt twice)
        if np.linalg.norm(r) > tol:
            keep.append(j)
            Q = np.column_stack([Q, r / np.linalg.norm(r)])
    return sorted(keep)


def _normalized(W: np.ndarray) -> np.ndarray:
    """Columns scaled to unit norm, round-off columns set to zero: ranks do not depend on units."""
    norms = np.linalg.norm(W, axis=0)
    zero = zero_columns(W)
    return np.where(zero, 0.0, W / np.where(zero, 1.0, norms))


def _solve_K(W: np.ndarray, indep: list[int], dep: list[int]) -> np.ndarray:
    """W_dep = W_indep K in least squares; a round-off column of W_dep gets K = 0 exactly."""
    rhs = np.where(zero_columns(W)[dep], 0.0, W[:, dep])
    K, *_ = np.linalg.lstsq(W[:, indep], rhs, rcond=None)
    return K


def snap(x: float, max_den: int = 100, rel: float = 1e-9) -> float:
    """Round a coefficient to a simple fraction, else to 15 significant digits.

    Parameters
    ----------
    x : float
        A coefficient of K.
    max_den : int, optional
        Largest denominator q of the fraction p/q.
    rel : float, optional
        Relative distance (to max(1, |x|)) within which x is that fraction.

    Returns
    -------
    float
        0.0 below 1e-12, the fraction when within ``rel``, else x to 15 digits (12 digits cost
        5e-10 relative torque error on badly conditioned random chains); see
        :func:`modelgen.symbolic.rational`.
    """
    return float(rational(x, max_den=max_den, rel=rel, zero=1e-12, digits=15))


def base_parameters(stacked, ncol: int, g0: np.ndarray, seed: int = 0) -> BaseParameters:
    """Find the base parameters of a regressor (module docstring; Gautier & Khalil's grouping).

    Parameters
    ----------
    stacked : callable
        ``stacked(g)`` returns W (N·n × ncol) at geometric parameters g over a fixed set of states.
    ncol : int
        Number of regressor columns.
    g0 : numpy.ndarray
        Nominal geometric parameters.
    seed : int, optional
        Seed of the sampled g.

    Returns
    -------
    BaseParameters
        Independent and dependent columns and K(g).
    """
    g0 = np.asarray(g0, dtype=float)
    W0 = stacked(g0)
    rank = numerical_rank(W0)
    for tol in (TOL_DEPENDENT, 1e-9, 1e-10, 1e-11, 1e-12):  # badly conditioned chains need a finer cut
        indep = independent_columns(W0, tol)
        if len(indep) == rank:
            break
    if len(indep) != rank:
        raise ValueError(
            f"base parameters: greedy basis has {len(indep)} columns, numerical rank is {rank}; "
            "the regressor is badly conditioned over the sampled states"
        )
    dep = [j for j in range(ncol) if j not in indep]
    K0 = _solve_K(W0, indep, dep)
    ng = len(g0)
    if ng == 0 or not dep:
        return BaseParameters(tuple(indep), tuple(dep), ((),), (_snap_all(K0),), True)
    monos = (
        [()]
        + [
            tuple(int(i == a) + int(i == b) for i in range(ng))
            for a, b in itertools.combinations_with_replacement(range(ng), 2)
        ]
        + [tuple(int(i == a) for i in range(ng)) for a in range(ng)]
    )
    monos = sorted(set(monos), key=lambda m: (sum(m), tuple(-e for e in m)))
    rng = np.random.default_rng(seed)
    scale = np.where(np.abs(g0) > 0, np.abs(g0), 0.1)
    samples = [g0 + scale * rng.uniform(-0.5, 0.5, ng) for _ in range(len(monos) + 3)]
    fresh = [g0 + scale * rng.uniform(-0.5, 0.5, ng) for _ in range(2)]
    Ks = [_solve_K(stacked(g), indep, dep) for g in samples]
    A = np.array([[np.prod(g ** np.array(m)) if any(m) else 1.0 for m in monos] for g in samples])
    coef_flat, *_ = np.linalg.lstsq(A, np.array([K.ravel() for K in Ks]), rcond=None)
    coef = tuple(_snap_all(c.reshape(K0.shape)) for c in coef_flat)
    fit = BaseParameters(tuple(indep), tuple(dep), tuple(m if any(m) else () for m in monos), coef, True)
    ok = all(np.allclose(fit.K(g), _solve_K(stacked(g), indep, dep), rtol=1e-7, atol=1e-9) for g in fresh + [g0])
    if not ok:
        return BaseParameters(tuple(indep), tuple(dep), ((),), (_snap_all(K0),), False)
    used = [k for k, c in enumerate(coef) if np.any(c != 0.0)] or [0]
    return BaseParameters(
        tuple(indep), tuple(dep), tuple(fit.monomials[k] for k in used), tuple(coef[k] for k in used), True
    )


def _snap_all(a: np.ndarray) -> np.ndarray:
    return np.vectorize(snap, otypes=[float])(a) if a.size else a
