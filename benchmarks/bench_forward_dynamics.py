"""Generated forward dynamics (straight-line LDLᵀ of the symbolic M) vs Pinocchio's aba, side by
side in one run, NumPy level (Python calls on both sides).

    python benchmarks/bench_forward_dynamics.py [SPEC ...]      (default: seed000_finger, panda)

Prints, per model: op counts of forward_dynamics (and of M, tau for scale), µs per single-state
call of ours and of pin.aba, µs per state in a batch of 10⁴ (ours broadcast; Pinocchio a loop),
and the NumPy alternative M(q) → np.linalg.solve. Ratios are Pinocchio / ours (> 1: ours faster).
Compiled vs compiled belongs in benchmarks/bench_c_vs_pinocchio.py (pair forward_dynamics_nofriction
with pinocchio::aba there once its harness has it).
"""

from __future__ import annotations

import json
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

BATCH = 10_000


def bench(spec_path: Path, out: Path) -> list[str]:
    spec = load_spec(spec_path)
    res = build([spec_path], out, verify=False, log=lambda m: None)
    if res.failed:
        raise SystemExit(f"build failed: {res.failed}")
    pkg = import_staged(out, spec.name)
    ops = {k["name"]: k["ops"] for k in json.loads((out / spec.name / "manifest.json").read_text())["kernels"]}
    ref = reference_model(spec)
    m, d = ref.model, ref.model.createData()
    rng = np.random.default_rng(0)
    n = pkg.NQ
    q, qd, tau = rng.uniform(-1, 1, n), rng.normal(size=n), rng.normal(size=n)
    qp, vp, tp = ref.q_pin(q), ref.v_pin(qd), ref.v_pin(tau)
    assert np.allclose(pkg.forward_dynamics_nofriction(q, qd, tau), np.asarray(pin.aba(m, d, qp, vp, tp))[ref.perm])
    Q, QD, TAU = rng.uniform(-1, 1, (BATCH, n)), rng.normal(size=(BATCH, n)), rng.normal(size=(BATCH, n))
    QP = [ref.q_pin(x) for x in Q]
    VP, TP = [ref.v_pin(x) for x in QD], [ref.v_pin(x) for x in TAU]
    zero = np.zeros(n)

    def numpy_solve():
        return np.linalg.solve(pkg.M(q), tau - pkg.tau(q, qd, zero))

    def pin_loop():
        for a, b, c in zip(QP, VP, TP):
            pin.aba(m, d, a, b, c)

    seconds = {
        "ours": per_call(lambda: pkg.forward_dynamics_nofriction(q, qd, tau), 2000),
        "ours+friction": per_call(lambda: pkg.forward_dynamics(q, qd, tau), 2000),
        "numpy M→solve": per_call(numpy_solve, 2000),
        "pin.aba": per_call(lambda: pin.aba(m, d, qp, vp, tp), 2000),
        "ours batch": per_call(lambda: pkg.forward_dynamics_nofriction(Q, QD, TAU), 3) / BATCH,
        "pin.aba loop": per_call(pin_loop, 1) / BATCH,
    }
    t = {k: s * 1e6 for k, s in seconds.items()}  # µs per state
    lines = [
        f"## {spec.name} (nq = {n})",
        "",
        f"ops: forward_dynamics_nofriction {ops['forward_dynamics_nofriction']}, forward_dynamics "
        f"{ops['forward_dynamics']}; for scale M {ops['M']}, tau {ops['tau']}, C {ops['C']}",
        "",
        "| what | µs per state | pin.aba / this |",
        "|---|---|---|",
    ]
    for k, v in t.items():
        base = t["pin.aba loop"] if "batch" in k or "loop" in k else t["pin.aba"]
        lines.append(f"| {k} | {v:.3f} | {base / v:.2f} |")
    return lines + [""]


def main(argv: list[str]) -> None:
    specs = [Path(a) for a in argv] or [ROOT / "specs" / "seed000_finger.yaml", ROOT / "specs" / "panda.yaml"]
    with tempfile.TemporaryDirectory() as tmp:
        for s in specs:
            print("\n".join(bench(s, Path(tmp))))


if __name__ == "__main__":
    main(sys.argv[1:])
