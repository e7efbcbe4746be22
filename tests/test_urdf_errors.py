"""Malformed URDFs: each gives ``urdf-file:urdf-line element.path@attr=value: reason`` (or the YAML
line for a bad base/tip/coupling), in well under a second, and the CLI exits 2 without a
traceback. URDF <mimic> joints become couplings, checked against Pinocchio."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from modelgen.cli import main
from modelgen.crosscheck.verify import failures, verify_package
from modelgen.errors import SpecError
from modelgen.rotation import rpy_matrix
from modelgen.spec.load import load_spec
from modelgen.spec.urdf import matrix_rpy
from modelgen.spec.urdf_xml import MAX_BYTES, MAX_ELEMENTS

GOOD = """\
<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>
  <link name="l1">
    <inertial>
      <origin xyz="0 0 0.1"/>
      <mass value="1.0"/>
      <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <link name="l2">
    <inertial>
      <mass value="0.5"/>
      <inertia ixx="0.02" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <link name="l3">
    <inertial>
      <mass value="0.2"/>
      <inertia ixx="0.003" iyy="0.003" izz="0.003" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="10" velocity="2" lower="-2.5" upper="2.5"/>
    <dynamics damping="0.1" friction="0.01"/>
  </joint>
  <joint name="j2" type="continuous">
    <parent link="l1"/>
    <child link="l2"/>
    <origin xyz="0 0 0.2"/>
    <axis xyz="0 1 0"/>
  </joint>
  <joint name="j3" type="prismatic">
    <parent link="l2"/>
    <child link="l3"/>
    <origin xyz="0 0 0.25"/>
    <axis xyz="2 0 0"/>
    <limit effort="5" velocity="1"/>
  </joint>
