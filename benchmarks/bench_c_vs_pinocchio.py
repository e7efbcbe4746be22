"""Per-call time of the generated C kernels vs Pinocchio's compiled algorithms, both in a compiled
loop (benchmarks/cpp/pin_bench.cpp) over the same 64 random states, side by side in one run.

    python benchmarks/bench_c_vs_pinocchio.py [SPEC ...]      (default: seed000_finger, panda)

The C++ harness is header-only Pinocchio (from the pin wheel, Eigen from the casadi wheel) and
takes ~3 minutes to compile; the binary is cached under .modelgen/bench/ keyed by the hash of
its source, flags and compiler, so later runs start at once. It rebuilds the Pinocchio model from
exported placements and inertias (no URDF parser), loads the model's C kernels (compiled with
the package's flags) with dlopen, and prints ns per call. Ratios are Pinocchio / ours (higher is
better for ours). Targets: ≥4× M (vs crba), ≥5× G and τ, ≥2× C (vs computeCoriolisMatrix).
Yd (Slotine-Li regressor, evaluated with qdr = qd, qddr = qdd) is timed against
computeJointTorqueRegressor, which computes the same Y(q, qd, qdd) (column layout differs).
"""

from __future__ import annotations

import hashlib
import subprocess
import sys
import sysconfig
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from modelgen.build import build
from modelgen.codegen import c_runtime
from modelgen.crosscheck.pinocchio_model import frame_id, reference_model
from modelgen.derive import derive
from modelgen.spec.load import load_spec

CPP = ROOT / "benchmarks" / "cpp" / "pin_bench.cpp"
CXXFLAGS = [
    "-std=c++17",
    "-O3",
    "-DNDEBUG",
    "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
    "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
    "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
    "-DBOOST_FUSION_INVOKE_MAX_ARITY=12",
]
PAIRS = [
    ("M", "pin_crba", 4.0),
    ("C", "pin_computeCoriolisMatrix", 2.0),
    ("G", "pin_computeGeneralizedGravity", 5.0),
    ("tau", "pin_rnea", 5.0),
    ("Yd", "pin_computeJointTorqueRegressor", None),
    ("jacobian_tip", "pin_computeFrameJacobian", None),
    ("forward_dynamics_nofriction", "pin_aba", 1.0),
]
RUNS = 3
CHECK_M_TOL = 1e-9  # max |our C M − Pinocchio's crba| the harness reports (check_M)
AXES = {(1.0, 0.0, 0.0): "X", (0.0, 1.0, 0.0): "Y", (0.0, 0.0, 1.0): "Z"}


def harness() -> Path:
    """The compiled harness, built once per (source, flags, compiler) into .modelgen/bench/."""
    site = Path(sysconfig.get_paths()["purelib"])
    inc = [f"-I{site / 'cmeel.prefix' / 'include'}", f"-I{site / 'casadi' / 'include' / 'eigen3'}"]
    version = subprocess.run(["c++", "--version"], capture_output=True, text=True).stdout
    key = hashlib.sha256(CPP.read_bytes() + " ".join(CXXFLAGS + inc).encode() + version.encode()).hexdigest()[:16]
    exe = ROOT / ".modelgen" / "bench" / f"pin_bench.{key}"
    if not exe.is_file():
        exe.parent.mkdir(parents=True, exist_ok=True)
        print(
            f"compiling {CPP.name} (header-only Pinocchio, ~3 min; cached as {exe.relative_to(ROOT)}) ...", flush=True
        )
        t0 = time.perf_counter()
        tmp = exe.with_name(exe.name + ".tmp")
        subprocess.run(["c++", *CXXFLAGS, *inc, "-o", str(tmp), str(CPP), "-ldl"], check=True)
        tmp.replace(exe)
        print(f"compiled in {time.perf_counter() - t0:.0f} s")
    return exe


def _joint_type(jm) -> tuple[str, np.ndarray]:
    short = jm.shortname()
    for kind, letter in (("Revolute", "R"), ("Prismatic", "P")):
        if short.startswith(f"JointModel{kind}Unaligned") or short.startswith(f"JointModel{letter}"):
            if "Unaligned" in short:
                axis = np.array(jm.extract().axis, dtype=float)
                return (letter + AXES[tuple(axis)], axis) if tuple(axis) in AXES else (letter + "U", axis)
            return short[len("JointModel") :], np.zeros(3)
    raise NotImplementedError(f"joint {short}: not supported by the benchmark harness")


