"""Regressors (issue #3): Slotine–Li Y^d against M q̈_r + C q̇_r + G (Christoffel C) and Pinocchio's
rnea and computeJointTorqueRegressor; base parameters (same torque, full rank, count = rank), also
on real arm and hand URDFs (issue #13: no base column of round-off); kinematic regressor against the
Jacobian and its linearity error; gravity regressor and the seed-001 least-squares mass
identification."""

from __future__ import annotations

import importlib
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from chains import random_chain_spec
from conftest import build_and_import
from hypothesis import HealthCheck, given, settings

from modelgen.algorithms.base_parameters import numerical_rank
from modelgen.crosscheck.pinocchio_model import reference_model
from modelgen.errors import SpecError
from modelgen.spec.load import load_spec

SHIPPED = [
    "seed000_finger",
    "seed001_elastic_finger",
    "seed003_planar_arm",
    "seed004_tendon_finger",
    "panda",
    "ur5",
    "finger_edu",
]
SETTINGS = settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
RTOL = 1e-10
ROOT = Path(__file__).resolve().parents[1]


def _sets(pkg):
    """(suffix, n, T) of each coordinate set of a package: q = T x + c."""
    out = [("", pkg.NQ, np.eye(pkg.NQ))]
    if hasattr(pkg, "NQ_REDUCED"):
        out.append(("_reduced", pkg.NQ_REDUCED, pkg.REDUCTION_MAP))
    if hasattr(pkg, "NQ_DRIVE"):
        T = pkg.REDUCTION_MAP if hasattr(pkg, "REDUCTION_MAP") else np.eye(pkg.NQ)
        out.append(("_drive", pkg.NQ_DRIVE, T @ np.linalg.inv(pkg.ACTUATION)))
    return out


def _friction(pkg, s, T, xd, xdr):
    """Tᵀ[b∘(T ẋ_r) + c∘sign(T ẋ)] (+ motor b_m∘ẋ_r + c_m∘sign(ẋ) in drive space)."""
    fp = pkg.friction_params()
    out = T.T @ (fp[:, 0] * (T @ xdr) + fp[:, 1] * np.sign(T @ xd))
    if s == "_drive" and hasattr(pkg, "motor_friction_params"):
        mp = pkg.motor_friction_params()
        out = out + mp[:, 0] * xdr + mp[:, 1] * np.sign(xd)
    return out


def _close(a, b, rtol=RTOL):
    assert np.max(np.abs(a - b)) <= rtol * max(1.0, np.max(np.abs(b))), (a, b)


def check_slotine_li(pkg, n_states=5, seed=0):
    rng = np.random.default_rng(seed)
    for s, n, T in _sets(pkg):
        Yd, th = getattr(pkg, f"Yd{s}"), getattr(pkg, f"theta_d{s}")()
        assert Yd(np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)).shape == (n, len(th))
        for _ in range(n_states):
            x, xd, xdr, xddr = rng.uniform(-np.pi, np.pi, (4, n))
            expect = (
                getattr(pkg, f"M{s}")(x) @ xddr
                + getattr(pkg, f"C{s}")(x, xd) @ xdr
                + getattr(pkg, f"G{s}")(x)
                + _friction(pkg, s, T, xd, xdr)
            )
            _close(Yd(x, xd, xdr, xddr) @ th, expect)
            _close(getattr(pkg, f"Yd_base{s}")(x, xd, xdr, xddr) @ getattr(pkg, f"theta_base{s}")(), expect)
            _close(getattr(pkg, f"Yg{s}")(x) @ getattr(pkg, f"theta_g{s}")(), getattr(pkg, f"G{s}")(x))


def check_pinocchio(pkg, spec, n_states=3, seed=1):
    """qdr = qd, qddr = qdd: Y^d θ^d = rnea (+ friction); rigid-body columns = Pinocchio's
    computeJointTorqueRegressor columns of the same joint (link frame = joint frame; fixed links
    are merged into their moving link by both)."""
    ref = reference_model(spec)
    m, d = ref.model, ref.model.createData()
    names = pkg.THETA_D_NAMES
    rng = np.random.default_rng(seed)
    n = pkg.NQ
    for _ in range(n_states):
        q, qd, qdd = rng.uniform(-np.pi, np.pi, (3, n))
        qp, vp, ap = ref.q_pin(q), ref.v_pin(qd), ref.v_pin(qdd)
        Y = pkg.Yd(q, qd, qd, qdd)
        tau = pin.rnea(m, d, qp, vp, ap)[ref.perm] + _friction(pkg, "", np.eye(n), qd, qd)
        _close(Y @ pkg.theta_d(), tau, 1e-9)
        Yp = np.reshape(pin.computeJointTorqueRegressor(m, d, qp, vp, ap), (m.nv, -1))[ref.perm]
        for joint in pkg.JOINT_NAMES:
            body = spec.joints[[j.name for j in spec.joints].index(joint)].child
            cols = [i for i, nm in enumerate(names) if nm.startswith(body + ".")]
            if not cols:  # a link without inertia: Pinocchio's columns multiply zero parameters
                continue
            jp = m.joints[m.getJointId(joint)].idx_v
            _close(Y[:, cols], Yp[:, 10 * jp : 10 * jp + 10], 1e-9)