</robot>
"""
YAML = "name: arm\nurdf: robot.urdf\ntip: l3\n"
EXTRA = (
    '  <link name="l4"/>\n  <joint name="jx" type="{type}">\n    <parent link="base"/>\n'
    '    <child link="l4"/>\n    <axis xyz="0 0 1"/>\n  </joint>\n</robot>'
)
LAUGHS = (
    '<?xml version="1.0"?>\n<!DOCTYPE robot [\n <!ENTITY a "aaaaaaaaaa">\n'
    + "".join(f' <!ENTITY {c} "{("&" + p + ";") * 10}">\n' for p, c in zip("abcdefgh", "bcdefghi"))
    + ']>\n<robot name="&i;">\n  <link name="base"/>\n</robot>\n'
)
XXE = (
    '<?xml version="1.0"?>\n<!DOCTYPE robot [\n <!ENTITY x SYSTEM "file:///etc/passwd">\n]>\n'
    '<robot name="x">\n  <link name="&x;"/>\n</robot>\n'
)
MANY = '<robot name="big">\n' + "".join(f'  <link name="n{i}"/>\n' for i in range(MAX_ELEMENTS + 10)) + "</robot>\n"
DEEP = '<robot name="deep">\n' + "<a>" * (MAX_ELEMENTS - 10) + "</a>" * (MAX_ELEMENTS - 10) + "\n</robot>\n"


def _edit(*pairs: tuple[str, str], text: str = GOOD) -> str:
    for old, new in pairs:
        assert old in text, old
        text = text.replace(old, new, 1)
    return text


def _in(anchor: str, old: str, new: str) -> str:
    """GOOD with the first ``old`` after ``anchor`` replaced by ``new``."""
    k = GOOD.index(anchor)
    assert old in GOOD[k:], old
    return GOOD[:k] + GOOD[k:].replace(old, new, 1)


# (id, URDF text, YAML text, file with the error ("urdf" or "yaml"), where (the offending text: its
# last occurrence gives the expected line; None: no line), message fragments)
CASES = [
    (
        "xml_syntax",
        _in('name="j2"', "</joint>", "</joint_>"),
        YAML,
        "urdf",
        "</joint_>",
        ["<xml>", "invalid XML", "mismatched tag"],
    ),
    (
        "root_not_robot",
        _edit(('<robot name="arm">', '<robt name="arm">'), ("</robot>", "</robt>")),
        YAML,
        "urdf",
        "<robt",
        ["robt", "must be <robot>"],
    ),
    (
        "no_links",
        '<?xml version="1.0"?>\n<robot name="empty">\n</robot>\n',
        YAML,
        "urdf",
        "<robot",
        ["robot", "no <link>"],
    ),
    ("link_without_name", _edit(('<link name="l2">', "<link>")), YAML, "urdf", "<link>", ["link[#3]@name", "missing"]),
    (
        "joint_without_name",
        _edit(('<joint name="j2" type="continuous">', '<joint type="continuous">')),
        YAML,
        "urdf",
        '<joint type="continuous">',
        ["joint[#2]@name", "missing"],
    ),
    (
        "duplicate_link",
        _edit(('<link name="l3">', '<link name="l2">')),
        YAML,
        "urdf",
        '<link name="l2">',
        ["link[name=l2]@name=l2", "duplicate link name", "first at line 11"],
    ),
    (
        "duplicate_joint",
        _edit(('<joint name="j3"', '<joint name="j2"')),
        YAML,
        "urdf",
        '<joint name="j2"',
        ["joint[name=j2]@name=j2", "duplicate joint name"],
    ),
    (
        "missing_parent",
        _in('name="j2"', '    <parent link="l1"/>\n', ""),
        YAML,
        "urdf",
        '<joint name="j2"',
        ["joint[name=j2]", "missing <parent>"],
    ),
    (
        "child_without_link",
        _edit(('<child link="l2"/>', "<child/>")),
        YAML,
        "urdf",
        "<child/>",
        ["joint[name=j2].child@link", "missing or empty attribute 'link'"],
    ),
    (
        "unknown_parent_link",
        _edit(('<parent link="l1"/>', '<parent link="l9"/>')),
        YAML,
        "urdf",
        '<parent link="l9"/>',
        ["joint[name=j2].parent@link=l9", "unknown link", "did you mean"],
    ),
    (
        "child_of_two_joints",
        _edit(
            (
                "</robot>",
                '  <joint name="j4" type="fixed">\n    <parent link="base"/>\n'
                '    <child link="l2"/>\n  </joint>\n</robot>',
            )
        ),
        YAML,
        "urdf",
        '<joint name="j4"',
        ["joint[name=j4].child@link=l2", "already the child of joint 'j2'"],
    ),
    (
        "cycle",
        _edit(('<parent link="base"/>', '<parent link="l3"/>')),
        YAML,
        "urdf",
        '<joint name="j1"',
        ["joint[name=j1]", "cycle", "j1 (l3 → l1)", "j3 (l2 → l3)"],
    ),
    (
        "self_loop",
        _in('name="j3"', '<child link="l3"/>', '<child link="l2"/>'),
        YAML,
        "urdf",
        '<joint name="j3"',
        ["already the child of joint 'j2'"],
    ),
    (
        "several_roots",
        _edit(('<link name="base"/>', '<link name="base"/>\n  <link name="stray"/>')),
        YAML,
        "urdf",
        "<robot name",
        ["several root links (base, stray)", "base:"],
    ),
    (
        "base_not_found",
        GOOD,
        YAML + "base: bsae\n",
        "yaml",
        "base: bsae",
        ["base=bsae", "no link", "did you mean 'base'"],
    ),
    ("tip_not_found", GOOD, YAML.replace("tip: l3", "tip: l33"), "yaml", "tip: l33", ["tip=l33", "no link"]),
    (
        "tip_not_below_base",
        GOOD,
        YAML.replace("tip: l3", "tip: l1") + "base: l2\n",
        "yaml",
        "tip: l1",
        ["not below base 'l2'"],
    ),
    (
        "unknown_joint_type",
        _edit(('type="continuous"', 'type="continous"')),
        YAML,
        "urdf",
        '<joint name="j2"',
        ["joint[name=j2]@type=continous", "unknown joint type", "did you mean 'continuous'"],
    ),
    (
        "floating_on_chain",
        _edit(('type="continuous"', 'type="floating"')),
        YAML,
        "urdf",
        '<joint name="j2"',
        ["joint[name=j2]@type=floating", "on the chain base → l3 is not supported"],
    ),
    (
        "planar_on_chain",
        _edit(('type="continuous"', 'type="planar"')),
        YAML,
        "urdf",
        '<joint name="j2"',
        ["joint[name=j2]@type=planar", "not supported"],
    ),
    (
        "mass_not_a_number",
        _edit(('<mass value="0.5"/>', '<mass value="abc"/>')),
        YAML,
        "urdf",
        '<mass value="abc"/>',
        ["link[name=l2].inertial.mass@value=abc", "'abc' is not a finite decimal number"],
    ),
    (
        "xyz_two_numbers",
        _edit(('<origin xyz="0 0 0.2"/>', '<origin xyz="1 2"/>')),
        YAML,
        "urdf",
        '<origin xyz="1 2"/>',
        ["joint[name=j2].origin@xyz=1 2", "expected 3 numbers separated by spaces, got 2"],
    ),
    (
        "xyz_four_numbers",
        _edit(('<origin xyz="0 0 0.2"/>', '<origin xyz="1 2 3 4"/>')),
        YAML,
        "urdf",
        'xyz="1 2 3 4"',
        ["joint[name=j2].origin@xyz=1 2 3 4", "got more than 3"],
    ),
    (
        "rpy_nan",
        _edit(('rpy="0 0 0"', 'rpy="nan 0 0"')),
        YAML,
        "urdf",
        'rpy="nan 0 0"',
        ["joint[name=j1].origin@rpy=nan 0 0", "'nan' is not a finite decimal number"],
    ),
    (
        "mass_inf",
        _edit(('<mass value="0.2"/>', '<mass value="inf"/>')),
        YAML,
        "urdf",
        'value="inf"',
        ["link[name=l3].inertial.mass@value=inf", "not a finite"],
    ),
    (
        "mass_1e999",
        _edit(('<mass value="0.2"/>', '<mass value="1e999"/>')),
        YAML,
        "urdf",
        'value="1e999"',
        ["mass@value=1e999", "out of the range of a double"],
    ),
    (
        "empty_xyz",
        _edit(('<origin xyz="0 0 0.2"/>', '<origin xyz=""/>')),
        YAML,
        "urdf",
        'xyz=""',
        ["joint[name=j2].origin@xyz", "got nothing"],
    ),
    (
        "axis_two_components",
        _edit(('<axis xyz="0 1 0"/>', '<axis xyz="0 1"/>')),
        YAML,
        "urdf",
        '<axis xyz="0 1"/>',
        ["joint[name=j2].axis@xyz=0 1", "expected 3 numbers"],
    ),
    (
        "axis_zero",
        _edit(('<axis xyz="0 1 0"/>', '<axis xyz="0 0 0"/>')),
        YAML,
        "urdf",
        '<axis xyz="0 0 0"/>',
        ["joint[name=j2].axis@xyz=0 0 0", "must be non-zero"],
    ),
    (
        "axis_missing_xyz",
        _edit(('<axis xyz="0 1 0"/>', "<axis/>")),
        YAML,
        "urdf",
        "<axis/>",
        ["joint[name=j2].axis@xyz", "missing attribute 'xyz'"],
    ),
    (
        "revolute_without_limit",
        _edit(('    <limit effort="10" velocity="2" lower="-2.5" upper="2.5"/>\n', "")),
        YAML,
        "urdf",
        '<joint name="j1"',
        ["joint[name=j1]", "missing <limit>"],
    ),
    (
        "limit_bad_upper",
        _edit(('upper="2.5"', 'upper="2,5"')),
        YAML,
        "urdf",
        ('name="j1"', "<limit"),
        ["joint[name=j1].limit@upper=2,5", "not a finite"],
    ),
    (
        "negative_mass",
        _edit(('<mass value="0.2"/>', '<mass value="-0.2"/>')),
        YAML,
        "urdf",
        'value="-0.2"',
        ["link[name=l3].inertial.mass@value=-0.2", ">= 0"],
    ),
    (
        "nan_mass",
        _edit(('<mass value="0.2"/>', '<mass value="NaN"/>')),
        YAML,
        "urdf",
        'value="NaN"',
        ["link[name=l3].inertial.mass@value=NaN", "not a finite"],
    ),
    (
        "inertia_not_a_number",
        _edit(('ixx="0.02"', 'ixx="big"')),
        YAML,
        "urdf",
        'ixx="big"',
        ["link[name=l2].inertial.inertia@ixx=big", "not a finite"],
    ),
    (
        "inertia_attribute_missing",
        _edit(('ixx="0.02" ', "")),
        YAML,
        "urdf",
        'iyy="0.02"',
        ["link[name=l2].inertial.inertia@ixx", "missing attribute 'ixx'"],
    ),
    (
        "inertial_without_mass",
        _edit(('      <mass value="1.0"/>\n', "")),
        YAML,
        "urdf",
        ('<link name="l1">', "<inertial>"),
        ["link[name=l1].inertial", "missing <mass>"],
    ),
    (
        "inertial_without_inertia",
        _in('<link name="l3">', '      <inertia ixx="0.003"', "      <!-- no inertia ").replace(
            'iyz="0"/>\n    </inertial>\n  </link>\n  <joint name="j1"',
            'iyz="0" -->\n    </inertial>\n  </link>\n  <joint name="j1"',
        ),
        YAML,
        "urdf",
        ('<link name="l3">', "<inertial>"),
        ["link[name=l3].inertial", "missing <inertia>"],
    ),
    (
        "two_origins",
        _in('name="j2"', '    <origin xyz="0 0 0.2"/>\n', '    <origin xyz="0 0 0.2"/>\n    <origin/>\n'),
        YAML,
        "urdf",
        "<origin/>",
        ["joint[name=j2].origin", "more than one <origin>"],
    ),
    (
        "negative_damping",
        _edit(('damping="0.1"', 'damping="-0.1"')),
        YAML,
        "urdf",
        "<dynamics",
        ["joint[name=j1].dynamics@damping=-0.1", "must be >= 0"],
    ),
    (
        "negative_friction",
        _edit(('friction="0.01"', 'friction="-1e-3"')),
        YAML,
        "urdf",
        "<dynamics",
        ["joint[name=j1].dynamics@friction=-0.001", "must be >= 0"],
    ),
    (
        "xacro_not_expanded",
        _edit(('<origin xyz="0 0 0.2"/>', '<origin xyz="${l1} 0 0"/>')),
        YAML,
        "urdf",
        "${l1}",
        ["'${l1}' is not a finite decimal number", "xacro"],
    ),
    (
        "huge_file",
        GOOD.replace("</robot>", "<!--" + "x" * MAX_BYTES + "-->\n</robot>"),
        YAML,
        "urdf",
        None,
        ["<xml>", "larger than the 16 MiB limit"],
    ),
    (
        "too_many_elements",
        MANY,
        YAML,
        "urdf",
        f'<link name="n{MAX_ELEMENTS - 1}"/>',
        ["<xml>", f"more than {MAX_ELEMENTS}"],
    ),
    ("deep_nesting_no_links", DEEP, YAML, "urdf", "<robot", ["no <link>"]),
    ("billion_laughs", LAUGHS, YAML, "urdf", "<!DOCTYPE", ["<xml>", "document type declaration", "not allowed"]),
    ("external_entity", XXE, YAML, "urdf", "<!DOCTYPE", ["document type declaration", "no external files"]),
    (
        "not_utf8",
        GOOD.replace('<link name="l2">', '<!-- caf\xe9 -->\n  <link name="l2">'),
        YAML,
        "urdf",
        "caf",
        ["byte 0xe9", "not UTF-8"],
    ),
    (
        "mimic_unknown_master",
        _in('name="j3"', "  </joint>", '  <mimic joint="j9"/>\n  </joint>'),
        YAML,
        "urdf",
        '<mimic joint="j9"/>',
        ["joint[name=j3].mimic@joint=j9", "unknown joint", "did you mean"],
    ),
    (
        "mimic_cycle",
        _in('name="j3"', "  </joint>", '  <mimic joint="j2"/>\n  </joint>').replace(
            '<axis xyz="0 1 0"/>', '<axis xyz="0 1 0"/>\n    <mimic joint="j3" multiplier="2"/>'
        ),
        YAML,
        "urdf",
        '<mimic joint="j3"',
        ["mimic joints form a cycle: j2 → j3 → j2"],
    ),
    (
        "mimic_bad_multiplier",
        _in('name="j3"', "  </joint>", '  <mimic joint="j2" multiplier="x"/>\n  </joint>'),
        YAML,
        "urdf",
        "<mimic",
        ["joint[name=j3].mimic@multiplier=x", "not a finite"],
    ),
    (
        "mimic_of_floating",
        _edit(("</robot>", EXTRA.format(type="floating"))).replace(
            '<axis xyz="2 0 0"/>', '<axis xyz="2 0 0"/>\n    <mimic joint="jx"/>'
        ),
        YAML,
        "urdf",
        '<mimic joint="jx"/>',
        ["joint[name=j3].mimic@joint=jx", "the master is a floating joint"],
    ),
    (
        "planar_mimics",
        _edit(("</robot>", EXTRA.format(type="planar").replace("  </joint>", '    <mimic joint="j1"/>\n  </joint>'))),
        YAML,
        "urdf",
        '<mimic joint="j1"/>',
        ["joint[name=jx].mimic", "a planar joint cannot mimic"],
    ),
    (
        "yaml_couples_mimic_joint",
        _in('name="j3"', "  </joint>", '  <mimic joint="j2" multiplier="0.1"/>\n  </joint>'),
        YAML + "couplings:\n  - {joint: j3, master: j1}\n",
        "yaml",
        "- {joint: j3",
        ["couplings[0].joint=j3", "already coupled by its <mimic>", "robot.urdf:"],
    ),
    (
        "yaml_couples_to_mimic_joint",
        _in('name="j3"', "  </joint>", '  <mimic joint="j1" multiplier="0.1"/>\n  </joint>'),
        YAML + "couplings:\n  - {joint: j2, master: j3}\n",
        "yaml",
        "- {joint: j2",
        ["couplings[0].master=j3", "is a URDF mimic joint", "couple to 'j1' instead"],
    ),
    (
        "yaml_couples_mimic_master",
        _in('name="j3"', "  </joint>", '  <mimic joint="j2" multiplier="0.1"/>\n  </joint>'),
        YAML + "couplings:\n  - {joint: j2, master: j1}\n",
        "yaml",
        "- {joint: j2",
        ["couplings[0].joint=j2", "master of URDF mimic joints (j3)", "cannot chain"],
    ),
]


def _line(text: str, where) -> int | None:
    if where is None:
        return None
    if isinstance(where, tuple):
        anchor, where = where
        k = text.index(where, text.index(anchor))
    else:
        k = text.rindex(where)
    return text.count("\n", 0, k) + 1


def _write(folder: Path, urdf: str, yaml: str, case_id: str = "") -> Path:
    (folder / "robot.urdf").write_bytes(urdf.encode("latin-1" if case_id == "not_utf8" else "utf-8"))
    (folder / "spec.yaml").write_text(yaml)
    return folder / "spec.yaml"


def test_at_least_forty_cases():
    assert len(CASES) >= 40 and len({c[0] for c in CASES}) == len(CASES)


@pytest.mark.parametrize("case_id, urdf, yaml, file, where, fragments", CASES, ids=[c[0] for c in CASES])
def test_malformed_urdf(tmp_path, capsys, case_id, urdf, yaml, file, where, fragments):
    spec = _write(tmp_path, urdf, yaml, case_id)
    t0 = time.perf_counter()
    with pytest.raises(SpecError) as info:
        load_spec(spec)
    assert time.perf_counter() - t0 < 1.0, "the loader must answer within a second"
    line = _line(yaml if file == "yaml" else urdf, where)
    assert info.value.line == line, (info.value.line, line, str(info.value))
    code = main(["build", str(spec), "--out", str(tmp_path / "gen")])
    message = "".join(capsys.readouterr())
    assert code == 2, message
    assert "Traceback" not in message
    shown = str(spec) if file == "yaml" else str((tmp_path / "robot.urdf").resolve())
    assert (f"{shown}:{line} " if line else f"{shown} ") in message, message
    for fragment in fragments:
        assert fragment in message, (fragment, message)
    assert not (tmp_path / "gen" / "arm").exists()


def test_good_urdf_reads_as_expected(tmp_path):
    spec = load_spec(_write(tmp_path, GOOD, YAML))
    j1, j2, j3 = spec.joints
    assert (j1.type, j2.type, j3.type) == ("revolute", "revolute", "prismatic")  # continuous → revolute
    assert j3.axis == (1.0, 0.0, 0.0)  # URDF axes are normalized
    assert (j1.friction.viscous, j1.friction.coulomb) == (0.1, 0.01)
    assert spec.links["l1"].mass == 1.0 and spec.links["l1"].com == (0.0, 0.0, 0.1) and spec.links["base"] is None
    assert spec.couplings == ()


def test_big_valid_chain_loads_in_bounded_time(tmp_path):
    """The largest tree the element limit allows (one long chain) and a long mimic chain."""
    n = (MAX_ELEMENTS - 2) // 6  # link + joint, parent, child, limit, mimic per segment
    links = "".join(f'  <link name="k{i}"/>\n' for i in range(n + 1))
    joints = "".join(
        f'  <joint name="q{i}" type="revolute"><parent link="k{i}"/><child link="k{i + 1}"/>'
        '<limit effort="1" velocity="1"/>'
        + (f'<mimic joint="q{i - 1}" multiplier="1" offset="0"/>' if i else "")
        + "</joint>\n"
        for i in range(n)
    )
    _write(tmp_path, f'<robot name="long">\n{links}{joints}</robot>\n', f"name: long\nurdf: robot.urdf\ntip: k{n}\n")
    from modelgen.spec.reader import Reader
    from modelgen.spec.urdf import load_urdf_chain

    t0 = time.perf_counter()
    chain = load_urdf_chain(Reader("spec.yaml"), {"urdf": "robot.urdf", "tip": f"k{n}"}, tmp_path / "spec.yaml")
    assert time.perf_counter() - t0 < 1.0
    assert len(chain.joints) == n and len(chain.couplings) == n - 1
    assert {c.master for c in chain.couplings} == {"q0"}  # the mimic chain is composed


def test_matrix_rpy_inverts_rpy_matrix():
    rng = np.random.default_rng(1)
    for rpy in list(rng.uniform(-3, 3, (20, 3))) + [(0.3, np.pi / 2, 0.2), (0.3, -np.pi / 2, -1.0)]:
        np.testing.assert_allclose(rpy_matrix(*matrix_rpy(rpy_matrix(*rpy))), rpy_matrix(*rpy), atol=1e-13)


MIMIC = """\
<robot name="mimic">
  <link name="base"/>
  {links}
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0.1 0 0"/><axis xyz="0 0 1"/>{lim}</joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0.05 0.3" rpy="0 0.2 0"/><axis xyz="0 1 0"/>{lim}</joint>
  <joint name="j3" type="continuous"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.02 0 0.3"/><axis xyz="0 1 0"/>
    <mimic joint="j2" multiplier="-0.7" offset="0.3"/></joint>
  <joint name="j4" type="prismatic"><parent link="l3"/><child link="l4"/>
    <origin xyz="0 0 0.2" rpy="0 0 0.3"/><axis xyz="1 0 0"/>{lim}
    <mimic joint="j3" multiplier="0.05" offset="0.01"/></joint>
  <joint name="jb" type="revolute"><parent link="l2"/><child link="lb"/>
    <origin xyz="0.1 0 0.1"/><axis xyz="1 0 0"/>{lim}
    <mimic joint="j1" multiplier="2" offset="-0.2"/></joint>
  <joint name="jo" type="revolute"><parent link="l1"/><child link="lo"/>
    <origin xyz="-0.1 0 0.1"/><axis xyz="0 0 1"/>{lim}</joint>
