"""Per-call cost from Python, side by side in one run: the C backend (``<model>.c_backend``: its
CPython extension, and the ctypes fallback with ``$MODELGEN_NO_EXTENSION`` set), the NumPy
backend and Pinocchio's Python bindings of the same algorithm, single state and a 100k batch.

    python benchmarks/bench_python_call.py [SPEC ...]      (default: seed000_finger, panda)

Target (issue #15): one state through the C backend costs no more than Pinocchio's Python call
(M vs crba, tau vs rnea, G vs computeGeneralizedGravity, forward_dynamics_nofriction vs aba,
jacobian vs computeFrameJacobian); batches ≥ 5 M states/s (100k states, parameters shared).
"""

from __future__ import annotations

import inspect
import os
import sys
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))  # for _timing, however the script is started

from _timing import per_call

from modelgen.build import build
from modelgen.codegen import c_runtime
from modelgen.crosscheck.pinocchio_model import frame_id, reference_model
from modelgen.packages import import_staged
from modelgen.spec.load import load_spec

KERNELS = ("M", "tau", "G", "forward_dynamics_nofriction", "jacobian", "C")
BATCH = 100_000


def _ctypes_copy(folder: Path, name: str):
    """The C backend imported again with the extension disabled: single-state calls through ctypes."""
    old = os.environ.get(c_runtime.NO_EXTENSION_ENV)
    os.environ[c_runtime.NO_EXTENSION_ENV] = "1"
    try:
        backend = import_staged(folder, name).c_backend  # imported on first use
    finally:
        if old is None:
            del os.environ[c_runtime.NO_EXTENSION_ENV]
        else:
            os.environ[c_runtime.NO_EXTENSION_ENV] = old
    assert backend.LIBRARY.extension is None
    return backend


def bench_model(folder: Path, path: Path) -> None:
    """Print the table of one model (built in ``folder``)."""
    spec = load_spec(path, str(path))
    f = import_staged(folder, spec.name)
    c = f.c_backend
    fallback = _ctypes_copy(folder, spec.name)
    assert c.LIBRARY.extension is not None, "the CPython extension did not load"
    ref = reference_model(spec)
    m, d = ref.model, ref.model.createData()
    rng = np.random.default_rng(0)
    n = f.NQ
    q, qd, qdd = rng.uniform(-np.pi, np.pi, n), rng.normal(size=n), rng.normal(size=n)
    qp, vp, ap = ref.q_pin(q), ref.v_pin(qd), ref.v_pin(qdd)
    frame = inspect.signature(c.jacobian).parameters["frame"].default
    fid, lwa = frame_id(ref, frame), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    Q, QD, QDD = (rng.uniform(-np.pi, np.pi, (BATCH, n)) for _ in range(3))
    pins = {
        "M": ("crba", lambda: pin.crba(m, d, qp)),
        "C": ("computeCoriolisMatrix", lambda: pin.computeCoriolisMatrix(m, d, qp, vp)),
        "G": ("computeGeneralizedGravity", lambda: pin.computeGeneralizedGravity(m, d, qp)),
        "tau": ("rnea", lambda: pin.rnea(m, d, qp, vp, ap)),
        "forward_dynamics_nofriction": ("aba", lambda: pin.aba(m, d, qp, vp, ap)),
        "jacobian": ("computeFrameJacobian", lambda: pin.computeFrameJacobian(m, d, qp, fid, lwa)),
    }
    args = {"M": (q,), "C": (q, qd), "G": (q,), "tau": (q, qd, qdd), "forward_dynamics_nofriction": (q, qd, qdd)}
    args["jacobian"] = (q,)
    bargs = {"M": (Q,), "C": (Q, QD), "G": (Q,), "tau": (Q, QD, QDD), "forward_dynamics_nofriction": (Q, QD, QDD)}
    bargs["jacobian"] = (Q,)
    print(f"\n{spec.name} (nq = {n}, jacobian of {frame!r}); single call [µs], batch of 100k [M states/s]")
    print(
        "| kernel | Pinocchio (Python) | C backend | C / Pinocchio | C, ctypes fallback | C, list input | NumPy "
        "| C batch | C batch, ctypes | NumPy batch |\n|---|---|---|---|---|---|---|---|---|---|"
    )
    for k in KERNELS:
        fc, fb, fn, a = getattr(c, k), getattr(fallback, k), getattr(f, k), args[k]
        lists = tuple(x.tolist() for x in a)
        np.testing.assert_array_equal(fc(*a), fb(*a))
        label, pin_call = pins[k]
        t_pin = per_call(pin_call, 20_000)
        t_c = per_call(lambda: fc(*a), 20_000)
        t_fb = per_call(lambda: fb(*a), 20_000)
        t_cl = per_call(lambda: fc(*lists), 20_000)
        t_np = per_call(lambda: fn(*a), 500 if n > 5 else 2_000)
        t_cb = per_call(lambda: fc(*bargs[k]), 3) / BATCH
        t_fbb = per_call(lambda: fb(*bargs[k]), 3) / BATCH
        t_nb = per_call(lambda: fn(*bargs[k]), 1) / BATCH
        print(
            f"| {k} vs {label} | {t_pin * 1e6:.2f} | {t_c * 1e6:.2f} | {t_c / t_pin:.2f} | {t_fb * 1e6:.2f} "
            f"| {t_cl * 1e6:.2f} | {t_np * 1e6:.1f} | {1e-6 / t_cb:.1f} | {1e-6 / t_fbb:.1f} | {1e-6 / t_nb:.2f} |"
        )


def main(argv: list[str]) -> int:
    specs = [Path(s) for s in argv] or [ROOT / "specs" / "seed000_finger.yaml", ROOT / "specs" / "panda.yaml"]
    with tempfile.TemporaryDirectory() as tmp:
        res = build(specs, Path(tmp), verify=False, log=lambda m: None, compile_c=True)
        if res.failed:
            print(res.failed)
            return 1
        for path in specs:
            bench_model(Path(tmp), path)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
