"""The hand-over from the derivation to the code writers: a derived model as plain data.

:func:`describe` evaluates everything a writer would otherwise re-derive (the gravity default,
the reduction and actuation maps, the limits of every coordinate set, the default frame) into
a :class:`modelgen.ir.Package`, so that ``modelgen.codegen`` imports neither the spec, the model
nor CasADi.
"""

from __future__ import annotations

import casadi

from modelgen.ir import CoordinateMap, Package
from modelgen.model import limits
from modelgen.model.coordinates import actuation_matrix
from modelgen.spec.expr import evaluate

TIP = "tip"  # the frame that ``frame=`` keywords default to when the model has it (the spec's tip)


def describe(model) -> Package:
    """The package description of a derived model.

    Parameters
    ----------
    model : DerivedModel
        The output of :func:`modelgen.derive.derive`.

    Returns
    -------
    Package
        Names, default parameters, frames, coordinate maps, limits, constants, routines and the
        manifest facts of the model (SI units, radians).
    """
    spec, tree = model.spec, model.tree
    coordinates = []
    for cs in model.coordinates:
        lim = {k: tuple(float(v) for v in arr) for k, arr in limits.set_limits(tree, cs).items()}
        matrix = offset = None
        if cs.kind == "reduced":
            matrix, offset = _rows(cs.T), tuple(float(v) for v in cs.c)
        elif cs.kind == "drive":
            matrix = _rows(actuation_matrix(tree)[0])
        coordinates.append(CoordinateMap(cs.kind, cs.suffix, tuple(cs.names), lim, matrix, offset))
    frames = tuple(sorted(model.frame_kernels))
    framed = [r.api.frame for r in model.routines if r.api is not None and r.api.frame is not None]
    default = TIP if TIP in frames else (framed[0] if framed else None)
    manifest = {
        "coordinates": {cs.kind: list(cs.names) for cs in model.coordinates},
        "limits": limits.manifest_entry(tree, model.coordinates),
        "tools": {"casadi": casadi.__version__},
        **model.info,
    }
    return Package(
        name=spec.name,
        description=spec.description,
        source=spec.source,
        spec_sha256=spec.sha256,
        joint_names=tuple(tree.joint_names),
        param_names=tuple(spec.parameters),
        p0=tuple(float(v) for v in spec.parameters.values()),
        parameter_sets={k: tuple(float(x) for x in v.values()) for k, v in spec.parameter_sets.items()},
        frames=frames,
        default_frame=default,
        gravity=tuple(float(evaluate(v, spec.parameters)) for v in spec.gravity),
        coordinates=tuple(coordinates),
        constants=dict(model.info.get("constants", {})),
        routines=tuple(model.routines),
        manifest=manifest,
    )


def _rows(a) -> tuple[tuple[float, ...], ...]:
    return tuple(tuple(float(v) for v in row) for row in a)