</robot>
"""
LINK = (
    '<link name="{0}"><inertial><origin xyz="0.01 0.02 0.1"/><mass value="{1}"/>'
    '<inertia ixx="0.01" iyy="0.012" izz="0.008" ixy="0.001" ixz="0" iyz="0"/></inertial></link>'
)


def _mimic_urdf() -> str:
    return MIMIC.format(
        lim='<limit effort="1" velocity="1"/>',
        links="\n  ".join(
            LINK.format(n, m) for n, m in (("l1", 1.0), ("l2", 0.8), ("l3", 0.5), ("l4", 0.3), ("lb", 0.4), ("lo", 0.6))
        ),
    )


def test_mimic_joints_become_couplings_and_pass_the_gate(tmp_path, build_spec):
    """A mimic chain j4 → j3 → j2 (composed) and a branch off the chain following j1, verified
    against Pinocchio's own URDF model in full, reduced coordinates."""
    (tmp_path / "robot.urdf").write_text(_mimic_urdf())
    pkg, spec_path = build_spec("name: mimic\nurdf: robot.urdf\ntip: l4\n", verify=True)
    spec = load_spec(spec_path)
    got = {c.joint: (c.master, c.ratio, c.offset) for c in spec.couplings}
    assert got.keys() == {"j3", "j4", "jb"}
    assert got["j3"] == ("j2", -0.7, 0.3) and got["jb"] == ("j1", 2.0, -0.2)
    assert got["j4"][0] == "j2" and np.allclose(got["j4"][1:], (-0.035, 0.025), rtol=0, atol=1e-15)
    assert [j.name for j in spec.independent_joints] == ["j1", "j2"]
    assert next(j for j in spec.joints if j.name == "jo").type == "fixed"
    errors = verify_package(pkg, spec, n_states=4)
    assert "M_reduced" in errors and not failures(errors), failures(errors)


