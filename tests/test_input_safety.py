"""No spec text can execute: hostile names, descriptions and file paths reach generated Python, C,
JSON and Markdown only escaped; the package imports, compiles and keeps the text verbatim."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from modelgen.build import build
from modelgen.codegen.c_runtime import find_compiler
from modelgen.codegen.text import c_comment, c_string, markdown, py_docstring
from modelgen.packages import import_staged
from modelgen.show import show

ROOT = Path(__file__).resolve().parents[1]


def _payload(marker: Path, tag: str) -> str:
    """Python that creates ``marker``.<tag> if it ever runs, wrapped in quote and comment breakers."""
    code = f"open({str(marker) + '.' + tag!r},'w').close()"
    return f"x\"\"\"\n{code}\n\"\"\"'''\n{code}\n'''*/ #error {tag} /* ??/\n\\"


def _hostile_spec(marker: Path) -> str:
    """A valid spec whose every free-text field breaks out of quotes and comments."""

    # names may not hold spaces or control characters, but quotes, backslashes and */ they may
    def name(tag):
        return f'n{tag}"""+open({str(marker) + "." + tag!r},"w").close()#*/\\\\??/\'\'\''

    desc = json.dumps(_payload(marker, "description"))
    return f"""\
name: hostile
description: {desc}
parameters: {{l1: 0.3}}
joints:
  - name: {json.dumps(name("joint1"))}
    child: {json.dumps(name("link1"))}
    type: revolute
    axis: [0, 0, 1]
    inertial: {{mass: 1.0, com: [l1, 0, 0], inertia: {{ixx: 0.01, iyy: 0.01, izz: 0.01}}}}
  - name: {json.dumps(name("joint2"))}
    child: {json.dumps(name("link2"))}
    type: revolute
    axis: [0, 1, 0]
    origin: {{xyz: [l1, 0, 0]}}
    inertial: {{mass: 0.5, inertia: {{ixx: 0.01, iyy: 0.01, izz: 0.01}}}}
frames:
  - {{name: {json.dumps(name("frame"))}, parent: {json.dumps(name("link2"))}, xyz: [0.1, 0, 0]}}
actuation:
  joints: [{json.dumps(name("joint1"))}, {json.dumps(name("joint2"))}]
  matrix: [[1, 1], [-1, 1]]
"""


@pytest.fixture(scope="module")
def hostile(tmp_path_factory):
    base = tmp_path_factory.mktemp("safety")
    marker = base / "RAN"
    folder = base / 'dir"""q*' / "r\\'s??"  # the spec path itself holds """, */ (with the next /), \ and ??
    folder.mkdir(parents=True)
    spec = folder / "hostile.yaml"
    spec.write_text(_hostile_spec(marker), encoding="utf-8")
    out = base / "gen"
    res = build([spec], out, verify=True, compile_c=find_compiler() is not None, log=lambda m: None)
    return spec, out, marker, res


def _ran(marker: Path) -> list[str]:
    return sorted(p.name for p in marker.parent.glob(marker.name + "*"))


def test_hostile_text_builds_passes_the_gate_and_runs_nothing(hostile):
    spec, out, marker, res = hostile
    assert res.built == ["hostile"], res.failed
    pkg = import_staged(out, "hostile")
    assert _ran(marker) == []
    assert _payload(marker, "description") in pkg.__doc__  # kept verbatim, only escaped
    assert str(spec.parent) in pkg.__doc__ or spec.name in pkg.__doc__
    frame = next(f for f in pkg.FRAMES if f.startswith("nframe"))
    q = np.array([0.3, -0.2])
    pose = pkg.fk(q, frame=frame)
    assert pose.shape == (4, 4) and np.isfinite(pose).all()
    assert pkg.JOINT_NAMES[0].startswith('njoint1"""')
    for text in (out / "hostile").glob("*.py"):
        ast.parse(text.read_text(encoding="utf-8"))  # every generated module is valid Python
    manifest = json.loads((out / "hostile/manifest.json").read_text(encoding="utf-8"))
    assert manifest["joint_names"] == list(pkg.JOINT_NAMES)
    assert _ran(marker) == []


@pytest.mark.skipif(find_compiler() is None, reason="no C compiler")
def test_hostile_text_c_compiles_strictly_and_agrees(hostile):
    spec, out, marker, _ = hostile
    folder = out / "hostile"
    cc = find_compiler()
    strict = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-Wcomment", "-Wtrigraphs", "-trigraphs"]
    for src in ("hostile.c", "example.c"):
        subprocess.run(cc + strict + ["-c", src, "-o", "/dev/null"], cwd=folder, check=True, capture_output=True)
    pkg = import_staged(out, "hostile")
    frame = next(f for f in pkg.FRAMES if f.startswith("nframe"))
    q = np.array([0.3, -0.2])
    np.testing.assert_allclose(pkg.c_backend.jacobian(q, frame=frame), pkg.jacobian(q, frame=frame), atol=1e-12)
    assert _ran(marker) == []


