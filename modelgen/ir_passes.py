"""Passes over IR routines: each takes a :class:`~modelgen.ir.Routine` and returns an equivalent one.

A pass never changes what a routine computes, only how its straight-line body is arranged, so
printers can stay printers. The C writer applies :func:`hoist_input_trig` (which ends with
:func:`remove_dead_stores`); the NumPy writer prints the derived routines as they are.
"""

from __future__ import annotations

from dataclasses import replace

from modelgen.ir import Instr, Routine


def hoist_input_trig(r: Routine) -> Routine:
    """Evaluate every sin/cos of an input entry (a joint angle) once, at the top of the body.

    Each angle read by a sin or cos is loaded into a fresh register at the top; when both its sin
    and its cos are used they become one ``sincos`` instruction (the C printer's table-driven
    helper), otherwise one ``sin`` or ``cos``. They come in order of the body's first use of each
    angle, so the arithmetic that needs the first angle can start while the later ones are
    computed (CRBA's backward pass needs the last joint first). Later reads of the original sin/cos
    registers read the hoisted ones; loads left unread are removed (:func:`remove_dead_stores`).

    Parameters
    ----------
    r : Routine
        A routine as lowered from CasADi (registers may be reused).

    Returns
    -------
    Routine
        The same function of its inputs, with the hoisted trigonometry first.
    """
    holds: dict[int, tuple[int, int]] = {}  # register -> input entry it holds (as last written)
    used: dict[tuple[int, int], set[str]] = {}  # input entry -> {"sin", "cos"}, in order of first use
    for ins in r.body:
        if ins.op in ("sin", "cos") and ins.args[0] in holds:
            used.setdefault(holds[ins.args[0]], set()).add(ins.op)
        if ins.op != "output":
            holds.pop(ins.out, None)
        if ins.op == "input":
            holds[ins.out] = ins.index
    if not used:
        return r
    fresh = 1 + max(max(ins.out, ins.out2) for ins in r.body)  # registers no body instruction writes
    top: list[Instr] = []
    hoisted: dict[tuple[str, int, int], int] = {}
    for entry, ops in used.items():
        angle, fresh = fresh, fresh + 1
        top.append(Instr("input", angle, index=entry))
        if ops == {"sin", "cos"}:
            hoisted[("sin", *entry)], hoisted[("cos", *entry)] = fresh, fresh + 1
            top.append(Instr("sincos", fresh, (angle,), out2=fresh + 1))
            fresh += 2
        else:
            (op,) = ops
            hoisted[(op, *entry)] = fresh
            top.append(Instr(op, fresh, (angle,)))
            fresh += 1
    body: list[Instr] = []
    holds.clear()
    alias: dict[int, int] = {}  # register -> hoisted register that stands for its current value
    for ins in r.body:
        if ins.op == "output":
            body.append(replace(ins, out=alias.get(ins.out, ins.out)))
            continue
        key = (ins.op, *holds.get(ins.args[0], (-1, -1))) if ins.op in ("sin", "cos") else None
        args = tuple(alias.get(a, a) for a in ins.args)
        holds.pop(ins.out, None)
        alias.pop(ins.out, None)
        if key in hoisted:
            alias[ins.out] = hoisted[key]
            continue
        if ins.op == "input":
            holds[ins.out] = ins.index
        body.append(replace(ins, args=args))
    return remove_dead_stores(replace(r, body=tuple(top + body)))


def remove_dead_stores(r: Routine) -> Routine:
    """Drop every instruction whose result is overwritten or never read before the body ends.

    Parameters
    ----------
    r : Routine
        Any routine.

    Returns
    -------
    Routine
        The routine without dead stores (one backward liveness sweep over the straight line).
    """
    live: set[int] = set()
    kept: list[Instr] = []
    for ins in reversed(r.body):
        if ins.op == "output":
            live.add(ins.out)
            kept.append(ins)
            continue
        writes = {ins.out} | ({ins.out2} if ins.op == "sincos" else set())
        if not writes & live:
            continue
        live -= writes
        live.update(ins.args)
        kept.append(ins)
    return replace(r, body=tuple(reversed(kept)))
