"""``modelgen show SPEC``: the equations report of one model (symbols, parameters, M, C, G).

The entries are the toolchain's own SX expressions, lowered through the IR (modelgen/ir.py) and
read back as SymPy expressions by :func:`modelgen.symbolic.routine_to_sympy` (an interpreter of
the IR, not a printer: it may simplify because it only reports). Small models are simplified
(expand, then trigsimp); for large ones the first entries are printed as derived, with the op counts.
Base parameters are shown when the model's manifest (``generated/<name>/manifest.json``) has them.

Markdown entries are SymPy text (``sympy.sympify`` reads them back with the listed symbols);
LaTeX entries use ``sympy.latex``.
"""

from __future__ import annotations

import json
from pathlib import Path

import sympy as sp

from modelgen.algorithms.kinematics import link_placements, world_placements
from modelgen.algorithms.lagrangian import coriolis_matrix, gravity_vector
from modelgen.algorithms.mass_matrix import mass_matrix
from modelgen.codegen.text import markdown
from modelgen.ir import Arg, lower
from modelgen.model.resolve import build_model
from modelgen.spec.expr import evaluate
from modelgen.spec.load import load_spec
from modelgen.spec.names import kernel_stem
from modelgen.symbolic import routine_to_sympy

FORMATS = ("markdown", "latex")
SIMPLIFY_MAX_NQ = 3  # simplify every entry up to this many joints ...
SIMPLIFY_MAX_OPS = 600  # ... when M, C and G together have at most this many operations
LARGE_ENTRIES = 3  # entries printed per matrix for a large model
LARGE_CHARS = 3000  # longest entry printed for a large model (longer ones end in " …")
LARGE_TREE = 4000  # entries whose expression tree (CSE undone) is larger are not printed


def model_equations(spec) -> dict:
    """Derive M, C and G of a spec as SymPy matrices.

    Parameters
    ----------
    spec : RobotSpec
        A loaded spec.

    Returns
    -------
    dict
        "M" (n, n), "C" (n, n), "G" (n, 1) SymPy matrices in full joint coordinates (SI units);
        "M_size" etc.: {(row, col): expression-tree size}; "q", "qd", "p": the SymPy symbols;
        "ops": op count after CSE per term; "tree": the model's tree.
    """
    tree, sym = build_model(spec)
    local = link_placements(tree, sym.q)
    world = world_placements(tree, local)
    M = mass_matrix(tree, local)
    terms = {
        "M": (M, ("q",)),
        "C": (coriolis_matrix(M, sym.q, sym.qd), ("q", "qd")),
        "G": (gravity_vector(tree, world, sym.q), ("q",)),
    }
    params = list(spec.parameters)
    taken = set(params)
    stems = []  # joint names as symbol names: ASCII identifiers, distinct from each other and from p
    for n in tree.joint_names:
        stem = kernel_stem(n)
        stem = stem if stem not in taken else f"q_{stem}"
        while stem in taken:
            stem += "_"
        taken.add(stem)
        stems.append(stem)
    q = [sp.Symbol(n, real=True) for n in stems]
    qd = [sp.Symbol(f"qd_{n}", real=True) for n in stems]
    p = [sp.Symbol(n, real=True) for n in params]
    by_name = {"q": (sym.q, q), "qd": (sym.qd, qd)}
    out = {"q": q, "qd": qd, "p": p, "ops": {}, "tree": tree}
    n = tree.nq
    for name, (expr, args) in terms.items():
        shape = (n, n) if name != "G" else (n,)
        inputs = [(Arg(a, (n,)), by_name[a][0]) for a in args] + [(Arg("p", (len(params),)), sym.p)]
        r = lower(name, inputs, [(Arg("out", shape), expr)])
        out["ops"][name] = r.op_count
        mats, sizes = routine_to_sympy(r, [by_name[a][1] for a in args] + [p])
        out[name], out[f"{name}_size"] = mats[0], sizes[0]
    return out


def simplify_entry(e):
    """Simplify one entry for the report.

    Parameters
    ----------
    e : sympy.Expr
        An entry of M, C or G.

    Returns
    -------
    sympy.Expr
        ``factor_terms(trigsimp(expand(e)))``.
    """
    return sp.factor_terms(sp.trigsimp(sp.expand(e)))


