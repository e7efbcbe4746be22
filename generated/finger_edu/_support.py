"""Argument checks and single-state/batch dispatch of this generated model package.

DO NOT EDIT: written by modelgen (the same file in every package).
"""

import numpy as _np


def real_array(x, n, name):
    """``x`` as a float array with last dimension ``n``; TypeError for anything but real numbers
    (complex, bool, text, objects), ValueError for a scalar or another last dimension."""
    a = _np.asarray(x)
    if a.dtype.kind not in "fiu":
        kind = {"c": "complex", "b": "bool", "U": "text", "S": "bytes", "O": "objects"}.get(a.dtype.kind, a.dtype)
        raise TypeError(f"{name}: expected real numbers, got {kind} (dtype {a.dtype})")
    if a.ndim == 0 or a.shape[-1] != n:
        got = "a scalar" if a.ndim == 0 else a.shape[-1]
        raise ValueError(f"{name}: expected last dimension {n}, got {got} (shape {a.shape})")
    return a.astype(float, copy=False)


def call(single, batch, *args):
    """Evaluate a kernel on ``args`` = ((value, size, name), ...).

    All 1-D: the single-state kernel on Python floats (fast); otherwise the batched kernel,
    broadcast over the leading dimensions. Non-finite input takes the batched path, which
    propagates NaN and inf instead of raising.
    """
    arrays = [real_array(v, n, name) for v, n, name in args]
    if all(a.ndim == 1 for a in arrays):
        try:
            return single(*[a.tolist() for a in arrays])
        except (ValueError, OverflowError, ZeroDivisionError):
            pass
    lead = _np.broadcast_shapes(*[a.shape[:-1] for a in arrays])
    return batch(lead, *arrays)


def select(table, frame, what):
    try:
        return table[frame]
    except KeyError:
        raise ValueError(f"unknown frame {frame!r} for {what}; known frames: {', '.join(sorted(table))}") from None
