"""Experiments that reproduce the papers' results in simulation: ``modelgen experiment NAME``.

Each experiment is a module in this package with ``NAME`` (the CLI name) and
``run(out: Path, progress) -> dict``; it returns the JSON-able results and writes its PNG plots
into ``out``. :func:`run_experiment` writes ``out/NAME.json`` and ``out/NAME.md`` from the result
(through :mod:`modelgen.experiments.report`). Register a module in :data:`MODULES`.
"""

from __future__ import annotations

import importlib
from pathlib import Path

# CLI name -> module under modelgen.experiments
MODULES: dict[str, str] = {
    "impedance-finger": "impedance_finger",
    "max-torque-force": "max_torque_force",
    "sync-finger": "sync_finger",
    "astc-arms": "astc_arms",
}


def names() -> list[str]:
    return sorted(MODULES)


def run_experiment(name: str, out: Path, progress=print) -> dict:
    from modelgen.errors import ModelgenError
    from modelgen.experiments.report import write_report
    if name not in MODULES:
        from modelgen.errors import did_you_mean
        raise ModelgenError(f"unknown experiment '{name}'{did_you_mean(name, MODULES)}; known: {', '.join(names()) or 'none'}")
    module = importlib.import_module(f"modelgen.experiments.{MODULES[name]}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    result = module.run(out, progress)
    write_report(name, result, out)
    return result
