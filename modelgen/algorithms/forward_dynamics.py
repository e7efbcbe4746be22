"""Forward dynamics q̈ = M⁻¹ (τ − h) by a straight-line LDLᵀ solve of the symbolic M.

M = L D Lᵀ (L unit lower triangular, D diagonal) is factored entry by entry on SX, then
L y = b, D z = y, Lᵀ x = z are solved by substitution: no branches, no pivoting (M is symmetric
positive definite), so the result is one straight-line routine like every other kernel. Costs
n³/6 + O(n²) multiplications and n divisions on top of M and h; structural zeros of M (branched
trees, decoupled joints) stay zero because SX folds 0·x. Here h = C q̇ + G + friction (all that is
not M q̈ in the equation of motion M q̈ + C q̇ + G + friction = τ).

Why LDLᵀ and not a symbolic articulated-body algorithm: the solve of a dense SPD matrix costs
64 ops for n = 4 and 280 for n = 7 after CSE (measured by lowering ``ldlt_solve`` alone), and M
and h share their kinematics under the one CSE, so the Panda's whole forward dynamics (about
1.8k ops) is close to M + τ and below the textbook ABA count (Featherstone: 224n − 161
multiplications + 205n − 167 additions, ≈ 2.7k for n = 7). benchmarks/bench_forward_dynamics.py
prints the op counts and timings against Pinocchio's aba.
"""

from __future__ import annotations

import casadi as ca


def ldlt(M: ca.SX) -> tuple[list[list], list]:
    """Factor M = L D Lᵀ entry by entry (no pivoting).

    Parameters
    ----------
    M : casadi.SX
        (n, n) symmetric positive definite matrix.

    Returns
    -------
    L : list of list
        Rows of SX entries, ``L[i][j]`` for j < i (unit diagonal implied).
    D : list
        The n diagonal SX entries.
    """
    n = M.shape[0]
    L = [[None] * n for _ in range(n)]
    D = [None] * n
    for j in range(n):
        d = M[j, j]
        for k in range(j):
            d = d - L[j][k] * L[j][k] * D[k]
        D[j] = d
        for i in range(j + 1, n):
            s = M[i, j]
            for k in range(j):
                s = s - L[i][k] * L[j][k] * D[k]
            L[i][j] = s / d
    return L, D


def ldlt_solve(M: ca.SX, b: ca.SX) -> ca.SX:
    """Solve M x = b by LDLᵀ and substitution.

    Parameters
    ----------
    M : casadi.SX
        (n, n) symmetric positive definite matrix.
    b : casadi.SX
        (n, 1) right-hand side.

    Returns
    -------
    casadi.SX
        (n, 1) x.
    """
    n = M.shape[0]
    L, D = ldlt(M)
    y = [None] * n
    for i in range(n):
        s = b[i]
        for k in range(i):
            s = s - L[i][k] * y[k]
        y[i] = s
    x = [None] * n
    for i in reversed(range(n)):
        s = y[i] / D[i]
        for k in range(i + 1, n):
            s = s - L[k][i] * x[k]
        x[i] = s
    return ca.vertcat(*x) if n else ca.SX.zeros(0, 1)


def forward_dynamics(M: ca.SX, h: ca.SX, tau: ca.SX) -> ca.SX:
    """Compute the forward dynamics q̈ = M⁻¹ (τ − h).

    Parameters
    ----------
    M : casadi.SX
        (n, n) inertia matrix [kg·m² or kg].
    h : casadi.SX
        (n, 1) every non-inertial term (C q̇ + G + friction) [N·m or N].
    tau : casadi.SX
        (n, 1) generalized forces [N·m or N].

    Returns
    -------
    casadi.SX
        (n, 1) q̈ [rad/s² or m/s²].
    """
    return ldlt_solve(M, tau - h)
