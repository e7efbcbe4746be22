"""C printer: every routine becomes a C99 function of a header/source pair ``<prefix>.h``/``.c``.

For a routine ``R`` of model ``N``::

    void N_R(const double *in_1, ..., const double *in_k, double *out);
    void N_R_batch(size_t n, const double *in_1, size_t in_1_step, ..., double *out);

Inputs first (``const double *``, flat row-major), outputs last (row-major, every entry written).
The batch form evaluates ``n`` states: state ``i`` reads ``in_j + i * in_j_step`` (a step of 0
shares one input, e.g. the parameter vector, across the batch) and writes ``out + i * size``.
No allocation, no global or static mutable state: every function is re-entrant. The text is
deterministic (no timestamps) and carries the spec hash. Like every printer it prints IR
instructions one by one and never simplifies; the C writer hands it routines after the
:func:`modelgen.ir_passes.hoist_input_trig` pass, whose ``sincos`` instructions it prints as calls
of the table-driven helper of :mod:`modelgen.codegen.c_trig`.
"""

from __future__ import annotations

import re

from modelgen.codegen import c_trig
from modelgen.codegen.printer import Header, Printer
from modelgen.codegen.text import c_comment, c_string
from modelgen.ir import Arg, Routine

_OPS = {
    "assign": "{0}",
    "add": "{0} + {1}",
    "sub": "{0} - {1}",
    "mul": "{0} * {1}",
    "div": "{0} / {1}",
    "neg": "-{0}",
    "sq": "{0} * {0}",
    "twice": "{0} + {0}",
    "inv": "1.0 / {0}",
    "pow": "pow({0}, {1})",
    "sin": "sin({0})",
    "cos": "cos({0})",
    "tan": "tan({0})",
    "exp": "exp({0})",
    "log": "log({0})",
    "sqrt": "sqrt({0})",
    "asin": "asin({0})",
    "acos": "acos({0})",
    "atan": "atan({0})",
    "atan2": "atan2({0}, {1})",
    "tanh": "tanh({0})",
    "fabs": "fabs({0})",
    "fmin": "fmin({0}, {1})",
    "fmax": "fmax({0}, {1})",
    # sign(x): 1, -1, or x itself for ±0 and NaN (NaN propagates).
    "sign": "({0} > 0.0 ? 1.0 : ({0} < 0.0 ? -1.0 : {0}))",
}

_C_KEYWORDS = set(
    """auto break case char const continue default do double else enum extern float for goto if
inline int long register restrict return short signed sizeof static struct switch typedef union unsigned void
volatile while _Bool _Complex _Imaginary n i out""".split()
)


def c_identifier(name: str) -> str:
    """``name`` as a C identifier (non-word characters to ``_``, no leading digit).

    Parameters
    ----------
    name : str
        Any name, e.g. a model name.

    Returns
    -------
    str
        A valid C identifier.
    """
    ident = re.sub(r"\W", "_", name)
    return f"_{ident}" if not ident or ident[0].isdigit() else ident


class CPrinter(Printer):
    """Routines as a C99 header/source pair ``<name>.h`` / ``<name>.c``."""

    name = "c"
    NAN = "NAN"
    INF = "INFINITY"

    def files(self, routines: list[Routine], header: Header) -> dict[str, str]:
        """Print ``routines`` as the C header/source pair.

        ``header.defines`` become ``#define NAME_KEY value`` (an int, or a list of floats printed as an
        initializer ``{a, b, ...}``).

        Parameters
        ----------
        routines : list of Routine
            The routines, after :func:`modelgen.ir_passes.hoist_input_trig`.
        header : Header
            Name, title, provenance and defines of the files.

        Returns
        -------
        dict of str to str
            ``{name.h: text, name.c: text}``.
        """
        prefix = c_identifier(header.name)
        return {
            f"{prefix}.h": header_text(prefix, routines, header),
            f"{prefix}.c": source_text(prefix, routines, header),
        }