def check_base_rank(pkg, n_states=200, seed=2):
    rng = np.random.default_rng(seed)
    for s, n, _ in _sets(pkg):
        X = rng.uniform(-np.pi, np.pi, (n_states, 4, n))
        W = np.concatenate(getattr(pkg, f"Yd{s}")(X[:, 0], X[:, 1], X[:, 2], X[:, 3]))
        Wb = np.concatenate(getattr(pkg, f"Yd_base{s}")(X[:, 0], X[:, 1], X[:, 2], X[:, 3]))
        rank = numerical_rank(W)
        assert Wb.shape[1] == rank, (s, Wb.shape, rank)
        assert numerical_rank(Wb) == Wb.shape[1]


# Fixed-base chains of example-robot-data (issue #13): (URDF, base, tip). Before the fix, the ones
# marked * had a base column of round-off (a parameter no motion excites, kept because a column of
# round-off scaled to unit norm looks independent) and one base parameter too many: panda, xarm7,
# z1, pr2 (link 2's first moment along its own axis, perpendicular to the vertical joint 1),
# kinova (link 1's mcx, mcy at 8e-14: joint 1's rpy 0 3.14159265359 0 tilts it by 2e-13), icub
# (5.55e-17 axis and rpy entries, and Yd_base θ_base was off by 1e-3).
URDF_CHAINS = {
    "panda": ("panda_description/urdf/panda.urdf", "panda_link0", "panda_hand_tcp"),  # *
    "kinova": ("kinova_description/robots/kinova.urdf", "base", "j2s6s200_end_effector"),  # *
    "xarm7": ("xarm_description/urdf/xarm7.urdf", "world", "link_eef"),  # *
    "z1": ("z1_description/urdf/z1.urdf", "world", "link06"),  # *
    "pr2_right_arm": ("pr2_description/urdf/pr2.urdf", "torso_lift_link", "r_gripper_tool_frame"),  # *
    "icub_left_arm": ("icub_description/robots/icub.urdf", "chest", "l_hand_dh_frame"),  # *
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "base_link", "tool0"),
    "talos_left_arm": ("talos_data/robots/talos_left_arm.urdf", "arm_left_1_link", "gripper_left_fingertip_1_link"),
    "allegro_index": ("allegro_hand_description/urdf/allegro_right_hand.urdf", "palm_link", "link_3.0_tip"),
    "so100": ("so_arm_description/urdf/so100.urdf", "base", "jaw"),  # 3.14158, 1.57079: genuine 2e-6 columns
    "double_pendulum": ("double_pendulum_description/urdf/double_pendulum.urdf", "base_link", "link2"),
}
ROUNDOFF = 1e-14  # column norms (relative to the largest) at or below: round-off
GENUINE = 1e-8  # at or above: a parameter that motion excites; nothing may fall in between


def check_base_is_a_base(pkg, n_states=200, seed=2):
    """(a) no Yd_base column is zero to round-off, (b) Yd_base has full column rank (unit-norm
    columns), (c) the base count is the numerical rank of Yd, (d) Yd_base θ_base = Yd θ_d =
    M q̈_r + C q̇_r + G (+ friction). Every decision has a margin: column norms are round-off or
    genuine with a gap, and the scaled singular values of Yd have a gap around the cut."""
    rng = np.random.default_rng(seed)
    n = pkg.NQ
    q, qd, qdr, qddr = np.moveaxis(rng.uniform(-np.pi, np.pi, (n_states, 4, n)), 1, 0)
    Y, Yb = pkg.Yd(q, qd, qdr, qddr), pkg.Yd_base(q, qd, qdr, qddr)
    W, Wb = np.concatenate(Y), np.concatenate(Yb)
    rel = np.linalg.norm(W, axis=0) / np.max(np.linalg.norm(W, axis=0))
    between = [(pkg.THETA_D_NAMES[k], f"{rel[k]:.1e}") for k in np.flatnonzero((rel > ROUNDOFF) & (rel < GENUINE))]
    assert not between, f"columns neither round-off nor excited: {between}"
    live = rel >= GENUINE
    s = np.linalg.svd(W[:, live] / np.linalg.norm(W[:, live], axis=0), compute_uv=False)
    s = s / s[0]
    rank = int(np.sum(s > 1e-9))
    assert s[rank - 1] > 1e-4 and (rank == s.size or s[rank] < 1e-11), s[max(rank - 3, 0) : rank + 3]
    rel_b = np.linalg.norm(Wb, axis=0) / np.max(np.linalg.norm(W, axis=0))
    dead = [(pkg.THETA_BASE_NAMES[k], f"{rel_b[k]:.1e}") for k in np.flatnonzero(rel_b < GENUINE)]
    assert not dead, f"base columns that no motion excites: {dead}"  # (a)
    sb = np.linalg.svd(Wb / np.linalg.norm(Wb, axis=0), compute_uv=False)
    assert sb[-1] > 1e-4 * sb[0], sb[-3:] / sb[0]  # (b)
    assert Wb.shape[1] == rank, (Wb.shape[1], rank)  # (c)
    expect = (
        np.einsum("kij,kj->ki", pkg.M(q), qddr)
        + np.einsum("kij,kj->ki", pkg.C(q, qd), qdr)
        + pkg.G(q)
        + np.array([_friction(pkg, "", np.eye(n), a, b) for a, b in zip(qd, qdr)])
    )
    _close(Y @ pkg.theta_d(), expect, 1e-9)
    _close(Yb @ pkg.theta_base(), expect, 1e-9)  # (d)


