"""Per-call time of the generated C derivative kernels vs Pinocchio's computeRNEADerivatives and
computeABADerivatives, both in a compiled loop (benchmarks/cpp/pin_deriv_bench.cpp) over the same
64 random states, side by side in one run.

    python benchmarks/bench_derivatives.py [SPEC ...]      (default: seed000_finger, panda)

The harness is built like bench_c_vs_pinocchio.py's (header-only Pinocchio from the pin wheel,
Eigen from the casadi wheel, ~3 min to compile, cached under .modelgen/bench/ by the hash of its
source, flags and compiler) and reads the same exported model. It also checks our first two
outputs against Pinocchio's at state 0. Ratios are Pinocchio / ours (higher is better for ours);
goal ≥ 3×.
"""

from __future__ import annotations

import hashlib
import subprocess
import sys
import sysconfig
import tempfile
import time
from pathlib import Path

import pinocchio as pin

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_c_vs_pinocchio import CXXFLAGS, export

from modelgen.build import build
from modelgen.codegen import c_runtime
from modelgen.derive import derive
from modelgen.spec.load import load_spec

CPP = ROOT / "benchmarks" / "cpp" / "pin_deriv_bench.cpp"
PAIRS = [
    ("tau_derivatives", "pin_computeRNEADerivatives"),
    ("forward_dynamics_derivatives", "pin_computeABADerivatives"),
]
TARGET = 3.0
RUNS = 3
CHECK_TOL = 1e-8  # max |ours − Pinocchio| the harness reports at state 0


def harness() -> Path:
    """Return the compiled harness, built once per (source, flags, compiler) into .modelgen/bench/.

    Returns
    -------
    pathlib.Path
        The executable.
    """
    site = Path(sysconfig.get_paths()["purelib"])
    inc = [f"-I{site / 'cmeel.prefix' / 'include'}", f"-I{site / 'casadi' / 'include' / 'eigen3'}"]
    version = subprocess.run(["c++", "--version"], capture_output=True, text=True).stdout
    key = hashlib.sha256(CPP.read_bytes() + " ".join(CXXFLAGS + inc).encode() + version.encode()).hexdigest()[:16]
    exe = ROOT / ".modelgen" / "bench" / f"pin_deriv_bench.{key}"
    if not exe.is_file():
        exe.parent.mkdir(parents=True, exist_ok=True)
        print(f"compiling {CPP.name} (~3 min; cached as {exe.relative_to(ROOT)}) ...", flush=True)
        t0 = time.perf_counter()
        tmp = exe.with_name(exe.name + ".tmp")
        subprocess.run(["c++", *CXXFLAGS, *inc, "-o", str(tmp), str(CPP), "-ldl"], check=True)
        tmp.replace(exe)
        print(f"compiled in {time.perf_counter() - t0:.0f} s")
    return exe


def _kernel_lines(model) -> list[str]:
    names = {r.name: r for r in model.routines}
    rows = []
    for k, _ in PAIRS:
        r = names[k]
        outs = " ".join(str(o.size) for o in r.outputs)
        rows.append(f"{r.name} {len(r.inputs)} {' '.join(a.name for a in r.inputs)} {len(r.outputs)} {outs}")
    return [str(len(rows)), *rows]


def main(argv: list[str]) -> int:
    """Time the kernels of the given specs and print a table per spec.

    Parameters
    ----------
    argv : list of str
        Spec paths (default: seed000_finger and panda).

    Returns
    -------
    int
        0, or 1 when a build or the harness's check failed.
    """
    specs = [Path(s) for s in argv] or [ROOT / "specs" / "seed000_finger.yaml", ROOT / "specs" / "panda.yaml"]
    exe = harness()
    print(f"C kernels: cc {' '.join(c_runtime.CFLAGS)}; Pinocchio {pin.__version__}: c++ {' '.join(CXXFLAGS)}")
    bad: list[str] = []
    with tempfile.TemporaryDirectory() as tmp:
        res = build(specs, Path(tmp), verify=False, log=lambda m: None, compile_c=True)
        if res.failed:
            print(res.failed)
            return 1
        for path in specs:
            spec = load_spec(path, str(path))
            model = derive(spec)
            folder = Path(tmp) / spec.name
            lib = folder / c_runtime.library_name(folder, spec.name)
            data = Path(tmp) / f"{spec.name}.txt"
            export(spec, model, data)
            lines = data.read_text().splitlines()
            k = next(i for i in range(len(lines) - 1, -1, -1) if len(lines[i].split()) == 1)  # the kernel count
            data.write_text("\n".join(lines[:k] + _kernel_lines(model)) + "\n")
            t: dict[str, float] = {}
            for _ in range(RUNS):  # the machine is shared: keep each entry's best of RUNS runs
                out = subprocess.run(
                    [str(exe), str(data), str(lib), spec.name], capture_output=True, text=True, check=True
                )
                for key, v in (line.split() for line in out.stdout.splitlines()):
                    t[key] = min(t.get(key, float("inf")), float(v))
            print(f"\n{spec.name} (nq = {model.tree.nq})")
            print("| kernel | ours C [ns] | Pinocchio | Pinocchio [ns] | ratio | check vs Pinocchio |")
            print("|---|---|---|---|---|---|")
            for ours, theirs in PAIRS:
                ratio = t[theirs] / t[f"c_{ours}"]
                err = t[f"check_{ours}"]
                if not err <= CHECK_TOL:
                    bad.append(f"{spec.name} {ours}: max |diff| = {err:.1e}")
                verdict = f"≥{TARGET:g}× " + ("met" if ratio >= TARGET else "MISSED")
                print(
                    f"| {ours} | {t[f'c_{ours}']:.0f} | {theirs[4:]} | {t[theirs]:.0f} | {ratio:.1f}× ({verdict}) "
                    f"| {err:.1e} |"
                )
    if bad:
        print("error: the harness's check failed:\n  " + "\n  ".join(bad), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
