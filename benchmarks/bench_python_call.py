"""Per-call cost from Python, side by side in one run: the C backend (``<model>.c_backend``,
ctypes), the NumPy backend and Pinocchio's Python bindings, single state and a 100k batch.

    python benchmarks/bench_python_call.py [SPEC ...]      (default: seed000_finger, panda)

Targets: C-backed M of seed000_finger ≤ 1.5 µs per single call; batches ≥ 5 M states/s
(100k states, parameters shared).
"""

from __future__ import annotations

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
from modelgen.crosscheck.pinocchio_model import reference_model
from modelgen.packages import import_staged
from modelgen.spec.load import load_spec


def main(argv: list[str]) -> int:
    specs = [Path(s) for s in argv] or [ROOT / "specs" / "seed000_finger.yaml", ROOT / "specs" / "panda.yaml"]
    with tempfile.TemporaryDirectory() as tmp:
        res = build(specs, Path(tmp), verify=False, log=lambda m: None, compile_c=True)
        if res.failed:
            print(res.failed)
            return 1
        for path in specs:
            spec = load_spec(path, str(path))
            f = import_staged(Path(tmp), spec.name)
            c = f.c_backend
            ref = reference_model(spec)
            m, d = ref.model, ref.model.createData()
            rng = np.random.default_rng(0)
            n = f.NQ
            q, qd, qdd = rng.uniform(-np.pi, np.pi, n), rng.normal(size=n), rng.normal(size=n)
            qp, vp, ap = ref.q_pin(q), ref.v_pin(qd), ref.v_pin(qdd)
            Q, QD, QDD = (rng.uniform(-np.pi, np.pi, (100_000, n)) for _ in range(3))
            pins = {
                "M": lambda: pin.crba(m, d, qp),
                "C": lambda: pin.computeCoriolisMatrix(m, d, qp, vp),
                "G": lambda: pin.computeGeneralizedGravity(m, d, qp),
                "tau": lambda: pin.rnea(m, d, qp, vp, ap),
            }
            args = {"M": (q,), "C": (q, qd), "G": (q,), "tau": (q, qd, qdd)}
            bargs = {"M": (Q,), "C": (Q, QD), "G": (Q,), "tau": (Q, QD, QDD)}
            print(f"\n{spec.name} (nq = {n}); single call [µs], batch of 100k [M states/s]")
            print(
                "| kernel | C backend | C, list input | NumPy | Pinocchio (Python) | NumPy / C | Pinocchio / C "
                "| C batch | NumPy batch |\n|---|---|---|---|---|---|---|---|---|"
            )
            for k in ("M", "C", "G", "tau"):
                fc, fn, a = getattr(c, k), getattr(f, k), args[k]
                lists = tuple(x.tolist() for x in a)
                t_c = per_call(lambda: fc(*a), 20_000)
                t_cl = per_call(lambda: fc(*lists), 20_000)
                t_np = per_call(lambda: fn(*a), 500 if n > 5 else 2_000)
                t_pin = per_call(pins[k], 20_000)
                t_cb = per_call(lambda: fc(*bargs[k]), 3) / 100_000
                t_nb = per_call(lambda: fn(*bargs[k]), 1) / 100_000
                print(
                    f"| {k} | {t_c * 1e6:.2f} | {t_cl * 1e6:.2f} | {t_np * 1e6:.1f} | {t_pin * 1e6:.2f} | "
                    f"{t_np / t_c:.0f}× | {t_pin / t_c:.1f}× | {1e-6 / t_cb:.1f} | {1e-6 / t_nb:.2f} |"
                )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