def export(spec, model, path: Path, n_states: int = 64, seed: int = 0) -> None:
    ref = reference_model(spec)
    m = ref.model
    if not np.array_equal(ref.perm, np.arange(m.nv)) or m.nq != m.nv:
        raise NotImplementedError(f"{spec.name}: benchmark expects Pinocchio's joint order and nq == nv")
    rows = [f"{m.nq} {m.nv} {m.njoints - 1} " + " ".join(repr(float(g)) for g in m.gravity.linear)]
    for j in range(1, m.njoints):
        kind, axis = _joint_type(m.joints[j])
        X, I = m.jointPlacements[j], m.inertias[j]
        Ic = I.inertia
        vals = [
            *axis,
            *X.rotation.reshape(-1),
            *X.translation,
            I.mass,
            *I.lever,
            Ic[0, 0],
            Ic[0, 1],
            Ic[1, 1],
            Ic[0, 2],
            Ic[1, 2],
            Ic[2, 2],
            m.armature[m.joints[j].idx_v],
        ]
        rows.append(f"{m.parents[j]} {kind} " + " ".join(repr(float(v)) for v in vals))
    f = m.frames[frame_id(ref, "tip")]
    rows.append(
        f"{f.parentJoint} "
        + " ".join(repr(float(v)) for v in [*f.placement.rotation.reshape(-1), *f.placement.translation])
    )
    p0 = [float(v) for v in spec.parameters.values()]
    rows.append(f"{len(p0)} " + " ".join(repr(v) for v in p0))
    rng = np.random.default_rng(seed)
    rows.append(str(n_states))
    for _ in range(n_states):
        q, qd, qdd = rng.uniform(-np.pi, np.pi, m.nv), rng.normal(size=m.nv) * 2, rng.normal(size=m.nv) * 3
        rows.append(" ".join(repr(float(v)) for v in [*ref.q_pin(q), *ref.v_pin(qd), *ref.v_pin(qdd), *q, *qd, *qdd]))
    names = {r.name: r for r in model.routines}
    ks = [names[k] for k, _, _ in PAIRS if k in names]
    rows.append(str(len(ks)))
    for r in ks:
        rows.append(f"{r.name} {len(r.inputs)} {' '.join(a.name for a in r.inputs)} {r.outputs[0].size}")
    path.write_text("\n".join(rows) + "\n")


def main(argv: list[str]) -> int:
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
            t: dict[str, float] = {}
            for _ in range(RUNS):  # the machine is shared: keep each entry's best of RUNS runs
                out = subprocess.run(
                    [str(exe), str(data), str(lib), spec.name], capture_output=True, text=True, check=True
                )
                for k, v in (line.split() for line in out.stdout.splitlines()):
                    t[k] = min(t.get(k, float("inf")), float(v))
            print(f"\n{spec.name} (nq = {model.tree.nq}); M check vs crba: max |diff| = {t['check_M']:.1e}")
            if not t["check_M"] <= CHECK_M_TOL:  # NaN fails too
                bad.append(f"{spec.name}: M vs crba max |diff| = {t['check_M']:.1e} > {CHECK_M_TOL:g}")
            print("| kernel | ours C [ns] | Pinocchio | Pinocchio [ns] | ratio | target |\n|---|---|---|---|---|---|")
            for ours, theirs, target in PAIRS:
                if f"c_{ours}" not in t:
                    print(f"| {ours} | (no kernel) | {theirs[4:]} | {t[theirs]:.0f} | | |")
                    continue
                ratio = t[theirs] / t[f"c_{ours}"]
                verdict = "" if target is None else (f"≥{target:g}× " + ("met" if ratio >= target else "MISSED"))
                print(f"| {ours} | {t[f'c_{ours}']:.0f} | {theirs[4:]} | {t[theirs]:.0f} | {ratio:.1f}× | {verdict} |")
    if bad:
        print(
            "error: the harness's M check failed (the timings compare different models):\n  " + "\n  ".join(bad),
            file=sys.stderr,
        )
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