def test_hostile_text_show_and_verify(hostile):
    spec, out, marker, _ = hostile
    report = show(spec, "markdown", out)
    assert "\n#error" not in report and "\n```" not in report.split("## M")[0]
    r = subprocess.run(
        [sys.executable, "-m", "modelgen", "verify", str(spec), "--states", "2"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    assert _ran(marker) == []


@pytest.mark.parametrize("name", ["class", "_support", "__init__", "a__b", "x" * 65, "1abc", "a-b", "névé"])
def test_model_names_that_break_a_package_are_rejected(tmp_path, name):
    text = _hostile_spec(tmp_path / "RAN").replace("name: hostile", f"name: {json.dumps(name)}")
    spec = tmp_path / "s.yaml"
    spec.write_text(text, encoding="utf-8")
    r = subprocess.run(
        [sys.executable, "-m", "modelgen", "build", str(spec), "--out", str(tmp_path / "g"), "--no-c"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and "Traceback" not in r.stderr + r.stdout
    assert f"{spec}:1 name=" in r.stdout + r.stderr


@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.text())
def test_py_docstring_is_a_literal_of_exactly_the_text(text):
    literal = py_docstring(text)
    tree = ast.parse(literal)
    assert len(tree.body) == 1 and isinstance(tree.body[0].value, ast.Constant)
    assert tree.body[0].value.value == text


@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.text())
def test_c_comment_and_string_cannot_escape(text):
    body = c_comment(text)
    assert "*/" not in body and "/*" not in body and "\\" not in body and "??" not in body
    assert all(ch.isprintable() for ch in body)
    lit = c_string(text)
    assert lit.isascii() and '"' not in lit.replace('\\"', "") and "??" not in lit


@pytest.mark.skipif(find_compiler() is None, reason="no C compiler")
def test_c_escapes_compile_to_the_text(tmp_path):
    """Comments of hostile text compile under -Werror, and the string literals print the text back."""
    texts = [
        "*/ int x; /*",
        "a */ b",
        "/* nested",
        "??/\nsplice",
        "back\\\nslash",
        "??=??(??)",
        "tab\tand\0nul",
        "%s %n",
        "é ü ∂ 𝔸",
        '"quoted"',
        "end *",
        "/ start",
        "*//*",
        "\x7f\x1b[31m",
    ]
    lines = ["#include <stdio.h>", "int main(void)", "{"]
    for t in texts:
        lines += [f"    /* {c_comment(t)} */", f'    fputs("{c_string(t)}", stdout);', '    fputs("\\n--\\n", stdout);']
    lines += ["    return 0;", "}"]
    (tmp_path / "t.c").write_text("\n".join(lines) + "\n", encoding="utf-8")
    cc = find_compiler()
    subprocess.run(
        cc + ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-trigraphs", "-o", "t", "t.c"],
        cwd=tmp_path,
        check=True,
        capture_output=True,
    )
    printed = subprocess.run([str(tmp_path / "t")], capture_output=True, check=True).stdout
    chunks = printed.split(b"\n--\n")[:-1]
    assert len(chunks) == len(texts)
    for t, got in zip(texts, chunks):
        assert got == t.encode("utf-8").split(b"\0")[0]  # fputs stops at NUL, as C strings do


@settings(max_examples=200, deadline=None, derandomize=True)
@given(st.text())
def test_markdown_text_adds_no_markup(text):
    out = markdown(text)
    assert "\n" not in out and not out.startswith(("-", "+", "=", ">"))
    assert not (out[:1].isdigit() and out.lstrip("0123456789")[:1] in (".", ")"))
    i = 0
    while i < len(out):  # outside backslash pairs no markup character is left
        if out[i] == "\\":
            i += 2
            continue
        assert out[i] not in "`*_[]<>|&#$", (text, out)
        i += 1


ONE_DOF = """\
name: pendulum
joints:
  - {name: j1, type: revolute, axis: [0, 0, 1],
     inertial: {mass: 1.0, com: [0.2, 0, 0], inertia: {ixx: 0.01, iyy: 0.01, izz: 0.01}}}
"""


@pytest.fixture(scope="module")
def pendulum(tmp_path_factory):
    folder = tmp_path_factory.mktemp("pendulum")
    (folder / "pendulum.yaml").write_text(ONE_DOF)
    res = build([folder / "pendulum.yaml"], folder / "g", verify=False, compile_c=True, log=lambda m: None)
    assert res.built == ["pendulum"], res.failed
    return import_staged(folder / "g", "pendulum")


@pytest.mark.skipif(find_compiler() is None, reason="no C compiler")
@pytest.mark.parametrize(
    "value, error",
    [
        (0.3, ValueError),
        (np.float64(0.3), ValueError),
        (np.array(0.3), ValueError),  # scalars: q has shape (..., 1)
        (np.array([0.3 + 1j]), TypeError),
        ([0.3 + 0j], TypeError),
        (np.array([True]), TypeError),
        (["0.3"], TypeError),
        (np.array([None]), TypeError),
        (np.zeros(2), ValueError),
        (np.zeros((3, 2)), ValueError),
    ],
)
def test_numpy_and_c_backends_reject_the_same_inputs(pendulum, value, error):
    pkg = pendulum
    for backend in (pkg, pkg.c_backend):
        with pytest.raises(error, match="^q: expected"):
            backend.M(value)
    for ok in ([0.3], np.array([0.3]), np.array([1]), np.array([[0.3], [0.1]], dtype=np.float32)):
        np.testing.assert_allclose(pkg.c_backend.M(ok), pkg.M(ok), rtol=1e-12)


@pytest.mark.parametrize("states", ["0", "-3", "many"])
def test_verify_needs_at_least_one_state(states):
    r = subprocess.run(
        [sys.executable, "-m", "modelgen", "verify", "specs/seed003_planar_arm.yaml", "--states", states],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and "--states" in r.stderr and "Traceback" not in r.stderr