literal = CPrinter().literal


def _arg_names(r: Routine) -> tuple[list[str], list[str]]:
    ins = [_safe(a.name) for a in r.inputs]
    outs = [_safe(a.name) for a in r.outputs]
    if len(outs) > 1:
        outs = [f"out{k}" for k in range(len(outs))]
    return ins, outs


def _safe(name: str) -> str:
    ident = c_identifier(name)
    clash = ident in _C_KEYWORDS or re.fullmatch(r"w\d+|\w+_step", ident)
    return f"{ident}_" if clash and ident != "out" else ident


def _layout(a: Arg) -> str:
    if len(a.shape) == 2:
        return f"{a.shape[0]}x{a.shape[1]} row-major ({a.size} doubles)"
    return f"{a.size} doubles"


def signature(prefix: str, r: Routine, batch: bool = False) -> str:
    """C prototype (without ``;``) of ``prefix_R`` or, with ``batch``, of ``prefix_R_batch``.

    Parameters
    ----------
    prefix : str
        The model's C identifier.
    r : Routine
        The routine.
    batch : bool, optional
        The batched form (``size_t n`` first, a step after each input).

    Returns
    -------
    str
        The function's declarator, e.g. ``void N_R(const double *q, const double *p, double *M)``.
    """
    ins, outs = _arg_names(r)
    if batch:
        args = ["size_t n"] + [f"const double *{n}, size_t {n}_step" for n in ins] + [f"double *{n}" for n in outs]
        return f"void {prefix}_{r.name}_batch({', '.join(args)})"
    args = [f"const double *{n}" for n in ins] + [f"double *{n}" for n in outs]
    return f"void {prefix}_{r.name}({', '.join(args)})"


def _comment(prefix: str, r: Routine) -> list[str]:
    ins, outs = _arg_names(r)
    lines = [f"/* {prefix}_{r.name}: {c_comment(r.doc or r.name)}."]
    if r.api is not None:
        lines.append(" *   " + c_comment(r.api.doc + (f" (frame {r.api.frame})" if r.api.frame else "")))
    for name, a in zip(ins, r.inputs):
        lines.append(f" *   in  {name}: {_layout(a)}" + (f" [{c_comment(a.doc)}]" if a.doc else ""))
    for name, a in zip(outs, r.outputs):
        lines.append(f" *   out {name}: {_layout(a)}" + (f" [{c_comment(a.doc)}]" if a.doc else ""))
    lines.append(
        f" *   {r.op_count} operations. Batch form: n states, input j of state i at"
        f" in_j + i*in_j_step (step 0: shared), output at out + i*size. */"
    )
    return lines


