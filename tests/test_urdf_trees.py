"""URDF trees (``tips:`` or the whole tree), the default frame ``tip``, joint limits (URDF
``<limit>`` and the hand-written ``limits:`` key) as package constants, the Pinocchio gate for
mimic joints (locked at an offset; couplings read independently of our reader) and torque
saturation in RigidPlant (issue #13)."""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import ROOT, build_and_import

from modelgen.crosscheck import pinocchio_model
from modelgen.crosscheck.verify import failures, verify_package
from modelgen.errors import SpecError
from modelgen.spec.load import load_spec
from modelgen.spec.urdf import example_robot_data_dir

ALLEGRO = "allegro_hand_description/urdf/allegro_right_hand.urdf"
FINGERTIPS = ["link_3.0_tip", "link_7.0_tip", "link_11.0_tip", "link_15.0_tip"]


def _allegro_yaml(extra: str) -> str:
    return f"name: allegro\nurdf: example-robot-data://{ALLEGRO}\n{extra}"


@pytest.fixture(scope="module")
def hand(tmp_path_factory):
    """The 16-joint Allegro hand with the four fingertips as tips, built once with the gate on."""
    folder = tmp_path_factory.mktemp("allegro")
    spec_path = folder / "allegro.yaml"
    spec_path.write_text(_allegro_yaml(f"tips: [{', '.join(FINGERTIPS)}]\n"))
    return build_and_import(spec_path, folder / "gen", verify=True), load_spec(spec_path), folder


def test_hand_with_four_tips_passes_the_gate(hand):
    pkg, spec, _ = hand
    assert pkg.NQ == 16 and spec.urdf_tips == tuple(FINGERTIPS)
    assert set(FINGERTIPS) | {"tip", "palm_link"} <= set(pkg.FRAMES)
    errors = verify_package(pkg, spec, n_states=2, seed=3)
    assert {f"jacobian:{t}" for t in FINGERTIPS} <= set(errors) and not failures(errors), failures(errors)


def test_hand_joints_are_in_depth_first_order_finger_by_finger(hand):
    """Each joint followed by its subtree, children in file order: q is finger by finger (Pinocchio,
    whose URDF parser sorts children by joint name, has another order: the gate maps it)."""
    pkg, _, _ = hand
    assert list(pkg.JOINT_NAMES) == [f"joint_{k}.0" for k in range(16)]


def test_default_frame_is_the_first_tip(hand):
    """fk, jacobian, jacobian_dot default to the first tip, whose Jacobian lives on its finger."""
    pkg, spec, _ = hand
    rng = np.random.default_rng(0)
    q, qd = rng.uniform(-0.5, 0.5, 16), rng.normal(size=16)
    first = FINGERTIPS[0]
    assert next(f for f in spec.frames if f.name == "tip").parent == first
    np.testing.assert_array_equal(pkg.fk(q), pkg.fk(q, frame=first))
    np.testing.assert_array_equal(pkg.jacobian(q), pkg.jacobian(q, frame=first))
    np.testing.assert_array_equal(pkg.jacobian_dot(q, qd), pkg.jacobian_dot(q, qd, frame=first))
    J = pkg.jacobian(q)
    column_norms = np.linalg.norm(J, axis=0)
    assert np.all(column_norms[:4] > 1e-3), column_norms  # joint_0.0 .. joint_3.0 move the first finger
    assert np.all(column_norms[4:] == 0.0), column_norms
    assert not np.allclose(pkg.fk(q)[:3, 3], pkg.fk(q, frame=FINGERTIPS[-1])[:3, 3])
    ref = pinocchio_model.reference_model(spec)
    data = ref.model.createData()
    pin.framesForwardKinematics(ref.model, data, ref.q_pin(q))
    np.testing.assert_allclose(pkg.fk(q), data.oMf[ref.model.getFrameId(first)].homogeneous, atol=1e-12)


