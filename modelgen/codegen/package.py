"""Files of one generated model package, written from a :class:`modelgen.ir.Package` description.

A package is self-contained: ``__init__.py`` (the public API), ``_kernels.py`` (the NumPy
printer's routines), ``_support.py`` (argument checks and dispatch), the C files of
:mod:`modelgen.codegen.c_package` (``<name>.h``, ``<name>.c``, ``example.c``, ``c_backend.py``,
``_c_support.py``), one ``<kernel>.casadi`` per kernel of :func:`casadi_routines` (the
serialized ``casadi.Function`` of :mod:`modelgen.codegen.casadi_writer`, loaded by the package's
``casadi_function`` only when asked for) and ``manifest.json``. It imports only NumPy, the
standard library and its own modules, so the folder works wherever it is copied (``import <name>``
with its parent folder on ``sys.path``, or ``from <folder> import <name>``). Text only (the CasADi
files are ASCII): writing and compiling are the build's job.
"""

from __future__ import annotations

import hashlib
import json

from modelgen.codegen import c_package, casadi_writer, printer
from modelgen.codegen.printer import Header
from modelgen.codegen.python_api import Backend, api_functions, api_groups, argument_checks, constants, scalar_suffix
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
        **casadi_writer.casadi_files(casadi_routines(pkg.routines)),
    }
    extra = dict(
        extra_manifest or {}, c=c_package.manifest_entry(pkg.name), casadi=_casadi_entry(pkg), files=file_hashes(files)
    )
    files["manifest.json"] = json.dumps(manifest(pkg, version, fingerprint, extra), indent=1, sort_keys=True) + "\n"
    return files


# kernels not shipped as CasADi functions: the partial derivatives of other kernels, which a CasADi user
# takes by CasADi's own AD of the shipped function (casadi.jacobian, Opti, acados); they would double the size
CASADI_LEFT_OUT = ("_derivatives",)


def casadi_routines(routines) -> list[Routine]:
    """The routines shipped as serialized CasADi functions: the public ones but the partial derivatives.

    Parameters
    ----------
    routines : sequence of Routine
        The package's routines.

    Returns
    -------
    list of Routine
        Those with an ``api`` whose name contains none of :data:`CASADI_LEFT_OUT`, in build order.
    """
    return [r for r in routines if r.api is not None and not any(m in r.name for m in CASADI_LEFT_OUT)]


def _casadi_entry(pkg: Package) -> dict:
    shipped = {r.name for r in casadi_routines(pkg.routines)}
    return {
        "files": "<kernel>.casadi (casadi.Function.load)",
        "kernels": [r.name for r in pkg.routines if r.name in shipped],
        "left_out": [r.name for r in pkg.routines if r.name not in shipped],
    }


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
    """Text of ``__init__.py``: docstring, constants, the public functions, ``casadi_function`` and ``c_backend``.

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
        "Into CasADi: casadi_function(name, frame=None) returns a kernel as a casadi.Function, loaded",
        "from its file <kernel>.casadi in this folder (casadi.Function.load(path) reads it too). CasADi",
        "is imported only then: the rest of the package needs only NumPy.",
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
    lines += casadi_loader(pkg)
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


CASADI_DOC = """One kernel as a ``casadi.Function``, loaded from its serialized file (needs CasADi).

The file is ``<kernel>.casadi`` in this package's folder; ``casadi.Function.load(path)`` reads it
too. Inputs are column vectors named like the arguments of the NumPy function of the same name,
``p`` included (no default: pass P0 or your own); outputs are its results as matrices (n×1 or
rows×cols, a scalar 1×1; an output named like an input ends in ``_out``), zeros that are zero for
every state are structural. The partial-derivative kernels are left out: differentiate these
functions with CasADi (``casadi.jacobian``, Opti, acados).

Parameters
----------
name : str
    A public function name (e.g. ``'M'``, ``'forward_dynamics'``, ``'fk'``) or a kernel name
    in CASADI_KERNELS (e.g. ``'fk_<frame>'``).
frame : str, optional
    For a function with a ``frame=`` keyword: one of FRAMES (default: that function's default).

Returns
-------
casadi.Function
    The kernel, named like it, with named inputs and outputs.

Raises
------
ImportError
    CasADi is not installed.
ValueError
    An unknown name or frame, or a frame for a function without one.
"""


def casadi_loader(pkg: Package) -> list[str]:
    """Source lines of ``CASADI_KERNELS`` and ``casadi_function`` in a package's ``__init__.py``.

    Parameters
    ----------
    pkg : Package
        The model's package description.

    Returns
    -------
    list of str
        Lines of Python source.
    """
    shipped = casadi_routines(pkg.routines)
    table = {}
    for name, group in api_groups(shipped).items():
        if group[0].api.frame is None:
            table[name] = group[0].name
        else:
            frames = [r.api.frame for r in group]
            default = pkg.default_frame if pkg.default_frame in frames else frames[0]
            table[name] = (default, {r.api.frame: r.name for r in sorted(group, key=lambda r: r.api.frame)})
    return [
        f"CASADI_KERNELS = {tuple(r.name for r in shipped)!r}  # each in <kernel>.casadi, see casadi_function",
        f"_CASADI_BY_NAME = {table!r}",
        "",
        "",
        "def casadi_function(name, frame=None):",
        "    " + py_docstring(CASADI_DOC.rstrip(), indent="    "),
        "    import importlib",
        "    import os",
        "",
        "    try:",
        "        casadi = importlib.import_module('casadi')",
        "    except ImportError:",
        "        raise ImportError(",
        "            f'{NAME}.casadi_function needs CasADi (pip install casadi); the rest of {NAME} needs only NumPy'",
        "        ) from None",
        "    entry = _CASADI_BY_NAME.get(name, name if name in CASADI_KERNELS else None)",
        "    if entry is None:",
        "        raise ValueError(",
        "            f'no CasADi function {name!r} in {NAME} (partial-derivative kernels are left out: differentiate '",
        "            f'with CasADi); known: {\", \".join(_CASADI_BY_NAME)}'",
        "        )",
        "    if isinstance(entry, tuple):",
        "        entry = _select(entry[1], entry[0] if frame is None else frame, name)",
        "    elif frame is not None:",
        "        raise ValueError(f'{name} has no frame= keyword (got frame={frame!r})')",
        "    return casadi.Function.load(os.path.join(os.path.dirname(os.path.abspath(__file__)), entry + '.casadi'))",
        "",
        "",
    ]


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
