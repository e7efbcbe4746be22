"""The Python API of a model package, written once for every backend.

:func:`api_functions` writes one public function per :class:`~modelgen.ir.Api` name (routines
that differ by frame share a ``frame=`` dispatch table); a :class:`Backend` says how a function
reaches its kernels: the NumPy package calls the printed ``_kernels`` functions, the C backend
the compiled library. :func:`constants` writes the module constants both share.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from modelgen.codegen.text import py_docstring
from modelgen.ir import Arg, Package, Routine

SCALAR_SUFFIX = "[..., 0][()]"  # a (…, 1) result as a scalar (a float for one state)
LIMIT_CONSTANTS = {"q_min": "Q_MIN", "q_max": "Q_MAX", "qd_max": "QD_MAX", "tau_max": "TAU_MAX"}


@dataclass(frozen=True)
class Backend:
    """How the public functions of one module reach their kernels.

    Parameters
    ----------
    kernels : callable
        ``kernels(routine)`` → the pair of expressions (single-state kernel, batch kernel).
    body : callable
        ``body(routine, inputs, pair, framed)`` → the lines of a function body; ``pair`` is the
        source of the (single, batch) pair: two names, or (``framed``) a frame-table lookup that
        returns the pair.
    note : str
        A sentence added to every function's docstring (e.g. which backend evaluates it).
    """

    kernels: Callable[[Routine], tuple[str, str]]
    body: Callable[[Routine, list[Arg], str, bool], list[str]]
    note: str = ""


def api_groups(routines) -> dict[str, list[Routine]]:
    """Routines by public function name (several when they differ by frame), in build order.

    Parameters
    ----------
    routines : sequence of Routine
        The package's routines; those without an ``api`` are left out.

    Returns
    -------
    dict of str to list of Routine
        Public function name → its routines.
    """
    groups: dict[str, list[Routine]] = {}
    for r in routines:
        if r.api is not None:
            groups.setdefault(r.api.name, []).append(r)
    return groups


def argument_checks(r: Routine) -> str:
    """``(value, size, name)`` triples of a call, the parameter vector last.

    Parameters
    ----------
    r : Routine
        The routine.

    Returns
    -------
    str
        Python source of the triples, comma-separated.
    """
    ins = [a for a in r.inputs if a.name != "p"]
    return ", ".join([f"({a.name}, {a.size}, {a.name!r})" for a in ins] + ["(p, NP, 'p')"])


def scalar_suffix(r: Routine) -> str:
    """What turns the routine's result into the public function's (a scalar for scalar APIs).

    Parameters
    ----------
    r : Routine
        The routine.

    Returns
    -------
    str
        ``SCALAR_SUFFIX`` for a scalar API, else ``""``.
    """
    return SCALAR_SUFFIX if r.api is not None and r.api.scalar else ""


def api_functions(routines, default_frame: str | None, backend: Backend) -> list[str]:
    """Source lines of the public functions of ``routines``.

    Parameters
    ----------
    routines : sequence of Routine
        The package's routines; those without an ``api`` stay private.
    default_frame : str or None
        Default of ``frame=`` where the group has that frame (else the group's first frame).
    backend : Backend
        How the functions call their kernels.

    Returns
    -------
    list of str
        Lines of Python source.
    """
    out = []
    for name, group in api_groups(routines).items():
        first = group[0]
        ins = [a for a in first.inputs if a.name != "p"]
        sig = ", ".join([a.name for a in ins] + ["p=P0"])
        frames = [r.api.frame for r in group] if first.api.frame is not None else []
        default = default_frame if default_frame in frames else (frames[0] if frames else None)
        doc = "    " + py_docstring(docstring(first, default, backend.note), indent="    ")
        if first.api.frame is not None:
            table = ", ".join(
                f"{r.api.frame!r}: ({', '.join(backend.kernels(r))})" for r in sorted(group, key=lambda r: r.api.frame)
            )
            out += [
                f"_{name.upper()}_BY_FRAME = {{{table}}}",
                "",
                "",
                f"def {name}({sig}, frame={default!r}):",
                doc,
                *backend.body(first, ins, f"_select(_{name.upper()}_BY_FRAME, frame, {name!r})", True),
                "",
                "",
            ]
        else:
            out += [
                f"def {name}({sig}):",
                doc,
                *backend.body(first, ins, ", ".join(backend.kernels(first)), False),
                "",
                "",
            ]
    return out


def docstring(r: Routine, default_frame: str | None, note: str = "") -> str:
    """The numpydoc docstring of a public function, from its routine's Api and argument docs.

    Parameters
    ----------
    r : Routine
        The routine (the first of its group when several differ by frame).
    default_frame : str or None
        The default of ``frame=`` (None: the function has no ``frame`` keyword).
    note : str
        A further sentence for the extended summary.

    Returns
    -------
    str
        Summary (the first sentence of the Api doc), extended summary, Parameters and Returns.
    """
    summary, _, rest = r.api.doc.partition(". ")
    summary = summary if summary.endswith(".") else summary + "."
    lines = [summary, ""]
    extended = " ".join(s for s in (rest.strip(), note) if s)
    if extended:
        lines += [extended, ""]
    lines += ["Parameters", "----------"]
    for a in r.inputs:
        if a.name == "p":
            lines += [
                f"p : array_like, shape ({a.size},) or (..., {a.size}), optional",
                "    Parameter vector in PARAM_NAMES order (default P0).",
            ]
        else:
            lines += [f"{a.name} : array_like, shape ({a.size},) or (..., {a.size})", f"    {_sentence(a.doc, a.name)}"]
    if default_frame is not None:
        lines += ["frame : str, optional", f"    One of FRAMES (default {default_frame!r})."]
    lines += ["", "Returns", "-------"]
    if len(r.outputs) == 1:
        shape = "(...)" if r.api.scalar else "(..., " + ", ".join(str(s) for s in r.outputs[0].shape) + ")"
        lines += [
            f"ndarray, shape {shape}",
            "    One result per leading index" + (" (a float for one state)." if r.api.scalar else "."),
        ]
    else:  # a tuple, one entry per output (named by the routine's outputs)
        for o in r.outputs:
            lines += [
                f"{o.name} : ndarray, shape (..., {', '.join(str(s) for s in o.shape)})",
                f"    {_sentence(o.doc, o.name) if o.doc else 'One result per leading index.'}",
            ]
    return "\n".join(lines)


def _sentence(doc: str, name: str) -> str:
    """An argument's doc as a capitalized sentence (its unit when that is all it says)."""
    text = doc.removeprefix(f"{name}: ").strip() or "Values"
    text = f"Unit: {text}" if text in ("rad or m", "rad/s or m/s", "rad/s² or m/s²") else text
    return text[0].upper() + text[1:] + ("" if text.endswith(".") else ".")


def constants(pkg: Package) -> list[str]:
    """Module constants of a package (sizes, names, defaults, maps, limits, family constants).

    Parameters
    ----------
    pkg : Package
        The model's package description.

    Returns
    -------
    list of str
        Lines of Python source.
    """
    lines = [
        f"NAME = {pkg.name!r}",
        f"SPEC_SHA256 = {pkg.spec_sha256!r}",
        f"NQ = {pkg.nq}",
        f"JOINT_NAMES = {pkg.joint_names!r}",
        f"PARAM_NAMES = {pkg.param_names!r}",
        f"NP = {len(pkg.param_names)}",
        f"P0 = _np.array({list(pkg.p0)!r})",
        "P0.flags.writeable = False",
        "PARAMETER_SETS = {" + ", ".join(f"{k!r}: _np.array({list(v)!r})" for k, v in pkg.parameter_sets.items()) + "}",
        f"FRAMES = {pkg.frames!r}",
        f"GRAVITY_DEFAULT = {pkg.gravity!r}",
    ]
    for cs in pkg.coordinates:
        if cs.kind == "reduced":
            lines += [
                f"NQ_REDUCED = {len(cs.names)}",
                f"REDUCED_NAMES = {cs.names!r}",
                f"REDUCTION_MAP = _np.array({_lists(cs.matrix)!r})  # q = REDUCTION_MAP @ q_ind + REDUCTION_OFFSET",
                f"REDUCTION_OFFSET = _np.array({list(cs.offset)!r})",
            ]
        if cs.kind == "drive":
            lines += [
                f"NQ_DRIVE = {len(cs.names)}",
                f"MOTOR_NAMES = {cs.names!r}",
                f"ACTUATION = _np.array({_lists(cs.matrix)!r})  # theta = ACTUATION @ q_ind; "
                "tau_joint = ACTUATION.T @ tau_motor",
            ]
    lines.append("# Limits, one entry per coordinate (rad or m, rad/s or m/s, N·m or N; ±inf: none given).")
    for cs in pkg.coordinates:
        for key, values in cs.limits.items():
            name = LIMIT_CONSTANTS[key] + cs.suffix.upper()
            lines += [f"{name} = {_array(values)}", f"{name}.flags.writeable = False"]
    lines += [f"{k} = {v!r}" for k, v in pkg.constants.items()]
    return lines


def _lists(rows) -> list[list[float]]:
    return [list(r) for r in rows]


def _array(values) -> str:
    """Python source of a float array, ±inf as ``_np.inf``."""
    items = ["_np.inf" if v == math.inf else "-_np.inf" if v == -math.inf else repr(float(v)) for v in values]
    return f"_np.array([{', '.join(items)}])"