def _urdf_limits(path: Path) -> dict[str, tuple[float, float, float, float]]:
    out = {}
    for j in ET.parse(path).getroot().findall("joint"):
        lim = j.find("limit")
        if j.get("type") == "revolute":
            out[j.get("name")] = tuple(float(lim.get(k)) for k in ("lower", "upper", "velocity", "effort"))
    return out


def test_hand_limits_are_the_urdf_limits(hand):
    pkg, _, folder = hand
    urdf = _urdf_limits(example_robot_data_dir() / ALLEGRO)
    expected = np.array([urdf[name] for name in pkg.JOINT_NAMES])
    for k, key in enumerate(("Q_MIN", "Q_MAX", "QD_MAX", "TAU_MAX")):
        got = getattr(pkg, key)
        np.testing.assert_array_equal(got, expected[:, k])
        assert not got.flags.writeable
    model = pin.buildModelFromUrdf(str(example_robot_data_dir() / ALLEGRO))  # Pinocchio's reading agrees
    idx = [model.joints[model.getJointId(name)].idx_q for name in pkg.JOINT_NAMES]
    for ours, theirs in (
        (pkg.Q_MIN, model.lowerPositionLimit),
        (pkg.Q_MAX, model.upperPositionLimit),
        (pkg.QD_MAX, model.velocityLimit),
        (pkg.TAU_MAX, model.effortLimit),
    ):
        np.testing.assert_array_equal(ours, np.asarray(theirs)[idx])
    man = json.loads((folder / "gen" / "allegro" / "manifest.json").read_text())
    assert man["limits"]["joint"]["names"] == list(pkg.JOINT_NAMES)
    assert man["limits"]["joint"]["q_max"] == list(expected[:, 1])
    assert not hasattr(pkg, "Q_MIN_REDUCED")


def test_no_tip_moves_the_whole_tree(tmp_path):
    """Neither tip nor tips: every joint below base moves; 'tip' is the deepest leaf (first in file order)."""
    (tmp_path / "whole.yaml").write_text(_allegro_yaml(""))
    spec = load_spec(tmp_path / "whole.yaml")
    assert len(spec.moving_joints) == 16 and spec.urdf_tips == ()
    assert next(f for f in spec.frames if f.name == "tip").parent == "link_3.0_tip"
    (tmp_path / "one.yaml").write_text(_allegro_yaml("tips: [link_11.0_tip]\n"))
    one = load_spec(tmp_path / "one.yaml")
    assert [j.name for j in one.moving_joints] == [f"joint_{k}.0" for k in (8, 9, 10, 11)]
    assert next(f for f in one.frames if f.name == "tip").parent == "link_11.0_tip"


TREE = """\
<robot name="tree">
  <link name="base"/>
  {links}
  <joint name="a1" type="revolute"><parent link="base"/><child link="la1"/>
    <origin xyz="0 0.05 0.1"/><axis xyz="0 1 0"/><limit effort="2" velocity="3" lower="-1" upper="1.5"/></joint>
  <joint name="a2" type="continuous"><parent link="la1"/><child link="la2"/>
    <origin xyz="0 0 0.2" rpy="0.1 0 0"/><axis xyz="1 0 0"/><limit effort="0" velocity="4"/></joint>
  <joint name="s" type="fixed"><parent link="la2"/><child link="sensor"/><origin xyz="0 0 0.05"/></joint>
  <joint name="b1" type="revolute"><parent link="base"/><child link="lb1"/>
    <origin xyz="0 -0.05 0.1"/><axis xyz="0 0 1"/><limit effort="1" velocity="1" lower="0" upper="0"/></joint>
  <joint name="b2" type="prismatic"><parent link="lb1"/><child link="lb2"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit effort="30" velocity="0.5" lower="-0.02" upper="0.04"/></joint>
  <joint name="b3" type="revolute"><parent link="lb2"/><child link="lb3"/>
    <origin xyz="0 0 0.1" rpy="0 0.3 0"/><axis xyz="0 1 0"/><limit effort="1" velocity="2" upper="2"/></joint>
</robot>
"""
LINK = (
    '<link name="{0}"><inertial><origin xyz="0.01 0 0.05"/><mass value="{1}"/>'
    '<inertia ixx="0.002" iyy="0.002" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>'
)


