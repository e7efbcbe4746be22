"""Malformed specs: each gives a message naming file:line, the key path and the reason, the CLI
exits 2 without a traceback, and an existing generated folder stays byte-identical."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest

from modelgen.cli import main

GOOD = """\
name: arm
parameters: {l1: 0.3, m1: 1.0}
joints:
  - name: j1
    type: revolute
    axis: [0, 0, 1]
    inertial:
      mass: m1
      com: [l1, 0, 0]
      inertia: {ixx: 0.01, iyy: 0.01, izz: 0.01}
  - name: j2
    type: revolute
    axis: [0, 1, 0]
    origin: {xyz: [l1, 0, 0]}
    inertial:
      mass: 0.5
      inertia: {ixx: 0.01, iyy: 0.01, izz: 0.01}
frames:
  - {name: tip, parent: j2_link, xyz: [0.1, 0, 0]}
"""


def _edit(old: str, new: str) -> str:
    assert old in GOOD, old
    return GOOD.replace(old, new)


CASES = [
    # (id, spec text, expected line or None, expected fragments)
    ("unknown_top_key", GOOD.replace("frames:", "frmes:"), 18, ["frmes", "unknown key", "did you mean 'frames'"]),
    (
        "unknown_joint_key",
        _edit("    axis: [0, 1, 0]", "    axsi: [0, 1, 0]"),
        13,
        ["joints[1].axsi", "did you mean 'axis'"],
    ),
    ("missing_name", GOOD.replace("name: arm\n", ""), None, ["missing required key 'name'"]),
    ("missing_axis", _edit("    axis: [0, 1, 0]\n", ""), None, ["joints[1]", "missing required key 'axis'"]),
    ("zero_axis", _edit("axis: [0, 1, 0]", "axis: [0, 0, 0]"), 13, ["joints[1].axis", "non-zero"]),
    ("non_unit_axis", _edit("axis: [0, 1, 0]", "axis: [0, 2, 0]"), 13, ["joints[1].axis", "unit vector"]),
    (
        "negative_mass",
        _edit("      mass: 0.5", "      mass: -0.05"),
        16,
        ["joints[1].inertial.mass=-0.05: must be > 0"],
    ),
    ("zero_mass_param", GOOD.replace("m1: 1.0", "m1: 0.0"), 8, ["joints[0].inertial.mass=0.0", "> 0"]),
    (
        "inertia_not_pd",
        _edit(
            "inertia: {ixx: 0.01, iyy: 0.01, izz: 0.01}\n  - name: j2",
            "inertia: {ixx: 0.01, iyy: 0.01, izz: -0.01}\n  - name: j2",
        ),
        10,
        ["positive definite"],
    ),
    (
        "triangle_inequality",
        _edit(
            "      mass: 0.5\n      inertia: {ixx: 0.01, iyy: 0.01, izz: 0.01}",
            "      mass: 0.5\n      inertia: {ixx: 0.01, iyy: 0.01, izz: 0.05}",
        ),
        17,
        ["triangle inequality"],
    ),
    (
        "unknown_parent",
        _edit("    axis: [0, 1, 0]", "    parent: j9_link\n    axis: [0, 1, 0]"),
        13,
        ["joints[1].parent=j9_link", "unknown link"],
    ),
    (
        "cycle",
        _edit("  - name: j1\n    type: revolute\n", "  - name: j1\n    type: revolute\n    parent: j2_link\n"),
        6,
        ["cycle"],
    ),
    ("duplicate_joint", _edit("  - name: j2", "  - name: j1\n    child: other"), 11, ["duplicate joint name"]),
    ("duplicate_link", _edit("  - name: j2\n", "  - name: j2\n    child: j1_link\n"), 12, ["duplicate link name"]),
    (
        "bad_joint_type",
        _edit("  - name: j2\n    type: revolute", "  - name: j2\n    type: revolut"),
        12,
        ["joints[1].type=revolut", "revolute, prismatic, fixed"],
    ),
    (
        "unknown_parameter",
        _edit("com: [l1, 0, 0]", "com: [l2, 0, 0]"),
        9,
        ["unknown parameter 'l2'", "did you mean 'l1'"],
    ),
    ("bad_formula", _edit("com: [l1, 0, 0]", "com: ['__import__(\"os\")', 0, 0]"), 9, ["joints[0].inertial.com[0]"]),
    (
        "short_vector",
        _edit("origin: {xyz: [l1, 0, 0]}", "origin: {xyz: [l1, 0]}"),
        14,
        ["joints[1].origin.xyz", "list of 3"],
    ),
    (
        "negative_friction",
        _edit("    axis: [0, 1, 0]", "    axis: [0, 1, 0]\n    friction: {viscous: -1}"),
        14,
        ["friction.viscous=-1.0", ">= 0"],
    ),
    (
        "coupling_unknown",
        GOOD + "couplings:\n  - {joint: j3, master: j1}\n",
        21,
        ["couplings[0].joint=j3", "did you mean"],
    ),
    ("coupling_self", GOOD + "couplings:\n  - {joint: j1, master: j1}\n", 21, ["coupled to itself"]),
    (
        "coupling_zero_ratio",
        GOOD + "couplings:\n  - {joint: j2, master: j1, ratio: 0}\n",
        21,
        ["zero ratio", "singular"],
    ),
    (
        "actuation_singular",
        GOOD + "actuation:\n  joints: [j1, j2]\n  matrix: [[1, 1], [2, 2]]\n",
        22,
        ["actuation.matrix", "singular"],
    ),
    (
        "actuation_coupled_joint",
        GOOD + "couplings:\n  - {joint: j2, master: j1}\nactuation:\n  joints: [j2]\n  matrix: [[1]]\n",
        23,
        ["actuation.joints[0]=j2", "coupled"],
    ),
    ("actuation_shape", GOOD + "actuation:\n  joints: [j1, j2]\n  matrix: [[1, 1]]\n", 22, ["2x2 matrix"]),
    (
        "kinematic_param_unknown",
        GOOD + "kinematic_parameters: [l9]\n",
        20,
        ["kinematic_parameters[0]=l9", "not a parameter"],
    ),
    ("yaml_syntax", GOOD.replace("axis: [0, 0, 1]", "axis: [0, 0, 1"), None, ["invalid YAML"]),
    (
        "duplicate_yaml_key",
        _edit("    type: revolute\n    axis: [0, 0, 1]", "    type: revolute\n    type: revolute\n    axis: [0, 0, 1]"),
        6,
        ["joints[0].type", "duplicate key"],
    ),
    ("urdf_missing", "name: u\nurdf: nowhere.urdf\ntip: x\n", 2, ["urdf=nowhere.urdf", "not found"]),
    (
        "urdf_bad_tip",
        "name: u\nurdf: example-robot-data://panda_description/urdf/panda.urdf\ntip: panda_link88\n",
        3,
        ["tip=panda_link88", "did you mean"],
    ),
    ("urdf_bad_package_path", "name: u\nurdf: example-robot-data://no_such/robot.urdf\ntip: x\n", 2, ["not found"]),
    ("not_a_mapping", "- just\n- a list\n", None, ["a spec is a mapping"]),
    # formulas: checked against a grammar and evaluated at the defaults, never by eval
    ("formula_huge_power", _edit("com: [l1, 0, 0]", "com: ['9**9**9', 0, 0]"), 9, ["com[0]", "overflows"]),
    ("formula_tower", _edit("com: [l1, 0, 0]", "com: ['(l1+1)**10**10', 0, 0]"), 9, ["com[0]", "overflows"]),
    ("formula_div_zero", _edit("com: [l1, 0, 0]", "com: ['l1/(l1-0.3)', 0, 0]"), 9, ["division by zero"]),
    ("formula_sqrt_negative", _edit("com: [l1, 0, 0]", "com: ['sqrt(-l1)', 0, 0]"), 9, ["undefined"]),
    ("formula_complex", _edit("com: [l1, 0, 0]", "com: ['(-l1)**0.5', 0, 0]"), 9, ["not a finite real number"]),
    ("formula_uncalled_function", _edit("com: [l1, 0, 0]", "com: ['sin*l1', 0, 0]"), 9, ["'sin' is a function"]),
    ("formula_arity", _edit("com: [l1, 0, 0]", "com: ['sin(l1, 2)', 0, 0]"), 9, ["exactly one argument"]),
    ("formula_bool", _edit("com: [l1, 0, 0]", "com: ['True', 0, 0]"), 9, ["not a number"]),
    ("formula_attribute", _edit("com: [l1, 0, 0]", "com: ['l1.real', 0, 0]"), 9, ["'Attribute' is not allowed"]),
    ("formula_dunder", _edit("com: [l1, 0, 0]", "com: ['__builtins__', 0, 0]"), 9, ["unknown parameter"]),
    ("formula_too_long", _edit("com: [l1, 0, 0]", "com: ['" + "+".join(["l1"] * 300) + "', 0, 0]"), 9, ["too long"]),
    ("formula_inf_constant", _edit("com: [l1, 0, 0]", "com: ['1e999', 0, 0]"), 9, ["not finite"]),
    (
        "formula_in_parameter_set",
        GOOD.replace(
            "parameters: {l1: 0.3, m1: 1.0}", "parameters: {l1: 0.3, m1: 1.0}\nparameter_sets: {bad: {l1: 0.0}}"
        ).replace("com: [l1, 0, 0]", "com: ['m1/l1', 0, 0]"),
        10,
        ["parameter set 'bad'", "division by zero"],
    ),
    ("huge_integer", GOOD.replace("m1: 1.0", "m1: " + "9" * 400), 2, ["parameters.m1", "finite number"]),
    ("nan_parameter", GOOD.replace("m1: 1.0", "m1: .nan"), 2, ["parameters.m1", "finite number"]),
    # YAML: bounded before it is expanded
    (
        "yaml_alias_bomb",
        GOOD
        + "x: &a [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]\n"
        + "".join(f"x{k}: &a{k} [{', '.join(['*a' if k == 0 else f'*a{k - 1}'] * 10)}]\n" for k in range(6)),
        None,
        ["too large after expanding aliases"],
    ),
    ("yaml_recursive_alias", GOOD + "x: &a [1, *a]\n", 20, ["recursive alias"]),
    ("yaml_deep", GOOD + "x: " + "[" * 100 + "]" * 100 + "\n", 20, ["nested more than"]),
    ("yaml_unknown_tag", _edit("      mass: 0.5", "      mass: !weird 0.5"), 16, ["mass", "constructor for the tag"]),
    (
        "yaml_python_tag",
        _edit("      mass: 0.5", "      mass: !!python/object/apply:os.system [ls]"),
        16,
        ["unsupported YAML tag"],
    ),
    ("yaml_nul", GOOD.replace("name: arm", "name: a\x00rm"), 1, ["U+0000 is not allowed"]),
    ("yaml_not_utf8", GOOD.replace("name: arm", "name: arm").encode().replace(b"j2", b"j\xe92", 1), 11, ["not UTF-8"]),
    ("yaml_merge_key_bad", GOOD + "x:\n  <<: 3\n", 21, ["merge key"]),
    # names and text that would break the generated package
    ("model_keyword", GOOD.replace("name: arm", "name: class"), 1, ["Python keyword"]),
    (
        "model_support_module",
        GOOD.replace("name: arm", "name: _support"),
        1,
        ["ASCII identifier starting with a letter"],
    ),
    ("model_double_underscore", GOOD.replace("name: arm", "name: a__b"), 1, ["double underscore"]),
    ("parameter_keyword", GOOD.replace("m1: 1.0", "m1: 1.0, lambda: 2.0"), 2, ["parameters.lambda", "keyword"]),
    ("parameter_reserved", GOOD.replace("m1: 1.0", "m1: 1.0, qd: 2.0"), 2, ["parameters.qd", "reserved"]),
    (
        "description_mapping",
        GOOD.replace("name: arm", "name: arm\ndescription: {a: 1}"),
        2,
        ["description", "expected text"],
    ),
    (
        "description_control",
        GOOD.replace("name: arm", 'name: arm\ndescription: "bell \\a"'),
        2,
        ["U+0007 is not allowed"],
    ),
    (
        "frame_kernel_collision",
        GOOD + "  - {name: qd_tip, parent: j2_link}\n",
        20,
        ["frames[1].name=qd_tip", "jacobian_dot_qd_tip"],
    ),
    (
        "frame_sanitized_collision",
        GOOD + "  - {name: t-ip, parent: j2_link}\n  - {name: t_ip, parent: j1_link}\n",
        21,
        ["t_ip", "same name"],
    ),
    ("actuation_no_joints", GOOD + "actuation:\n  joints: []\n  matrix: []\n", 21, ["at least one actuated joint"]),
    (
        "actuation_duplicate_motor",
        GOOD + "actuation:\n  joints: [j1, j2]\n  matrix: [[1, 0], [0, 1]]\n  motors: [m, m]\n",
        23,
        ["actuation.motors[1]=m", "duplicate motor name"],
    ),
    ("name_with_newline", _edit("  - name: j2", '  - name: "j\\n2"'), 11, ["joints[1].name='j\\n2'", "without spaces"]),
    ("name_with_control", _edit("  - name: j2", '  - name: "j\\x1b2"'), 11, ["U+001B is not allowed"]),
    (
        "too_many_joints",
        "name: big\njoints:\n" + "".join(f"  - {{name: j{k}, type: revolute, axis: [0, 0, 1]}}\n" for k in range(70)),
        2,
        ["at most 64"],
    ),
]


def _tree_hash(folder: Path) -> str:
    h = hashlib.sha256()
    for p in sorted(folder.rglob("*")):
        if p.is_file() and "__pycache__" not in p.parts:
            h.update(p.relative_to(folder).as_posix().encode())
            h.update(p.read_bytes())
    return h.hexdigest()


@pytest.fixture(scope="module")
def existing_output(tmp_path_factory):
    """A generated folder holding a good build of the same model name."""
    root = tmp_path_factory.mktemp("existing")
    good = root / "good.yaml"
    good.write_text(GOOD)
    assert main(["build", str(good), "--out", str(root / "gen")]) == 0
    return root / "gen"


def test_at_least_twenty_cases():
    assert len(CASES) >= 20


@pytest.mark.parametrize("case_id, text, line, fragments", CASES, ids=[c[0] for c in CASES])
def test_malformed_spec(tmp_path, capsys, existing_output, case_id, text, line, fragments):
    spec = tmp_path / "bad.yaml"
    spec.write_bytes(text if isinstance(text, bytes) else text.encode("utf-8"))
    before = _tree_hash(existing_output)
    code = main(["build", str(spec), "--out", str(existing_output)])
    captured = capsys.readouterr()
    message = captured.out + captured.err
    assert code == 2, message
    assert "Traceback" not in message
    expected_where = f"{spec}:{line} " if line else f"{spec}"
    assert expected_where in message, message
    errors = [ln for ln in message.splitlines() if "error:" in ln]
    assert len(errors) == 1, message  # one readable line
    for fragment in fragments:
        assert fragment in errors[0], (fragment, message)
    assert _tree_hash(existing_output) == before


def test_missing_spec_file_exits_2(tmp_path, capsys):
    assert main(["build", str(tmp_path / "nope.yaml"), "--out", str(tmp_path / "g")]) == 2
    assert "no such spec file" in capsys.readouterr().err
