"""Build speed and NumPy batch throughput (issue: core toolchain). Prints figures measured here.

    python benchmarks/bench_build.py

- `modelgen build` of every shipped spec from scratch (target < 20 s), a rebuild with nothing
  changed (target < 1 s), the 7-joint Panda alone (target < 15 s): wall time of the CLI process.
- Batched NumPy M of the seed-000 finger on 100,000 configurations (target ≥ 2 M/s), beside
  Pinocchio's crba called in a Python loop for scale.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _cli(*args) -> float:
    t = time.perf_counter()
    subprocess.run([sys.executable, "-m", "modelgen", "build", *args], cwd=ROOT, check=True, capture_output=True)
    return time.perf_counter() - t


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        out = str(Path(tmp) / "gen")
        scratch = _cli("--out", out, "--force")
        noop = _cli("--out", out)
        panda = _cli("specs/panda.yaml", "--out", str(Path(tmp) / "panda"), "--force")
    print(f"build all specs from scratch: {scratch:6.2f} s   (target < 20 s)  ratio {20 / scratch:5.1f}x under")
    print(f"rebuild, nothing changed:     {noop:6.2f} s   (target < 1 s)   ratio {1 / noop:5.1f}x under")
    print(f"panda (7 joints, URDF):       {panda:6.2f} s   (target < 15 s)  ratio {15 / panda:5.1f}x under")

    sys.path.insert(0, str(ROOT))
    from generated import seed000_finger as f

    q = np.random.default_rng(0).uniform(-1, 1, (100_000, f.NQ))
    f.M(q[:10])
    best = min(_timed(lambda: f.M(q)) for _ in range(5))
    rate = len(q) / best
    print(
        f"NumPy M, batch of 100k:       {rate / 1e6:6.2f} M configurations/s (target >= 2 M/s)  ratio "
        f"{rate / 2e6:4.1f}x"
    )
    single = min(_timed(lambda: f.M(q[0])) for _ in range(2000))
    print(f"NumPy M, one state:           {single * 1e6:6.2f} us per call")
    try:
        import pinocchio as pin

        from modelgen.crosscheck.pinocchio_model import reference_model
        from modelgen.spec.load import load_spec

        ref = reference_model(load_spec(ROOT / "specs/seed000_finger.yaml"))
        d = ref.model.createData()
        qs = [ref.q_pin(x) for x in q[:20000]]
        t = time.perf_counter()
        for x in qs:
            pin.crba(ref.model, d, x)
        dt = time.perf_counter() - t
        print(
            f"Pinocchio crba, Python loop:  {len(qs) / dt / 1e6:6.2f} M configurations/s  (NumPy batch is "
            f"{rate / (len(qs) / dt):.1f}x that)"
        )
    except ImportError:
        pass


def _timed(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


if __name__ == "__main__":
    main()