def print_function(prefix: str, r: Routine) -> str:
    """Body of ``prefix_R`` and ``prefix_R_batch``.

    Parameters
    ----------
    prefix : str
        The model's C identifier.
    r : Routine
        The routine.

    Returns
    -------
    str
        C source of both function definitions.
    """
    ins, outs = _arg_names(r)
    used = sorted(
        {ins_.out for ins_ in r.body if ins_.op != "output"} | {ins_.out2 for ins_ in r.body if ins_.op == "sincos"}
    )
    lines = [signature(prefix, r) + "\n{"]
    for start in range(0, len(used), 8):
        lines.append("    double " + ", ".join(f"w{k}" for k in used[start : start + 8]) + ";")
    read = {ins_.index[0] for ins_ in r.body if ins_.op == "input"}
    lines += [f"    (void){n};  /* not read */" for k, n in enumerate(ins) if k not in read]
    for k, o in enumerate(r.outputs):
        for flat in sorted(set(range(o.size)) - r.written(k)):
            lines.append(f"    {outs[k]}[{flat}] = 0.0;")
    for ins_ in r.body:
        w = f"w{ins_.out}"
        if ins_.op == "input":
            lines.append(f"    {w} = {ins[ins_.index[0]]}[{ins_.index[1]}];")
        elif ins_.op == "const":
            lines.append(f"    {w} = {literal(ins_.value)};")
        elif ins_.op == "output":
            k, flat = ins_.index
            lines.append(f"    {outs[k]}[{flat}] = {w};")
        elif ins_.op == "sincos":
            lines.append(f"    {c_trig.helper_name(prefix)}(w{ins_.args[0]}, &{w}, &w{ins_.out2});")
        else:
            lines.append(f"    {w} = " + _OPS[ins_.op].format(*[f"w{a}" for a in ins_.args]) + ";")
    lines.append("}")
    sizes = " + ".join(f"{o.size}" for o in r.outputs)
    call = ", ".join([f"{n} + i * {n}_step" for n in ins] + [f"{n} + i * {o.size}" for n, o in zip(outs, r.outputs)])
    lines += [
        "",
        signature(prefix, r, batch=True) + "\n{",
        "    size_t i;",
        f"    for (i = 0; i < n; ++i) {{  /* output size {sizes} */",
        f"        {prefix}_{r.name}({call});",
        "    }",
        "}",
    ]
    return "\n".join(lines) + "\n"


def _banner(h: Header) -> str:
    return (
        f"/* {c_comment(h.title)}\n *\n * DO NOT EDIT: generated by modelgen {c_comment(h.version)} from "
        f"{c_comment(h.source)} (sha256 {c_comment(h.sha256)}).\n"
        f" * C99, re-entrant (no allocation, no global or static mutable state); inputs const double *,\n"
        f" * outputs last, row-major; SI units and radians. */\n"
    )


def header_text(prefix: str, routines: list[Routine], h: Header) -> str:
    """Text of ``<prefix>.h``: the defines and one prototype pair per routine.

    Parameters
    ----------
    prefix : str
        The model's C identifier.
    routines : list of Routine
        The routines, in build order.
    h : Header
        Title, provenance and defines.

    Returns
    -------
    str
        The header file's text.
    """
    guard = f"{prefix.upper()}_H"
    lines = [
        _banner(h),
        f"#ifndef {guard}",
        f"#define {guard}",
        "",
        "#include <stddef.h>",
        "",
        "#ifdef __cplusplus",
        'extern "C" {',
        "#endif",
        "",
    ]
    lines += [f"#define {prefix.upper()}_{c_identifier(k).upper()} {_define(v)}" for k, v in h.defines.items()]
    lines.append(f'#define {prefix.upper()}_SPEC_SHA256 "{c_string(h.sha256)}"')
    for r in routines:
        lines += [""] + _comment(prefix, r)
        lines += [signature(prefix, r) + ";", signature(prefix, r, batch=True) + ";"]
    lines += ["", "#ifdef __cplusplus", "}", "#endif", "", f"#endif /* {c_comment(guard)} */"]
    return "\n".join(lines) + "\n"


def _define(value) -> str:
    if isinstance(value, (list, tuple)):  # C has no empty initializer: {0.0} stands for an empty list
        return "{" + (", ".join(literal(float(v)) for v in value) or "0.0") + "}"
    return str(value)


def source_text(prefix: str, routines: list[Routine], h: Header) -> str:
    """Text of ``<prefix>.c``: the sincos helper when a routine uses it, then every function.

    Parameters
    ----------
    prefix : str
        The model's C identifier.
    routines : list of Routine
        The routines, in build order.
    h : Header
        Title and provenance (for the banner).

    Returns
    -------
    str
        The source file's text.
    """
    bodies = [print_function(prefix, r) for r in routines]
    helper = [c_trig.helper_source(prefix)] if any(i.op == "sincos" for r in routines for i in r.body) else []
    return "\n".join([_banner(h), f'#include "{prefix}.h"\n\n#include <math.h>\n', *helper, *bodies])