def _tree_urdf() -> str:
    return TREE.format(
        links="\n  ".join(
            LINK.format(n, m)
            for n, m in (("la1", 0.5), ("la2", 0.4), ("sensor", 0.1), ("lb1", 0.6), ("lb2", 0.3), ("lb3", 0.2))
        )
    )


def test_whole_small_tree_builds_passes_the_gate_and_reads_limits(tmp_path):
    (tmp_path / "tree.urdf").write_text(_tree_urdf())
    (tmp_path / "tree.yaml").write_text("name: tree\nurdf: tree.urdf\n")
    pkg = build_and_import(tmp_path / "tree.yaml", tmp_path / "gen", verify=True)
    spec = load_spec(tmp_path / "tree.yaml")
    assert list(pkg.JOINT_NAMES) == ["a1", "a2", "b1", "b2", "b3"]
    assert next(f for f in spec.frames if f.name == "tip").parent == "lb3"  # 3 moving joints beat 2
    np.testing.assert_array_equal(pkg.fk(np.full(5, 0.2)), pkg.fk(np.full(5, 0.2), frame="lb3"))
    inf = math.inf
    # a2 continuous: no position limit, effort 0 = none; b1 lower == upper = 0: none; b3 upper only
    np.testing.assert_array_equal(pkg.Q_MIN, [-1.0, -inf, -inf, -0.02, -inf])
    np.testing.assert_array_equal(pkg.Q_MAX, [1.5, inf, inf, 0.04, 2.0])
    np.testing.assert_array_equal(pkg.QD_MAX, [3.0, 4.0, 1.0, 0.5, 2.0])
    np.testing.assert_array_equal(pkg.TAU_MAX, [2.0, inf, 1.0, 30.0, 1.0])
    man = json.loads((tmp_path / "gen" / "tree" / "manifest.json").read_text())
    assert man["limits"]["joint"]["q_min"] == [-1.0, None, None, -0.02, None]


@pytest.mark.parametrize(
    "yaml, key, line, fragments",
    [
        ("tip: la2\ntips: [lb3]\n", "tips", 4, ["either 'tip'", "not both"]),
        ("tips: [lb3, la2, lb3]\n", "tips[2]", 3, ["listed twice"]),
        ("tips: []\n", "tips", 3, ["non-empty list"]),
        ("tips:\n  - lb3\n  - la9\n", "tips[1]", 5, ["no link 'la9'", "did you mean"]),
        ("base: la1\ntips: [la2, lb3]\n", "tips[1]", 4, ["not below base 'la1'"]),
        (
            "tip: lb3\nframes:\n  - {name: tip, parent: la2}\n",
            "frames[0].name",
            5,
            ["the frame 'tip' is the tip link 'lb3'"],
        ),
    ],
)
def test_tips_errors(tmp_path, yaml, key, line, fragments):
    (tmp_path / "tree.urdf").write_text(_tree_urdf())
    (tmp_path / "tree.yaml").write_text("name: tree\nurdf: tree.urdf\n" + yaml)
    with pytest.raises(SpecError) as info:
        load_spec(tmp_path / "tree.yaml")
    assert info.value.path == key and info.value.line == line, str(info.value)
    for fragment in fragments:
        assert fragment in str(info.value), str(info.value)


def test_a_link_named_tip_must_be_the_first_tip(tmp_path):
    (tmp_path / "tree.urdf").write_text(_tree_urdf().replace('"sensor"', '"tip"'))
    (tmp_path / "tree.yaml").write_text("name: tree\nurdf: tree.urdf\ntips: [lb3, tip]\n")
    with pytest.raises(SpecError, match="link named 'tip'"):
        load_spec(tmp_path / "tree.yaml")
    (tmp_path / "tree.yaml").write_text("name: tree\nurdf: tree.urdf\ntips: [tip, lb3]\n")
    spec = load_spec(tmp_path / "tree.yaml")
    assert spec.urdf_tip == "tip" and not any(f.name == "tip" for f in spec.frames)


