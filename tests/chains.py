"""Random valid chains for property tests: a hypothesis strategy that writes a YAML spec.

``random_chain_spec(draw)`` returns (yaml_text, name). Chains have 1–7 joints (revolute or
prismatic, random unit axes), random origins (xyz, rpy), optional fixed joints, random
positive-definite inertias that satisfy the triangle inequality, random COMs and friction.
"""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st


def _unit(rng) -> list[float]:
    if rng.random() < 0.4:  # axis-aligned axes are the common case in real robots
        v = np.zeros(3)
        v[rng.integers(3)] = rng.choice([-1.0, 1.0])
        return v.tolist()
    v = rng.normal(size=3)
    return (v / np.linalg.norm(v)).tolist()


def _inertia(rng) -> dict:
    """Principal moments from a random box (always physical), rotated randomly."""
    m = float(rng.uniform(0.1, 2.0))
    a, b, c = rng.uniform(0.02, 0.3, 3)
    d = m / 12 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    I = q @ np.diag(d) @ q.T
    return {
        "mass": m,
        "com": rng.uniform(-0.2, 0.2, 3).round(6).tolist(),
        "inertia": {
            "ixx": float(I[0, 0]),
            "iyy": float(I[1, 1]),
            "izz": float(I[2, 2]),
            "ixy": float(I[0, 1]),
            "ixz": float(I[0, 2]),
            "iyz": float(I[1, 2]),
        },
    }


def chain_yaml(seed: int, n_joints: int, with_fixed: bool = True, name: str = "chain") -> str:
    rng = np.random.default_rng(seed)
    lines = [f"name: {name}", "joints:"]
    k = 0
    for i in range(n_joints):
        if with_fixed and rng.random() < 0.2:
            lines += [
                f"  - name: f{i}",
                "    type: fixed",
                f"    origin: {{xyz: {rng.uniform(-0.3, 0.3, 3).round(6).tolist()}, "
                f"rpy: {rng.uniform(-3, 3, 3).round(6).tolist()}}}",
                f"    inertial: {_inertia(rng)}",
            ]
        jtype = "prismatic" if rng.random() < 0.25 else "revolute"
        lines += [
            f"  - name: j{k}",
            f"    type: {jtype}",
            f"    axis: {_unit(rng)}",
            f"    origin: {{xyz: {rng.uniform(-0.3, 0.3, 3).round(6).tolist()}, "
            f"rpy: {rng.uniform(-3, 3, 3).round(6).tolist()}}}",
            f"    inertial: {_inertia(rng)}",
            f"    friction: {{viscous: {rng.uniform(0, 0.1):.4f}, coulomb: {rng.uniform(0, 0.1):.4f}}}",
        ]
        k += 1
    lines += [
        "frames:",
        f"  - {{name: tip, parent: j{k - 1}_link, xyz: {rng.uniform(-0.2, 0.2, 3).round(6).tolist()}}}",
    ]
    return "\n".join(lines) + "\n"


@st.composite
def random_chain_spec(draw, min_joints: int = 1, max_joints: int = 7):
    """Strategy: (yaml_text, n_joints) of a random valid chain."""
    n = draw(st.integers(min_joints, max_joints))
    seed = draw(st.integers(0, 2**31 - 1))
    return chain_yaml(seed, n), n
