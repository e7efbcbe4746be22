"""Shipped models: textbook closed forms, batching and argument checks, URDF chains of
example-robot-data against Pinocchio's own URDF parser."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from generated import seed000_finger
from generated import seed003_planar_arm as arm
from modelgen.crosscheck.verify import failures, verify_package
from modelgen.spec.load import load_spec
from modelgen.spec.urdf import example_robot_data_dir


def textbook_arm(q, qd, r1, r2, m1, m2, j1, j2, g=9.81):
    """Planar 2-link arm, point masses at the link ends, inertia j_i about each COM, gravity −y."""
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    M = np.array(
        [
            [(m1 + m2) * r1**2 + m2 * r2**2 + 2 * m2 * r1 * r2 * c2 + j1 + j2, m2 * r2**2 + m2 * r1 * r2 * c2 + j2],
            [m2 * r2**2 + m2 * r1 * r2 * c2 + j2, m2 * r2**2 + j2],
        ]
    )
    h = m2 * r1 * r2 * s2
    C = np.array([[-h * qd[1], -h * (qd[0] + qd[1])], [h * qd[0], 0.0]])
    G = g * np.array([(m1 + m2) * r1 * np.cos(q[0]) + m2 * r2 * np.cos(q[0] + q[1]), m2 * r2 * np.cos(q[0] + q[1])])
    return M, C, G


@pytest.mark.parametrize("pset", ["default", "table2_robot2"])
def test_planar_arm_equals_textbook(pset):
    p = arm.P0 if pset == "default" else arm.PARAMETER_SETS[pset]
    values = dict(zip(arm.PARAM_NAMES, p))
    rng = np.random.default_rng(3)
    for _ in range(10):
        q, qd = rng.uniform(-3, 3, 2), rng.normal(size=2)
        M, C, G = textbook_arm(q, qd, **values)
        np.testing.assert_allclose(arm.M(q, p), M, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(arm.C(q, qd, p), C, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(arm.G(q, p), G, rtol=1e-13, atol=1e-13)
        tip = [
            values["r1"] * np.cos(q[0]) + values["r2"] * np.cos(q.sum()),
            values["r1"] * np.sin(q[0]) + values["r2"] * np.sin(q.sum()),
        ]
        np.testing.assert_allclose(arm.fk(q, p)[:2, 3], tip, atol=1e-14)


def test_batches_broadcast_and_match_single_calls():
    f = seed000_finger
    rng = np.random.default_rng(0)
    q, qd = rng.normal(size=(3, 5, f.NQ)), rng.normal(size=(3, 5, f.NQ))
    assert f.M(q).shape == (3, 5, 4, 4)
    assert f.C(q, qd).shape == (3, 5, 4, 4)
    assert f.jacobian(q, frame="middle_link").shape == (3, 5, 6, 4)
    assert f.tau(q, qd, qd).shape == (3, 5, 4)
    np.testing.assert_allclose(f.M(q)[1, 2], f.M(q[1, 2]), rtol=1e-15)
    np.testing.assert_allclose(f.C(q, qd)[2, 4], f.C(q[2, 4], qd[2, 4]), rtol=1e-15)
    p = np.tile(f.P0, (3, 5, 1))
    p[..., 0] *= 1.5  # a batch of parameter vectors broadcasts too
    np.testing.assert_allclose(f.M(q, p)[0, 0], f.M(q[0, 0], p[0, 0]), rtol=1e-15)


def test_argument_errors_are_clear():
    f = seed000_finger
    with pytest.raises(ValueError, match="q: expected last dimension 4, got 3"):
        f.M(np.zeros(3))
    with pytest.raises(ValueError, match="unknown frame 'tpi'.*known frames: .*tip"):
        f.fk(np.zeros(4), frame="tpi")


def test_nan_and_inf_propagate():
    f = seed000_finger
    q = np.array([np.nan, 0.0, np.inf, 0.0])
    with np.errstate(invalid="ignore"):
        M = f.M(q)
    assert np.isnan(M).any()


def test_drive_space_is_the_chain_rule_of_the_joint_model():
    f = seed000_finger
    rng = np.random.default_rng(5)
    x, xd = rng.normal(size=3), rng.normal(size=3)
    A = f.ACTUATION
    T = f.REDUCTION_MAP @ np.linalg.inv(A)
    q, qd = T @ (A @ x), T @ (A @ xd)
    theta = A @ x
    np.testing.assert_allclose(f.M_drive(theta), T.T @ f.M(q) @ T, rtol=1e-12)
    np.testing.assert_allclose(f.G_drive(theta), T.T @ f.G(q), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(f.C_drive(theta, A @ xd), T.T @ f.C(q, qd) @ T, rtol=1e-12, atol=1e-15)


def _deepest_chain(urdf: Path) -> tuple[str, str, int]:
    import xml.etree.ElementTree as ET

    root = ET.parse(urdf).getroot()
    parent = {j.find("child").get("link"): (j.find("parent").get("link"), j.get("type")) for j in root.findall("joint")}
    links = [l.get("name") for l in root.findall("link")]
    best = (None, 0)
    for link in links:
        depth, node = 0, link
        while node in parent:
            depth += parent[node][1] in ("revolute", "continuous", "prismatic")
            node = parent[node][0]
        if depth > best[1]:
            best = (link, depth)
    base = next(l for l in links if l not in parent)
    return base, best[0], best[1]


URDFS = [
    "ur_description/urdf/ur10_robot.urdf",
    "kinova_description/robots/kinova.urdf",
    "double_pendulum_description/urdf/double_pendulum_continuous.urdf",
    "solo_description/robots/solo.urdf",
    "z1_description/urdf/z1.urdf",
    "so_arm_description/urdf/so101.urdf",
    "xarm_description/urdf/xarm7.urdf",
    "talos_data/robots/talos_reduced.urdf",
    "baxter_description/urdf/baxter.urdf",
    "allegro_hand_description/urdf/allegro_right_hand.urdf",
    "panda_description/urdf/panda.urdf",
]


@pytest.mark.parametrize("rel", URDFS)
def test_example_robot_data_chain(rel, build_spec):
    path = example_robot_data_dir() / rel
    if not path.is_file():
        pytest.skip(f"{rel} not shipped by this example-robot-data version")
    base, tip, depth = _deepest_chain(path)
    assert depth >= 2
    pkg, spec_path = build_spec(f"name: chain\nurdf: example-robot-data://{rel}\nbase: {base}\ntip: {tip}\n")
    errors = verify_package(pkg, load_spec(spec_path), n_states=3)
    assert errors and not failures(errors), failures(errors)


def test_urdf_chain_with_a_base_below_the_root(build_spec):
    """base ≠ URDF root: the model lives in the base link's frame (gravity rotated into it)."""
    text = (
        "name: mid\nurdf: example-robot-data://panda_description/urdf/panda.urdf\nbase: panda_link3\ntip: panda_link7\n"
    )
    pkg, spec_path = build_spec(text)
    assert pkg.NQ == 4 and pkg.JOINT_NAMES[0] == "panda_joint4"
    errors = verify_package(pkg, load_spec(spec_path), n_states=3)
    assert errors and not failures(errors), errors