@pytest.mark.parametrize(
    "old, new, where, fragment",
    [
        ('lower="-1" upper="1.5"', 'lower="1.6" upper="1.5"', "joint[name=a1].limit@lower", "above the upper"),
        ('effort="30"', 'effort="-30"', "joint[name=b2].limit@effort", ">= 0"),
        ('velocity="0.5"', 'velocity="-1e-3"', "joint[name=b2].limit@velocity", ">= 0"),
        ('upper="2"/>', 'upper="2e"/>', "joint[name=b3].limit@upper", "not a finite"),
    ],
)
def test_urdf_limit_errors_name_the_urdf_line(tmp_path, old, new, where, fragment):
    text = _tree_urdf()
    assert old in text
    text = text.replace(old, new, 1)
    (tmp_path / "tree.urdf").write_text(text)
    (tmp_path / "tree.yaml").write_text("name: tree\nurdf: tree.urdf\n")
    with pytest.raises(SpecError) as info:
        load_spec(tmp_path / "tree.yaml")
    assert info.value.path == where and fragment in str(info.value), str(info.value)
    assert info.value.line == next(i + 1 for i, ln in enumerate(text.splitlines()) if new in ln)


def test_panda_tip_is_the_hand_tcp():
    """specs/panda.yaml names tip: panda_hand_tcp; the frame 'tip' used to sit on panda_rightfinger."""
    spec = load_spec(ROOT / "specs" / "panda.yaml")
    assert [f.parent for f in spec.frames if f.name == "tip"] == ["panda_hand_tcp"]
    ref = pinocchio_model.reference_model(spec)
    data = ref.model.createData()
    pin.framesForwardKinematics(ref.model, data, ref.q_pin(np.zeros(7)))
    tip = (ref.X_root_base.inverse() * data.oMf[pinocchio_model.frame_id(ref, "tip")]).homogeneous
    tcp = (ref.X_root_base.inverse() * data.oMf[pinocchio_model.frame_id(ref, "panda_hand_tcp")]).homogeneous
    np.testing.assert_array_equal(tip, tcp)


HAND_WRITTEN = """\
name: limited
parameters: {l1: 0.3, m1: 1.0}
joints:
  - name: j1
    type: revolute
    axis: [0, 0, 1]
    limits: {lower: "-pi/2", upper: 2.0, velocity: 3, effort: 12.5}
    inertial: {mass: m1, com: ["l1/2", 0, 0], inertia: {ixx: 0.001, iyy: 0.01, izz: 0.01}}
  - name: j2
    type: revolute
    axis: [0, 1, 0]
    origin: {xyz: [l1, 0, 0]}
    limits: {upper: 1.0, effort: 4}
    inertial: {mass: 0.5, com: [0.1, 0, 0], inertia: {ixx: 0.001, iyy: 0.004, izz: 0.004}}
  - name: j3
    type: revolute
    axis: [0, 1, 0]
    origin: {xyz: [0.2, 0, 0]}
    limits: {lower: -0.5, upper: 0.9, velocity: 2}
    inertial: {mass: 0.2, com: [0.05, 0, 0], inertia: {ixx: 0.0005, iyy: 0.001, izz: 0.001}}
couplings:
  - {joint: j3, master: j2, ratio: 0.5, offset: 0.1}
actuation:
  joints: [j1, j2]
  matrix: [[1, 1], [-1, 1]]
  motors: [ma, mb]
  limits: [{effort: 5.0}, {velocity: 9, effort: 6.0}]
"""


@pytest.fixture(scope="module")
def limited(tmp_path_factory):
    folder = tmp_path_factory.mktemp("limited")
    (folder / "limited.yaml").write_text(HAND_WRITTEN)
    return build_and_import(folder / "limited.yaml", folder / "gen", verify=True), folder