def test_mimic_of_a_locked_master_is_locked_at_its_offset(tmp_path, build_spec):
    """j3 (continuous) and j4 (prismatic) mimic jo, which is off the chain (q = 0): they are fixed
    at their offsets. Reference: Pinocchio's full model at q(jo) = 0, q(j3) = 0.4, q(j4) = 0.07."""
    import pinocchio as pin

    text = (
        _mimic_urdf()
        .replace('<mimic joint="j2" multiplier="-0.7" offset="0.3"/>', '<mimic joint="jo" offset="0.4"/>')
        .replace(
            '<mimic joint="j3" multiplier="0.05" offset="0.01"/>', '<mimic joint="jo" multiplier="3" offset="0.07"/>'
        )
    )
    (tmp_path / "robot.urdf").write_text(text)
    pkg, spec_path = build_spec("name: locked\nurdf: robot.urdf\ntip: l4\n")
    types = {j.name: j.type for j in load_spec(spec_path).joints}
    assert (types["j3"], types["j4"]) == ("fixed", "fixed") and list(pkg.JOINT_NAMES) == ["j1", "j2", "jb"]
    model = pin.buildModelFromUrdf(str(tmp_path / "robot.urdf"))
    data = model.createData()
    jid = {name: model.joints[model.getJointId(name)] for name in ("j1", "j2", "j3", "j4", "jb", "jo")}
    P = [jid[name].idx_v for name in pkg.JOINT_NAMES]
    rng = np.random.default_rng(2)
    for _ in range(3):
        x = rng.uniform(-2, 2, 2)
        qfull = pkg.REDUCTION_MAP @ x + pkg.REDUCTION_OFFSET
        assert np.isclose(qfull[2], 2 * x[0] - 0.2)
        v = np.zeros(model.nv)  # q from v: j3 is continuous, (cos, sin) in Pinocchio
        for name, value in (*zip(pkg.JOINT_NAMES, qfull), ("j3", 0.4), ("j4", 0.07)):
            v[jid[name].idx_v] = value
        q = pin.integrate(model, pin.neutral(model), v)
        pin.framesForwardKinematics(model, data, q)
        tip = data.oMf[model.getFrameId("l4", pin.FrameType.BODY)].homogeneous
        np.testing.assert_allclose(pkg.fk_reduced(x, frame="l4"), tip, rtol=0, atol=1e-12)
        M = pin.crba(model, data, q)
        M = (np.triu(M) + np.triu(M, 1).T)[np.ix_(P, P)]
        np.testing.assert_allclose(pkg.M(qfull), M, rtol=0, atol=1e-12)
        G = pin.computeGeneralizedGravity(model, data, q)[P]
        np.testing.assert_allclose(pkg.G(qfull), G, rtol=0, atol=1e-12)


def test_panda_fingers_mimic_passes_the_gate(build_spec):
    """example-robot-data's Panda: panda_finger_joint2 mimics panda_finger_joint1. With the left
    finger as tip the right finger follows it (it used to be locked at zero)."""
    pkg, spec_path = build_spec(
        "name: panda_fingers\nurdf: example-robot-data://panda_description/urdf/panda.urdf\n"
        "base: panda_link0\ntip: panda_leftfinger\n",
        verify=True,
    )
    spec = load_spec(spec_path)
    assert [(c.joint, c.master, c.ratio, c.offset) for c in spec.couplings] == [
        ("panda_finger_joint2", "panda_finger_joint1", 1.0, 0.0)
    ]
    assert pkg.NQ == 9 and pkg.NQ_REDUCED == 8
    errors = verify_package(pkg, spec, n_states=3)
    assert "fk_reduced:panda_rightfinger" in errors and not failures(errors), failures(errors)
