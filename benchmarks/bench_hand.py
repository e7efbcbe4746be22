"""The whole 16-joint Allegro hand (specs/allegro_hand.yaml): cold build time and C vs Pinocchio.

    python benchmarks/bench_hand.py [--runs N] [--no-speed]

1. Cold build (target < 30 s): ``modelgen build specs/allegro_hand.yaml --out TMP`` in a fresh
   temporary output folder, as a subprocess (all kernels, C compiled, the Pinocchio gate on, as
   ``modelgen build`` does by default); wall time of the process, best and worst of N runs, and
   the split the build reports (derivation, C compile, gate), plus the largest kernels by op count.
2. Speed (targets: M ≥ 3× crba, tau ≥ 3× rnea, forward dynamics ≥ 3× aba): runs
   ``benchmarks/bench_c_vs_pinocchio.py`` on the hand, side by side in one run. That harness
   needs our joint order to be Pinocchio's, and Pinocchio's URDF parser orders a link's child joints
   by name (the thumb, joint_12.0, comes before the middle finger, joint_4.0), while ours follows
   the file. So the benchmark runs on a copy of the URDF whose <joint> elements are listed in
   Pinocchio's order: the same bodies, placements and inertias, the same 16 joints, only q
   permuted; the op counts of M, tau and forward_dynamics are printed for both orders.
   The first run compiles the C++ harness (a few minutes, then cached in .modelgen/bench/).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "specs" / "allegro_hand.yaml"
TARGET_BUILD_S = 30.0
TARGET_RATIO = 3.0
SPEED_PAIRS = {"M": "crba", "tau": "rnea", "forward_dynamics_nofriction": "aba"}
LOG_LINE = re.compile(r"derived in ([\d.]+) s, verified in ([\d.]+) s; C compiled .* in ([\d.]+) s")


def cold_build(out: Path) -> tuple[float, dict]:
    """Wall time of one ``modelgen build`` of the hand into the fresh folder ``out``, and the split it logs."""
    env = {**os.environ, "MODELGEN_CACHE": str(out.parent / f"{out.name}-cache")}  # no C library from earlier runs
    t = time.perf_counter()
    run = subprocess.run(
        [sys.executable, "-m", "modelgen", "build", str(SPEC), "--out", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env=env,
    )
    wall = time.perf_counter() - t
    if run.returncode != 0:
        sys.exit(f"build failed:\n{run.stdout}\n{run.stderr}")
    m = LOG_LINE.search(run.stdout)
    split = dict(zip(("derive_s", "verify_s", "compile_s"), map(float, m.groups()))) if m else {}
    return wall, split


def largest_kernels(folder: Path, k: int = 8) -> list[tuple[str, int]]:
    man = json.loads((folder / "manifest.json").read_text())
    return sorted(((e["name"], e["ops"]) for e in man["kernels"]), key=lambda e: -e[1])[:k]


def pinocchio_order_copy(tmp: Path) -> Path:
    """The hand's spec on a copy of its URDF with the <joint> elements in Pinocchio's order (child
    joints of a link sorted by name, depth first): our q order is then Pinocchio's."""
    sys.path.insert(0, str(ROOT))
    from modelgen.spec.load import load_spec
    from modelgen.spec.urdf import resolve_urdf

    spec = load_spec(SPEC)
    urdf = resolve_urdf(spec.urdf, SPEC.resolve())
    tree = ET.parse(urdf)
    robot = tree.getroot()
    joints = robot.findall("joint")
    children: dict[str, list] = {}
    for j in joints:
        children.setdefault(j.find("parent").get("link"), []).append(j)
    ordered, stack = [], sorted(children.get(spec.base, []), key=lambda j: j.get("name"), reverse=True)
    while stack:
        j = stack.pop()
        ordered.append(j)
        stack.extend(sorted(children.get(j.find("child").get("link"), []), key=lambda j: j.get("name"), reverse=True))
    ordered += [j for j in joints if j not in ordered]
    for j in joints:
        robot.remove(j)
    robot.extend(ordered)
    tree.write(tmp / "allegro_pinocchio_order.urdf", encoding="unicode")
    text = SPEC.read_text()
    text = re.sub(r"^urdf: .*$", "urdf: allegro_pinocchio_order.urdf", text, count=1, flags=re.M)
    (tmp / "allegro_hand.yaml").write_text(text)
    return tmp / "allegro_hand.yaml"


def op_counts(spec_path: Path) -> dict[str, int]:
    from modelgen.derive import derive
    from modelgen.spec.load import load_spec

    model = derive(load_spec(spec_path))
    return {r.name: r.op_count for r in model.routines if r.name in SPEED_PAIRS}


def speed(tmp: Path) -> int:
    spec = pinocchio_order_copy(tmp)
    ours, permuted = op_counts(SPEC), op_counts(spec)
    print(
        "op counts, file order / Pinocchio order: " + ", ".join(f"{k} {ours[k]} / {permuted[k]}" for k in SPEED_PAIRS)
    )
    run = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "bench_c_vs_pinocchio.py"), str(spec)],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    print(run.stdout, end="")
    if run.returncode != 0:
        print(run.stderr, file=sys.stderr)
        return run.returncode
    rows = {cells[1]: cells for cells in (line.split("|") for line in run.stdout.splitlines()) if len(cells) > 6}
    missed = []
    for ours_k, theirs in SPEED_PAIRS.items():
        row = rows.get(f" {ours_k} ")
        if row is None:
            missed.append(f"{ours_k}: not timed")
            continue
        ratio = float(row[5].strip().rstrip("×"))
        ok = ratio >= TARGET_RATIO
        verdict = "met" if ok else "MISSED"
        print(f"{ours_k:>28} vs {theirs:<5} {ratio:5.1f}×  (target ≥ {TARGET_RATIO:g}×: {verdict})")
        if not ok:
            missed.append(f"{ours_k} {ratio:.1f}×")
    if missed:
        print("speed target missed: " + ", ".join(missed))
    return 0


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3, help="cold builds to time (default 3)")
    ap.add_argument("--no-speed", action="store_true", help="only the build time")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        walls, splits = [], []
        for k in range(args.runs):
            out = Path(tmp) / f"out{k}"  # fresh each time: nothing is up to date
            wall, split = cold_build(out)
            walls.append(wall)
            splits.append(split)
            d, cc, g = (split.get(key, float("nan")) for key in ("derive_s", "compile_s", "verify_s"))
            print(
                f"cold build {k + 1}: {wall:5.1f} s  (derive {d:.1f} s, C compile {cc:.1f} s, gate {g:.1f} s)",
                flush=True,
            )
        best = min(walls)
        print(
            f"allegro_hand cold build: best {best:.1f} s, worst {max(walls):.1f} s of {len(walls)} "
            f"(target < {TARGET_BUILD_S:g} s: {'met' if max(walls) < TARGET_BUILD_S else 'MISSED'})"
        )
        big = largest_kernels(Path(tmp) / "out0" / "allegro_hand")
        print("largest kernels (ops): " + ", ".join(f"{n} {o}" for n, o in big))
        if args.no_speed:
            return 0
        return speed(Path(tmp))


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