def show(spec_path: Path, fmt: str = "markdown", generated: Path = Path("generated")) -> str:
    """Write the equations report of a spec.

    Parameters
    ----------
    spec_path : Path
        The spec file (YAML).
    fmt : str, optional
        "markdown" or "latex".
    generated : Path, optional
        Folder of built packages; base parameters are listed when
        ``generated/<name>/manifest.json`` has them.

    Returns
    -------
    str
        The report: symbols, parameters, gravity, op counts, M, C, G and the base parameters.
    """
    if fmt not in FORMATS:
        raise ValueError(f"format={fmt!r}: expected one of {', '.join(FORMATS)}")
    spec = load_spec(spec_path)
    eq = model_equations(spec)
    n = eq["tree"].nq
    small = n <= SIMPLIFY_MAX_NQ and sum(eq["ops"].values()) <= SIMPLIFY_MAX_OPS
    tex = fmt == "latex"
    names = {qd: rf"\dot{{{sp.latex(q)}}}" for q, qd in zip(eq["q"], eq["qd"])}
    lines = [
        f"# {spec.name}: equations of motion",
        "",
        markdown(spec.description),
        "",
        "M(q) q̈ + C(q, q̇) q̇ + G(q) + friction(q̇) = τ, full joint coordinates, SI units.",
        "",
    ]
    lines += ["## Symbols", "", "| symbol | meaning |", "|---|---|"]
    for j, (qs, qds) in enumerate(zip(eq["q"], eq["qd"])):
        lines.append(
            f"| `{qs}`, `{qds}` | position and rate of joint {markdown(eq['tree'].joint_names[j])} "
            f"({eq['tree'].moving_joints[j].type}) |"
        )
    lines += ["", "## Parameters", "", "| name | default |", "|---|---|"]
    lines += [f"| `{k}` | {float(evaluate(v, spec.parameters)):.6g} |" for k, v in spec.parameters.items()]
    lines += ["", f"Gravity: {tuple(float(evaluate(g, spec.parameters)) for g in spec.gravity)} m/s²", ""]
    lines.append(f"Operations after CSE: M {eq['ops']['M']}, C {eq['ops']['C']}, G {eq['ops']['G']}.")
    if not small:
        lines.append(
            f"Large model: the first {LARGE_ENTRIES} entries of each term are printed as derived, unsimplified."
        )
    for name in ("M", "C", "G"):
        lines += ["", f"## {name}", ""]
        mat = eq[name]
        entries = [(i, j) for i in range(mat.shape[0]) for j in range(mat.shape[1]) if name != "M" or j >= i]
        if not small:
            entries = entries[:LARGE_ENTRIES]
        lines.append("$$\n\\begin{aligned}" if tex else "```")
        for i, j in entries:
            e = simplify_entry(mat[i, j]) if small else mat[i, j]
            label = f"{name}[{i}]" if name == "G" else f"{name}[{i}, {j}]"
            tree_size = eq[f"{name}_size"].get((i, j), 1)
            if not small and tree_size > LARGE_TREE:
                text = f"(an expression tree of {tree_size} nodes without CSE; see the generated kernel)"
            else:
                text = sp.latex(e, symbol_names=names) if tex else sp.sstr(e)
            if not small and len(text) > LARGE_CHARS:
                text = text[:LARGE_CHARS] + " …"
            if tex:
                label = f"{name}_{{{i + 1}}}" if name == "G" else f"{name}_{{{i + 1}{j + 1}}}"
                lines.append(f"{label} &= {text} \\\\")
            else:
                lines.append(f"{label} = {text}")
        lines.append("\\end{aligned}\n$$" if tex else "```")
        if name == "M" and n > 1:
            lines.append("M is symmetric: entries below the diagonal are omitted.")
    lines += _base_parameters(Path(generated) / spec.name / "manifest.json")
    return "\n".join(lines).rstrip() + "\n"


def _base_parameters(manifest: Path) -> list[str]:
    """Base parameters listed in a built model's manifest: the ``regressors`` entry (per coordinate
    set: ``names`` and ``expressions`` {name: {parameters, theta_d}}), else any ``*base_param*`` key."""
    try:
        data = json.loads(manifest.read_text())
    except (OSError, ValueError):
        return []
    out = []
    for kind, entry in sorted((data.get("regressors") or {}).items()):
        if not isinstance(entry, dict) or "names" not in entry:
            continue
        expr = entry.get("expressions", {})
        out += [
            "",
            f"## Base parameters ({kind} coordinates)",
            "",
            f"From {manifest}"
            + ("" if entry.get("exact_in_p", True) else " (grouping valid at the default parameters only)")
            + ".",
            "",
            "| base parameter | in spec parameters | grouping of the link parameters |",
            "|---|---|---|",
        ]
        out += [
            f"| `{n}` | `{expr.get(n, {}).get('parameters', '?')}` | `{expr.get(n, {}).get('theta_d', '?')}` |"
            for n in entry["names"]
        ]
    for k in sorted(k for k in data if "base_param" in k):
        out += ["", f"## {k.replace('_', ' ').capitalize()}", "", f"From {manifest}.", "", "```"]
        v = data[k]
        items = v.items() if isinstance(v, dict) else enumerate(v) if isinstance(v, list) else [("", v)]
        out += [f"{a}: {b}" if a != "" else str(b) for a, b in items]
        out.append("```")
    return out
