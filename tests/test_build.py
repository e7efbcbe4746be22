"""The build: shipped specs pass the Pinocchio gate; determinism, incrementality, atomicity;
the committed generated/ is fresh; generated code needs neither SymPy nor CasADi."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from modelgen.build import build, default_specs
from modelgen.errors import VerificationError

ROOT = Path(__file__).resolve().parents[1]
SPECS = default_specs(ROOT)


def _files(folder: Path) -> dict[str, bytes]:
    return {
        p.relative_to(folder).as_posix(): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and "__pycache__" not in p.parts and p.suffix not in (".so", ".o")
    }


@pytest.fixture(scope="module")
def fresh(tmp_path_factory):
    """Every shipped spec built from scratch with the Pinocchio gate on."""
    out = tmp_path_factory.mktemp("fresh") / "generated"
    res = build(SPECS, out, verify=True, log=lambda m: None)
    return out, res


def test_every_shipped_spec_passes_the_gate(fresh):
    _, res = fresh
    assert not res.failed, res.failed
    assert len(res.built) == len(SPECS) >= 6


def test_build_is_deterministic(fresh, tmp_path):
    out, _ = fresh
    again = tmp_path / "generated"
    build(SPECS, again, verify=False, log=lambda m: None)
    assert _files(out) == _files(again)


def test_committed_generated_is_fresh(fresh):
    """Fails when generated/ is stale: rebuild with `modelgen build` and commit."""
    out, _ = fresh
    committed = _files(ROOT / "generated")
    built = _files(out)
    stale = sorted(k for k in set(built) | set(committed) if built.get(k) != committed.get(k))
    assert not stale, f"generated/ is stale in {stale[:5]}: run `modelgen build` and commit"


def test_unchanged_spec_is_not_rebuilt_and_changed_one_is(tmp_path):
    spec = tmp_path / "arm.yaml"
    spec.write_text((ROOT / "specs/seed003_planar_arm.yaml").read_text())
    out = tmp_path / "gen"
    assert build([spec], out, log=lambda m: None).built == ["seed003_planar_arm"]
    assert build([spec], out, log=lambda m: None).skipped == ["seed003_planar_arm"]
    spec.write_text(spec.read_text().replace("r1: 0.3", "r1: 0.35"))
    assert build([spec], out, log=lambda m: None).built == ["seed003_planar_arm"]
    man = json.loads((out / "seed003_planar_arm/manifest.json").read_text())
    assert man["p0"][0] == 0.35


def test_failed_verification_leaves_previous_output(tmp_path, monkeypatch):
    spec = tmp_path / "arm.yaml"
    spec.write_text((ROOT / "specs/seed003_planar_arm.yaml").read_text())
    out = tmp_path / "gen"
    build([spec], out, log=lambda m: None)
    before = _files(out)
    spec.write_text(spec.read_text().replace("r1: 0.3", "r1: 0.4"))
    import modelgen.crosscheck.verify as verify

    monkeypatch.setattr(verify, "verify_package", lambda *a, **k: {"M": 1.0})
    res = build([spec], out, log=lambda m: None)
    assert "seed003_planar_arm" in res.failed and "disagrees with Pinocchio" in res.failed["seed003_planar_arm"]
    assert _files(out) == before
    assert not [p for p in out.iterdir() if p.name.startswith(".stage")]


def test_failed_derivation_leaves_previous_output(tmp_path, monkeypatch):
    spec = tmp_path / "arm.yaml"
    spec.write_text((ROOT / "specs/seed003_planar_arm.yaml").read_text())
    out = tmp_path / "gen"
    build([spec], out, log=lambda m: None)
    before = _files(out)
    import modelgen.codegen.package as package

    def boom(*a, **k):
        raise VerificationError("simulated failure while writing")

    monkeypatch.setattr(package, "package_files", boom)
    res = build([spec], out, force=True, log=lambda m: None)
    assert res.failed
    assert _files(out) == before


def test_generated_imports_without_sympy_or_casadi():
    code = (
        "import sys, numpy as np\n"
        "from generated import seed000_finger as f, panda\n"
        "f.M(np.zeros(f.NQ)); panda.tau(np.zeros(7), np.zeros(7), np.zeros(7))\n"
        "bad = [m for m in ('sympy', 'casadi', 'modelgen', 'pinocchio') if m in sys.modules]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True)


def test_manifest_lists_kernels_and_hash():
    man = json.loads((ROOT / "generated/seed000_finger/manifest.json").read_text())
    import hashlib

    assert man["spec_sha256"] == hashlib.sha256((ROOT / "specs/seed000_finger.yaml").read_bytes()).hexdigest()
    names = {k["name"] for k in man["kernels"]}
    assert {"M", "C", "G", "tau", "friction", "M_drive", "M_reduced", "fk_tip", "jacobian_tip"} <= names
    assert all(k["ops"] >= 0 for k in man["kernels"])
    assert man["param_names"][0] == "l2"


def test_build_cli_reports_and_skips(tmp_path):
    out = tmp_path / "gen"
    cmd = [sys.executable, "-m", "modelgen", "build", "specs/seed003_planar_arm.yaml", "--out", str(out)]
    first = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=True)
    assert "verified" in first.stdout
    second = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=True)
    assert "up to date" in second.stdout


def test_verify_cli_prints_table():
    r = subprocess.run(
        [sys.executable, "-m", "modelgen", "verify", "specs/seed003_planar_arm.yaml", "--states", "3"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "| M |" in r.stdout and "yes" in r.stdout


def test_legacy_shared_support_is_removed_once_no_package_needs_it(tmp_path):
    """Output folders of older generators held ``_support.py``/``_c_support.py`` beside the
    packages; a package kept after a failed rebuild still imports them, so they go only when
    every package is self-contained."""
    spec = tmp_path / "arm.yaml"
    spec.write_text((ROOT / "specs/seed003_planar_arm.yaml").read_text())
    out = tmp_path / "gen"
    out.mkdir()
    legacy = {
        "_support.py": '"""Argument checks ...\n\nDO NOT EDIT: written by modelgen.\n"""\n',
        "_c_support.py": '"""DO NOT EDIT: copied by modelgen build from modelgen/codegen/c_runtime.py.\n"""\n',
    }
    for name, text in legacy.items():
        (out / name).write_text(text)
    old = out / "old_model"  # an older package whose spec is not built this time
    old.mkdir()
    (old / "__init__.py").write_text("from .._support import call as _call, select as _select\n")
    assert build([spec], out, verify=False, log=lambda m: None).built == ["seed003_planar_arm"]
    assert all((out / name).is_file() for name in legacy)
    (old / "__init__.py").unlink()
    old.rmdir()
    assert build([spec], out, verify=False, log=lambda m: None, force=True).built == ["seed003_planar_arm"]
    assert not any((out / name).exists() for name in legacy)
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == ["__init__.py", "seed003_planar_arm"]


def test_a_model_named_like_a_package_module_is_no_neighbour_problem(tmp_path):
    """Support modules live inside each package: a model called ``c_backend`` or ``support`` sits
    beside others without shadowing anything they import."""
    text = (ROOT / "specs/seed003_planar_arm.yaml").read_text()
    specs = []
    for name in ("support", "c_backend", "kernels"):
        path = tmp_path / f"{name}.yaml"
        path.write_text(text.replace("name: seed003_planar_arm", f"name: {name}"))
        specs.append(path)
    out = tmp_path / "models"
    assert sorted(build(specs, out, verify=False, log=lambda m: None).built) == ["c_backend", "kernels", "support"]
    code = (
        "import numpy as np\nfrom models import support, c_backend, kernels\n"
        "print(float(abs(support.M(np.ones(2)) - kernels.M(np.ones(2))).max()), c_backend.NAME)"
    )
    res = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert res.stdout.split() == ["0.0", "c_backend"]


def test_printers_are_found_by_name_in_a_fresh_process():
    code = (
        "from modelgen.codegen import printer\n"
        "print(printer('c').name, printer('numpy').name)\n"
        "try:\n    printer('fortran')\nexcept KeyError as e:\n    print('unknown' in str(e))\n"
    )
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert res.stdout.split() == ["c", "numpy", "True"]
