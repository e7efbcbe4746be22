"""Slotine–Li regressor Y^d of the generated models vs Pinocchio's computeJointTorqueRegressor,
side by side in one run (issue #3). Prints what it measures:

    python benchmarks/bench_regressor.py [--no-cpp] [SPEC ...]     (default: specs/panda.yaml)

- derivation time of the whole model and op counts of Yd, Yd_base, Yg (beside tau, the RNEA);
- compiled vs compiled (when the package has its C backend): ns per call of our C kernel
  ``<name>_Yd`` in a C loop (this script's tiny harness, the package's CFLAGS) and of
  Pinocchio's compiled computeJointTorqueRegressor in the C++ loop of
  benchmarks/bench_c_vs_pinocchio.py (same method: min over 5 runs of the mean per call, 64 random
  states; compiling that harness takes ~3 min once, then it is cached; ``--no-cpp`` skips it);
- NumPy: one call of the Python function, and batched throughput, beside Pinocchio from Python.
Target: our compiled Yd faster than Pinocchio's compiled regressor on the 7-joint Panda.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from modelgen.build import build
from modelgen.crosscheck.pinocchio_model import reference_model
from modelgen.derive import derive
from modelgen.packages import import_staged
from modelgen.spec.load import load_spec

C_LOOP = r"""
#define _POSIX_C_SOURCE 199309L
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
typedef void (*K5)(const double *, const double *, const double *, const double *, const double *, double *);
static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }
int main(int argc, char **argv)
{
    /* usage: loop LIB.so SYMBOL n np nout; states on stdin: 64 x (q qd qdr qddr), then p */
    void *lib = dlopen(argv[1], RTLD_NOW);
    if (!lib) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    K5 k = (K5)dlsym(lib, argv[2]);
    if (!k) { fprintf(stderr, "missing %s\n", argv[2]); return 2; }
    int n = atoi(argv[3]), np_ = atoi(argv[4]), nout = atoi(argv[5]), ns = 64;
    double *x = malloc(sizeof(double) * ns * 4 * n), *p = malloc(sizeof(double) * (np_ + 1));
    double *out = malloc(sizeof(double) * nout), sink = 0.0;
    for (int i = 0; i < ns * 4 * n; ++i) if (scanf("%lf", &x[i]) != 1) return 3;
    for (int i = 0; i < np_; ++i) if (scanf("%lf", &p[i]) != 1) return 3;
    long reps = 64;
    for (;;) {
        double t0 = now();
        for (long i = 0; i < reps; ++i) {
            double *s = x + (i % ns) * 4 * n;
            k(s, s + n, s + 2 * n, s + 3 * n, p, out);
            sink += out[0];
        }
        if (now() - t0 > 0.04) break;
        reps *= 2;
    }
    double best = 1e300;
    for (int r = 0; r < 5; ++r) {
        double t0 = now();
        for (long i = 0; i < reps; ++i) {
            double *s = x + (i % ns) * 4 * n;
            k(s, s + n, s + 2 * n, s + 3 * n, p, out);
            sink += out[0];
        }
        double dt = (now() - t0) / reps * 1e9;
        if (dt < best) best = dt;
    }
    printf("%.1f\n", best);
    fprintf(stderr, "sink %g\n", sink);
    return 0;
}
"""


def _c_time(folder: Path, spec, routine, tmp: Path) -> float | None:
    from modelgen.codegen import c_runtime
    from modelgen.codegen.c_printer import c_identifier
    from modelgen.packages import compile_package

    ok, note = compile_package(folder, spec.name)
    if not ok:
        print(f"  C backend not available: {note}")
        return None
    lib = folder / c_runtime.library_name(folder, spec.name)
    src, exe = tmp / "loop.c", tmp / "loop"
    src.write_text(C_LOOP)
    subprocess.run(
        ["cc", *[f for f in c_runtime.CFLAGS if f not in ("-shared", "-fPIC")], "-o", str(exe), str(src), "-ldl"],
        check=True,
    )
    n, n_p = spec_n(routine)
    rng = np.random.default_rng(0)
    data = " ".join(repr(float(v)) for v in rng.uniform(-np.pi, np.pi, 64 * 4 * n))
    data += " " + " ".join(repr(float(v)) for v in spec.parameters.values())
    out = subprocess.run(
        [
            str(exe),
            str(lib),
            f"{c_identifier(spec.name)}_{routine.name}",
            str(n),
            str(n_p),
            str(routine.outputs[0].size),
        ],
        input=data,
        capture_output=True,
        text=True,
        check=True,
    )
    return float(out.stdout)


def spec_n(routine) -> tuple[int, int]:
    return routine.inputs[0].size, routine.inputs[-1].size


def _pin_cpp(spec, model, tmp: Path) -> float | None:
    import bench_c_vs_pinocchio as bc

    exe = bc.harness()
    data = tmp / f"{spec.name}.txt"
    bc.export(spec, model, data)
    lines = data.read_text().splitlines()
    # drop the kernel list the export wrote (time Pinocchio only); keep everything before it
    body = lines[: _kernel_section(lines)]
    data.write_text("\n".join(body + ["0"]) + "\n")
    from modelgen.codegen import c_runtime
    from modelgen.codegen.c_printer import c_identifier

    folder = tmp / spec.name
    lib = folder / c_runtime.library_name(folder, spec.name)
    out = subprocess.run([str(exe), str(data), str(lib), c_identifier(spec.name)], capture_output=True, text=True)
    t = {k: float(v) for k, v in (line.split() for line in out.stdout.splitlines() if len(line.split()) == 2)}
    return t.get("pin_computeJointTorqueRegressor")


def _kernel_section(lines: list[str]) -> int:
    """Index of the 'nkernels' line written by bench_c_vs_pinocchio.export (the last integer-only
    line followed by exactly that many kernel lines)."""
    for i in range(len(lines) - 1, -1, -1):
        s = lines[i].split()
        if len(s) == 1 and s[0].isdigit() and int(s[0]) == len(lines) - 1 - i:
            return i
    raise ValueError("kernel section not found in the exported model")


def main(argv: list[str]) -> int:
    cpp = "--no-cpp" not in argv
    specs = [Path(a) for a in argv if not a.startswith("--")] or [ROOT / "specs" / "panda.yaml"]
    for path in specs:
        spec = load_spec(path, str(path))
        t0 = time.perf_counter()
        model = derive(spec)
        t_derive = time.perf_counter() - t0
        r = {x.name: x for x in model.routines}
        print(
            f"\n{spec.name} (nq = {model.tree.nq}): whole model derived in {t_derive:.2f} s "
            f"({len(model.routines)} kernels)"
        )
        print("| kernel | shape | ops |\n|---|---|---|")
        for k in ("Yd", "Yd_base", "Yg", "tau"):
            if k in r:
                print(f"| {k} | {r[k].outputs[0].shape} | {r[k].op_count} |")
        with tempfile.TemporaryDirectory() as tmpdir:
            tmp = Path(tmpdir)
            res = build([path], tmp, verify=False, log=lambda m: None)
            if res.failed:
                print(res.failed)
                return 1
            pkg = import_staged(tmp, spec.name)
            n = model.tree.nq
            ref = reference_model(spec)
            m, d = ref.model, ref.model.createData()
            rng = np.random.default_rng(0)
            q, qd, qdd = rng.uniform(-np.pi, np.pi, (3, n))
            reps = 2000
            t = time.perf_counter()
            for _ in range(reps):
                pkg.Yd(q, qd, qd, qdd)
            t_np = (time.perf_counter() - t) / reps * 1e6
            qp, vp, ap = ref.q_pin(q), ref.v_pin(qd), ref.v_pin(qdd)
            t = time.perf_counter()
            for _ in range(reps):
                pin.computeJointTorqueRegressor(m, d, qp, vp, ap)
            t_pin_py = (time.perf_counter() - t) / reps * 1e6
            X = rng.uniform(-np.pi, np.pi, (4, 10000, n))
            t = time.perf_counter()
            pkg.Yd(*X)
            t_batch = (time.perf_counter() - t) / 10000 * 1e6
            print(
                f"NumPy Yd one call {t_np:.1f} µs, batched {t_batch:.2f} µs/state; Pinocchio from Python "
                f"{t_pin_py:.1f} µs/call (call overhead included on both sides)"
            )
            c_ns = _c_time(tmp / spec.name, spec, r["Yd"], tmp)
            pin_ns = _pin_cpp(spec, model, tmp) if cpp and c_ns is not None else None
            if c_ns is not None:
                line = f"compiled: our C Yd {c_ns:.0f} ns/call"
                if pin_ns is not None:
                    line += (
                        f"; Pinocchio computeJointTorqueRegressor {pin_ns:.0f} ns/call; ratio "
                        f"Pinocchio/ours {pin_ns / c_ns:.2f}× (target > 1: "
                        f"{'met' if pin_ns > c_ns else 'MISSED'})"
                    )
                print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