@pytest.mark.parametrize("name", URDF_CHAINS)
def test_urdf_base_parameters_are_a_base(name, tmp_path):
    """Built with the Pinocchio gate: snapping the URDF's right angles keeps it within 1e-9."""
    urdf, base, tip = URDF_CHAINS[name]
    spec = tmp_path / f"{name}.yaml"
    spec.write_text(f"name: {name}\nurdf: example-robot-data://{urdf}\nbase: {base}\ntip: {tip}\n")
    check_base_is_a_base(build_and_import(spec, tmp_path / "gen", verify=True))


def test_round_off_columns_are_zero():
    """A column of round-off is not rank (scaled to unit norm it would be noise of full rank) and
    gets K = 0; a small genuine column (1e-7 of the largest) is kept."""
    from modelgen.algorithms.base_parameters import base_parameters

    rng = np.random.default_rng(8)
    A = rng.normal(size=(60, 3))
    W = np.column_stack([A, 1e-17 * rng.normal(size=60), A[:, 0] + A[:, 1], 1e-7 * rng.normal(size=60)])
    assert numerical_rank(W) == 4
    bp = base_parameters(lambda g: W, W.shape[1], np.zeros(0))
    assert bp.indep == (0, 1, 2, 5) and bp.dep == (3, 4)
    np.testing.assert_array_equal(bp.K(np.zeros(0)), [[0.0, 1.0], [0.0, 1.0], [0.0, 0.0], [0.0, 0.0]])


def test_right_angles_are_snapped():
    """12-digit prints of π/2 and π are exact right angles in the kinematics; 1.5708 is kept."""
    import casadi as ca

    from modelgen.algorithms.spatial import rpy_rotation

    R = np.array(ca.DM(rpy_rotation([-1.57079632679, 0.0, 3.14159265359])))
    np.testing.assert_array_equal(R, [[-1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, -1.0, 0.0]])
    R = np.array(ca.DM(rpy_rotation([1.5708, 0.0, 0.0])))
    assert R[1, 1] == np.cos(1.5708) and R[1, 1] != 0.0


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_regressors(name):
    pkg = importlib.import_module(f"generated.{name}")
    check_slotine_li(pkg)
    check_base_rank(pkg)


@pytest.mark.parametrize("name", ["panda", "seed000_finger", "seed003_planar_arm"])
def test_shipped_against_pinocchio(name):
    pkg = importlib.import_module(f"generated.{name}")
    check_pinocchio(pkg, load_spec(ROOT / "specs" / f"{name}.yaml"))


@SETTINGS
@given(random_chain_spec())
def test_random_chain_regressors(build_spec, chain):
    text, _ = chain
    pkg, path = build_spec(text)
    check_slotine_li(pkg, n_states=3)
    check_pinocchio(pkg, load_spec(path), n_states=2)
    check_base_rank(pkg, n_states=200)


def test_regressor_is_independent_of_inertial_parameters():
    from generated import seed003_planar_arm as arm

    p = arm.P0.copy()
    p[[arm.PARAM_NAMES.index(k) for k in ("m1", "m2", "j1", "j2")]] = [2.0, 0.5, 1.0, 3.0]
    x = np.random.default_rng(3).uniform(-1, 1, (4, 2))
    np.testing.assert_array_equal(arm.Yd(*x, p=p), arm.Yd(*x))
    assert not np.allclose(arm.theta_d(p=p), arm.theta_d())


