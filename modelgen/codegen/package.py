"""Files of one generated model package, written from a :class:`modelgen.ir.Package` description.

A package is self-contained: ``__init__.py`` (the public API), ``_kernels.py`` (the NumPy
printer's routines), ``_support.py`` (argument checks and dispatch), the C files of
:mod:`modelgen.codegen.c_package` (``<name>.h``, ``<name>.c``, ``example.c``, ``c_backend.py``,
``_c_support.py``) and ``manifest.json``. It imports only NumPy, the standard library and its own
modules, so the folder works wherever it is copied (``import <name>`` with its parent folder on
``sys.path``, or ``from <folder> import <name>``). Text only: writing and compiling are the
build's job.
"""

from __future__ import annotations

import hashlib
import json

from modelgen.codegen import c_package, printer
from modelgen.codegen.printer import Header
from modelgen.codegen.python_api import Backend, api_functions, argument_checks, constants, scalar_suffix
from modelgen.codegen.support_template import SUPPORT
from modelgen.codegen.text import py_docstring
from modelgen.ir import Package, Routine


def package_files(pkg: Package, version: str, fingerprint: str, extra_manifest: dict | None = None) -> dict[str, str]:
    """Every file of the package of ``pkg``.

    Parameters
    ----------
    pkg : Package
        The model's package description.
    version : str
        modelgen version (stated in every file).
    fingerprint : str
        Generator fingerprint (manifest; a changed generator rebuilds every model).
    extra_manifest : dict, optional
        Further manifest entries (e.g. ``urdf_sha256``).

    Returns
    -------
    dict
        File name → text; ``manifest.json`` lists the sha256 of every other file.
    """
    header = Header(pkg.name, f"Kernels of the {pkg.name} model.", version, pkg.source, pkg.spec_sha256)
    files = {
        "__init__.py": init_text(pkg, version),
        **printer("numpy").files(list(pkg.routines), header),
        "_support.py": SUPPORT,
        **c_package.c_files(pkg, version),
    }
    extra = dict(extra_manifest or {}, c=c_package.manifest_entry(pkg.name), files=file_hashes(files))
    files["manifest.json"] = json.dumps(manifest(pkg, version, fingerprint, extra), indent=1, sort_keys=True) + "\n"
    return files


def file_hashes(files: dict[str, str]) -> dict[str, str]:
    """sha256 of every generated file but the manifest, by file name (the build's integrity check).

    Parameters
    ----------
    files : dict of str to str
        File name → text (without ``manifest.json``).

    Returns
    -------
    dict of str to str
        File name → hexadecimal sha256 of its UTF-8 text, sorted by name.
    """
    return {name: hashlib.sha256(text.encode("utf-8")).hexdigest() for name, text in sorted(files.items())}


def manifest(pkg: Package, version: str, fingerprint: str, extra: dict | None = None) -> dict:
    """The JSON-able manifest: provenance, names, parameters, frames, kernels and model facts.

    Parameters
    ----------
    pkg : Package
        The model's package description.
    version : str
        modelgen version.
    fingerprint : str
        Generator fingerprint.
    extra : dict or None, optional
        Further entries, added last (e.g. ``c``, ``files``, ``urdf_sha256``).

    Returns
    -------
    dict
        The content of ``manifest.json``.
    """
    facts = {k: v for k, v in pkg.manifest.items() if k != "tools"}
    data = {
        "model": pkg.name,
        "spec": pkg.source,
        "spec_sha256": pkg.spec_sha256,
        "generator": {"modelgen": version, "fingerprint": fingerprint, **pkg.manifest.get("tools", {})},
        "joint_names": list(pkg.joint_names),
        "param_names": list(pkg.param_names),
        "p0": list(pkg.p0),
        "parameter_sets": {k: list(v) for k, v in pkg.parameter_sets.items()},
        "frames": list(pkg.frames),
        "kernels": [_kernel_entry(r) for r in pkg.routines],
        **facts,
    }
    data.update(extra or {})
    return data


def _kernel_entry(r: Routine) -> dict:
    return {
        "name": r.name,
        "inputs": {a.name: list(a.shape) for a in r.inputs},
        "output": list(r.outputs[0].shape),
        "ops": r.op_count,
    }


def _numpy_body(r: Routine, ins, pair: str, framed: bool) -> list[str]:
    kernels = f"*{pair}" if framed else pair
    return [f"    return _call({kernels}, {argument_checks(r)}){scalar_suffix(r)}"]


NUMPY = Backend(kernels=lambda r: (f"_k.{r.name}_s", f"_k.{r.name}_b"), body=_numpy_body)


def init_text(pkg: Package, version: str) -> str:
    """Text of ``__init__.py``: docstring, constants, the public functions and ``c_backend``.

    Parameters
    ----------
    pkg : Package
        The model's package description.
    version : str
        modelgen version (stated in the docstring).

    Returns
    -------
    str
        Python source of the package's ``__init__.py``.
    """
    doc = [
        f"{pkg.name}: generated dynamics model.",
        "",
        pkg.description.strip() or "Generated from the spec below.",
        "",
        "Units: SI and radians. Every function takes one state (shape (n,)) or a batch (shape",
        "(..., n)) and returns matching leading dimensions. p is the parameter vector (PARAM_NAMES).",
        "",
        f"DO NOT EDIT: generated by modelgen {version} from {pkg.source} (sha256 {pkg.spec_sha256}).",
        "",
    ]
    lines = [
        py_docstring("\n".join(doc)),
        "",
        "import numpy as _np",
        "",
        "from . import _kernels as _k",
        "from ._support import call as _call, select as _select",
        "",
    ]
    lines += constants(pkg)
    lines += ["", ""]
    lines += api_functions(pkg.routines, pkg.default_frame, NUMPY)
    lines += [
        "def __getattr__(name):",
        '    """``c_backend``: the same functions evaluated by the compiled C kernels (loaded on first use)."""',
        "    if name == 'c_backend':",
        "        import importlib",
        "        return importlib.import_module(__name__ + '.c_backend')",
        "    raise AttributeError(f'module {__name__!r} has no attribute {name!r}')",
        "",
        "",
    ]
    return "\n".join(lines).rstrip() + "\n"


def top_init_text() -> str:
    """Text of the output folder's ``__init__.py`` (``from generated import <name>``).

    Returns
    -------
    str
        Python source (a docstring only).
    """
    return (
        '"""Generated model packages (one self-contained sub-package per spec). DO NOT EDIT: written by '
        'modelgen build.\n\nImport a model as ``from generated import <name>``.\n"""\n'
    )
