"""Golden text of generated Python: the NumPy printer's M and G of a 1-joint pendulum and the whole
``__init__.py`` of its package (the public API every backend shares). A change to either is a
change users see: review the diff, then rewrite the files with ``MODELGEN_UPDATE_GOLDEN=1``."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest

from modelgen.codegen import printer
from modelgen.codegen.package import package_files
from modelgen.codegen.printer import Header
from modelgen.derive import derive
from modelgen.derive.describe import describe
from modelgen.spec.load import load_spec
from tests.test_c_backend import PENDULUM

GOLDEN = Path(__file__).parent / "golden"
VERSION = "0.0.golden"  # fixed, so a version bump is not a golden change


@pytest.fixture(scope="module")
def pendulum():
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "pendulum.yaml"
        path.write_text(PENDULUM)
        return describe(derive(load_spec(path, "specs/pendulum.yaml")))


def _check(name: str, text: str) -> None:
    path = GOLDEN / name
    if os.environ.get("MODELGEN_UPDATE_GOLDEN"):
        path.write_text(text, encoding="utf-8")
    assert path.read_text(encoding="utf-8") == text, f"{name} changed: review, then MODELGEN_UPDATE_GOLDEN=1"


def test_numpy_printer_golden(pendulum):
    routines = [r for r in pendulum.routines if r.name in ("M", "G")]
    header = Header("pendulum", "Kernels of the pendulum model.", VERSION, pendulum.source, "0" * 64)
    _check("pendulum_kernels_M_G.py", printer("numpy").files(routines, header)["_kernels.py"])


def test_package_init_golden(pendulum):
    files = package_files(pendulum, VERSION, "f" * 16)
    _check("pendulum__init__.py", files["__init__.py"])
    compile(files["__init__.py"], "__init__.py", "exec")