def test_planar_arm_base_parameters_are_the_papers_groups():
    """Seed 003: (m1+m2) r1² + j1 (plus the parallel-axis terms), (m1+m2) r1, m2 r2, ..."""
    import json

    import generated.seed003_planar_arm as arm

    man = json.loads((Path(arm.__file__).parent / "manifest.json").read_text())
    expr = man["regressors"]["joint"]["expressions"]
    assert expr["q1_link.mcx"]["parameters"] == "m1*r1 + m2*r1"
    assert expr["q2_link.mcx"]["parameters"] == "m2*r2"
    assert expr["q1_link.Izz"]["parameters"] == "j1 + m1*r1**2 + m2*r1**2"
    for p in (arm.P0, arm.PARAMETER_SETS["table2_robot2"]):  # exact in p, not only at P0
        x = np.random.default_rng(4).uniform(-1, 1, (4, 2))
        _close(arm.Yd_base(*x, p=p) @ arm.theta_base(p=p), arm.Yd(*x, p=p) @ arm.theta_d(p=p))


def test_kinematic_regressor_planar_arm():
    from generated import seed003_planar_arm as arm

    assert arm.THETA_K_NAMES == ("r1", "r2")
    rng = np.random.default_rng(5)
    for p in (arm.P0, arm.PARAMETER_SETS["table2_robot2"]):
        q, qd = rng.uniform(-np.pi, np.pi, (2, 2))
        Yk = arm.Yk(q, qd, p=p)
        _close(Yk @ arm.theta_k(p=p), arm.jacobian(q, p=p)[:3] @ qd)
        s1, c1, s12, c12 = np.sin(q[0]), np.cos(q[0]), np.sin(q.sum()), np.cos(q.sum())
        _close(Yk[:2], np.array([[-s1 * qd[0], -s12 * qd.sum()], [c1 * qd[0], c12 * qd.sum()]]))  # seed 003 eq. (4)


ANGLE_SPEC = """name: bad_kin
parameters: {r1: 0.3, a: 0.2}
joints:
  - {name: q1, type: revolute, axis: [0, 0, 1],
     inertial: {mass: 1.0, com: [0.1, 0, 0], inertia: {ixx: 0.01, iyy: 0.01, izz: 0.01}}}
  - {name: q2, type: revolute, axis: [0, 0, 1], origin: {xyz: [r1, 0, 0], rpy: [0, 0, a]},
     inertial: {mass: 1.0, com: [0.1, 0, 0], inertia: {ixx: 0.01, iyy: 0.01, izz: 0.01}}}
frames:
  - {name: tip, parent: q2_link, xyz: [r1, 0, 0]}
kinematic_parameters: [r1, a]
"""


def test_kinematic_parameter_angle_is_rejected(tmp_path):
    from modelgen.build import build
    from modelgen.derive import derive

    path = tmp_path / "bad.yaml"
    path.write_text(ANGLE_SPEC)
    with pytest.raises(
        SpecError,
        match=r"kinematic_parameters\[1\]=a: frame 'tip': the frame velocity is not "
        r"linear in this parameter",
    ):
        derive(load_spec(path))
    res = build([path], tmp_path / "out", verify=False, log=lambda m: None)
    assert "kinematic_parameters[1]=a" in res.failed["bad_kin"]
    path.write_text(ANGLE_SPEC.replace("[r1, a]", "[r1]").replace("xyz: [r1, 0, 0]}", "xyz: [0.1, 0, 0]}"))
    with pytest.raises(SpecError, match="no kinematic parameter scales"):
        derive(load_spec(path))


def test_gravity_least_squares_recovers_masses():
    """Seed 001: G(q) = Yg θ^g; with the COMs known (the paper's H(θ)(M ×) g), θ^g = B m and the
    masses follow from noisy G samples. m1 (COM on both base axes) has no gravity torque."""
    from generated import seed001_elastic_finger as ef

    names, th = ef.THETA_G_NAMES, ef.theta_g()
    links = sorted({nm.split(".")[0] for nm in names}, key=lambda l: names.index(l + ".m"))
    B = np.zeros((len(names), len(links)))
    for k, link in enumerate(links):
        i = names.index(link + ".m")
        B[i : i + 4, k] = th[i : i + 4] / th[i]  # [1, c_x, c_y, c_z]
    rng = np.random.default_rng(6)
    Q = rng.uniform(-1.5, 1.5, (60, ef.NQ))
    G = ef.G(Q)
    G_noisy = G + rng.normal(scale=1e-3 * np.sqrt(np.mean(G**2)), size=G.shape)
    A = np.concatenate(ef.Yg(Q) @ B)
    assert np.allclose(A[:, 0], 0.0)
    m_hat, *_ = np.linalg.lstsq(A[:, 1:], G_noisy.reshape(-1), rcond=None)
    m_true = np.array([th[names.index(l + ".m")] for l in links[1:]])
    assert np.all(np.abs(m_hat - m_true) <= 0.01 * m_true), (m_hat, m_true)