def test_hand_written_limits_round_trip(limited):
    pkg, folder = limited
    inf = math.inf
    np.testing.assert_array_equal(pkg.Q_MIN, [-math.pi / 2, -inf, -0.5])
    np.testing.assert_array_equal(pkg.Q_MAX, [2.0, 1.0, 0.9])
    np.testing.assert_array_equal(pkg.QD_MAX, [3.0, inf, 2.0])
    np.testing.assert_array_equal(pkg.TAU_MAX, [12.5, 4.0, inf])
    # reduced x = (j1, j2), j3 = 0.5 j2 + 0.1 in [-0.5, 0.9] → j2 in [-1.2, 1.6], |j2'| <= 2 / 0.5
    np.testing.assert_allclose(pkg.Q_MIN_REDUCED, [-math.pi / 2, -1.2], rtol=0, atol=1e-15)
    np.testing.assert_allclose(pkg.Q_MAX_REDUCED, [2.0, 1.0], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(pkg.QD_MAX_REDUCED, [3.0, 4.0])
    np.testing.assert_array_equal(pkg.TAU_MAX_REDUCED, [12.5, 4.0])
    # drive: the motors' own limits only
    np.testing.assert_array_equal(pkg.TAU_MAX_DRIVE, [5.0, 6.0])
    np.testing.assert_array_equal(pkg.QD_MAX_DRIVE, [inf, 9.0])
    np.testing.assert_array_equal(pkg.Q_MIN_DRIVE, [-inf, -inf])
    man = json.loads((folder / "gen" / "limited" / "manifest.json").read_text())
    assert man["limits"]["drive"] == {
        "names": ["ma", "mb"],
        "q_min": [None, None],
        "q_max": [None, None],
        "qd_max": [None, 9.0],
        "tau_max": [5.0, 6.0],
    }
    assert man["limits"]["joint"]["tau_max"] == [12.5, 4.0, None]


@pytest.mark.parametrize(
    "old, new, key, fragment",
    [
        ("upper: 2.0, velocity: 3", "upper: -2.0, velocity: 3", "joints[0].limits.lower", "must be below upper"),
        ("lower: -0.5, upper: 0.9", "lower: 0.9, upper: 0.9", "joints[2].limits.lower", "must be below upper"),
        ("velocity: 2}", "velocity: 0}", "joints[2].limits.velocity", "must be > 0"),
        ("effort: 4}", "effort: -4}", "joints[1].limits.effort", "must be > 0"),
        ("upper: 1.0, effort: 4", 'upper: "l1", effort: 4', "joints[1].limits.upper", "without parameters"),
        ("upper: 1.0, effort: 4", "upper: 1.0, efort: 4", "joints[1].limits.efort", "did you mean 'effort'"),
        ("upper: 1.0, effort: 4", "upper: .inf, effort: 4", "joints[1].limits.upper", "finite"),
        ("[{effort: 5.0}, ", "[", "actuation.limits", "one per motor"),
    ],
)
def test_hand_written_limit_errors(tmp_path, old, new, key, fragment):
    assert old in HAND_WRITTEN
    text = HAND_WRITTEN.replace(old, new, 1)
    (tmp_path / "s.yaml").write_text(text)
    with pytest.raises(SpecError) as info:
        load_spec(tmp_path / "s.yaml")
    assert info.value.path == key and fragment in str(info.value), str(info.value)
    assert info.value.line is not None


def test_fixed_joint_has_no_limits(tmp_path):
    text = HAND_WRITTEN.replace(
        "  - name: j3\n    type: revolute\n    axis: [0, 1, 0]\n", "  - name: j3\n    type: fixed\n"
    )
    text = text.split("couplings:")[0]
    (tmp_path / "s.yaml").write_text(text)
    with pytest.raises(SpecError, match="a fixed joint has no limits"):
        load_spec(tmp_path / "s.yaml")


MIMIC = """\
<robot name="mimic">
  <link name="base"/>
  {links}
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0.1 0 0"/><axis xyz="0 0 1"/>{lim}</joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0.05 0.3" rpy="0 0.2 0"/><axis xyz="0 1 0"/>{lim}</joint>
  <joint name="j3" type="continuous"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.02 0 0.3"/><axis xyz="0 1 0"/><mimic joint="{m3}" multiplier="{k3}" offset="0.4"/></joint>
  <joint name="j4" type="prismatic"><parent link="l3"/><child link="l4"/>
    <origin xyz="0 0 0.2" rpy="0 0 0.3"/><axis xyz="1 0 0"/>{lim}
    <mimic joint="{m4}" multiplier="3" offset="0.07"/></joint>
  <joint name="jo" type="revolute"><parent link="l1"/><child link="lo"/>
    <origin xyz="-0.1 0 0.1"/><axis xyz="0 0 1"/>{lim}</joint>
</robot>
"""


def _mimic(m3="jo", k3="1", m4="jo") -> str:
    links = "\n  ".join(LINK.format(n, m) for n, m in (("l1", 1.0), ("l2", 0.8), ("l3", 0.5), ("l4", 0.3), ("lo", 0.6)))
    return MIMIC.format(links=links, lim='<limit effort="1" velocity="1"/>', m3=m3, k3=k3, m4=m4)


def test_mimic_locked_at_an_offset_passes_the_gate(tmp_path, monkeypatch):
    """j3 (continuous) and j4 (prismatic) mimic jo, which is locked: they are held at 0.4 rad and
    3·0 + 0.07 m. The gate locks them there too (at zero it was off by ~0.1–0.6)."""
    (tmp_path / "robot.urdf").write_text(_mimic())
    (tmp_path / "locked.yaml").write_text("name: locked\nurdf: robot.urdf\ntip: l4\n")
    pkg = build_and_import(tmp_path / "locked.yaml", tmp_path / "gen", verify=True)
    spec = load_spec(tmp_path / "locked.yaml")
    assert list(pkg.JOINT_NAMES) == ["j1", "j2"] and spec.couplings == ()
    errors = verify_package(pkg, spec, n_states=4)
    assert max(errors.values()) < 1e-12, failures(errors, 1e-12)
    monkeypatch.setattr(pinocchio_model, "_lock_configuration", lambda full, *a: pin.neutral(full))
    stale = failures(verify_package(pkg, spec, n_states=4))  # the old gate: everything locked at zero
    assert stale and max(stale.values()) > 1e-2 and "fk:tip" in stale, stale


def test_reduced_kernels_are_checked_against_the_urdf_mimic(tmp_path):
    """A coupled model: its reduced kernels are compared at the URDF's own q = k·q_m + c (read by
    the gate with ElementTree), not at the package's REDUCTION_MAP, so a package whose coupling
    disagrees with the URDF fails."""
    (tmp_path / "robot.urdf").write_text(_mimic(m3="j2", k3="-0.7", m4="j1"))
    (tmp_path / "coupled.yaml").write_text("name: coupled\nurdf: robot.urdf\ntip: l4\n")
    pkg = build_and_import(tmp_path / "coupled.yaml", tmp_path / "gen", verify=True)
    spec = load_spec(tmp_path / "coupled.yaml")
    assert {c.joint: (c.master, c.ratio) for c in spec.couplings} == {"j3": ("j2", -0.7), "j4": ("j1", 3.0)}
    errors = verify_package(pkg, spec, n_states=3)
    assert errors["REDUCTION_MAP"] == 0.0 and "M_reduced" in errors and not failures(errors), failures(errors)
    (tmp_path / "robot.urdf").write_text(_mimic(m3="j2", k3="-0.6", m4="j1"))  # the URDF changed since
    bad = failures(verify_package(pkg, load_spec(tmp_path / "coupled.yaml"), n_states=3))
    assert {"REDUCTION_MAP", "M_reduced", "fk_reduced:tip"} <= set(bad), bad
    assert "M" not in bad  # joint-space kernels do not depend on the coupling


# --- saturation in the simulator ---------------------------------------------------------------


def test_rigid_plant_saturation_clips_the_command(limited):
    from runtime.sim import RigidPlant, Simulator

    pkg, _ = limited
    x, v = np.array([0.2, -0.3, 0.1]), np.array([0.5, 0.1, -0.2])
    u = np.array([40.0, -40.0, 3.0])
    free = RigidPlant(pkg, friction=None, backend="numpy")
    assert free.u_max is None
    sat = RigidPlant(pkg, friction=None, backend="numpy", saturate=True)
    np.testing.assert_array_equal(sat.u_max, pkg.TAU_MAX)
    clipped = np.array([12.5, -4.0, 3.0])  # j3 has no effort limit
    np.testing.assert_allclose(sat.accel(x, v, u), free.accel(x, v, clipped), rtol=1e-12, atol=1e-12)
    assert not np.allclose(free.accel(x, v, u), free.accel(x, v, clipped))
    np.testing.assert_allclose(sat.accel(x, v, 0.5 * clipped), free.accel(x, v, 0.5 * clipped), rtol=0, atol=0)
    drive = RigidPlant(pkg, space="drive", friction=None, backend="numpy", saturate=True)
    np.testing.assert_array_equal(drive.u_max, [5.0, 6.0])
    ref = RigidPlant(pkg, space="drive", friction=None, backend="numpy")
    np.testing.assert_allclose(
        drive.accel(x[:2], v[:2], np.array([9.0, -9.0])),
        ref.accel(x[:2], v[:2], np.array([5.0, -6.0])),
        rtol=1e-12,
        atol=1e-12,
    )
    own = RigidPlant(pkg, friction=None, backend="numpy", saturate=[1.0, 1.0, 1.0])
    np.testing.assert_allclose(own.accel(x, v, u), free.accel(x, v, np.array([1.0, -1.0, 1.0])), rtol=1e-12)
    with pytest.raises(ValueError, match="saturate"):
        RigidPlant(pkg, friction=None, backend="numpy", saturate=[1.0, -1.0, 1.0])
    # a whole run: the state follows the clipped command, the log keeps the command as given
    logs = [
        Simulator(plant, u0=u, dt=1e-3).run(0.05) for plant in (sat, RigidPlant(pkg, friction=None, backend="numpy"))
    ]
    clipped_run = Simulator(RigidPlant(pkg, friction=None, backend="numpy"), u0=clipped, dt=1e-3).run(0.05)
    np.testing.assert_allclose(logs[0].x, clipped_run.x, rtol=1e-12, atol=1e-12)
    assert not np.allclose(logs[1].x, clipped_run.x)
    np.testing.assert_array_equal(logs[0].u[-1], u)


def test_many_tips_on_a_long_chain_load_in_bounded_time(tmp_path):
    """Each link is walked once however many tips share it (3000 tips on a 3000-link chain)."""
    import time

    n = 3000
    links = "".join(f'  <link name="k{i}"/>\n' for i in range(n + 1))
    joints = "".join(
        f'  <joint name="q{i}" type="fixed"><parent link="k{i}"/><child link="k{i + 1}"/></joint>\n' for i in range(n)
    )
    (tmp_path / "long.urdf").write_text(f'<robot name="long">\n{links}{joints}</robot>\n')
    from modelgen.spec.reader import Reader
    from modelgen.spec.urdf import load_urdf_chain

    tips = [f"k{i}" for i in range(n, 0, -1)]
    t0 = time.perf_counter()
    chain = load_urdf_chain(Reader("spec.yaml"), {"urdf": "long.urdf", "tips": tips}, tmp_path / "spec.yaml")
    assert time.perf_counter() - t0 < 1.0
    assert chain.tip == f"k{n}" and len(chain.tips) == n
