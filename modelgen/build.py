"""``modelgen build``: specs → verified generated packages, deterministic, incremental, atomic.

Each model is written to a staging folder inside the output folder, imported from there,
verified against Pinocchio, and only then swapped in place of ``<out>/<name>/``; any failure
leaves the previous package untouched. A model whose spec hash (and URDF hash) and generator
fingerprint match its manifest is skipped.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import json
import os
import shutil
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import modelgen
from modelgen.errors import BuildError, ModelgenError, SpecError, VerificationError
from modelgen.spec.load import load_spec


GENERATOR_SOURCES = ("spec", "model", "algorithms", "codegen", "ir.py", "build.py", "__init__.py")


def generator_fingerprint() -> str:
    """sha256 over the sources that shape generated files (not the CLI, checks or experiments):
    a changed generator rebuilds every model."""
    root = Path(modelgen.__file__).parent
    h = hashlib.sha256(modelgen.__version__.encode())
    paths = []
    for entry in GENERATOR_SOURCES:
        paths += sorted((root / entry).rglob("*.py")) if (root / entry).is_dir() else [root / entry]
    for path in paths:
        h.update(path.relative_to(root).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


@dataclass
class BuildResult:
    built: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    timings: dict[str, dict] = field(default_factory=dict)
    spec_errors: int = 0


def default_specs(root: Path = Path(".")) -> list[Path]:
    return sorted((root / "specs").glob("*.yaml"))


def shown_path(path: Path) -> str:
    try:
        return path.resolve().relative_to(Path.cwd().resolve()).as_posix()
    except ValueError:
        return str(path)


def build(specs: list[Path], out: Path, verify: bool = True, force: bool = False, log=print,
          compile_c: bool = False) -> BuildResult:
    """Build ``specs`` into ``out``; ``compile_c`` (on in ``modelgen build`` unless ``--no-c``)
    compiles each model's C kernels into its package folder and gates the C backend against
    Pinocchio too. The .so is never committed; without it the C backend compiles on first use."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    result = BuildResult()
    fingerprint = generator_fingerprint()
    _write_support(out)
    names: dict[str, str] = {}
    for i, path in enumerate(specs, 1):
        tag = f"[{i}/{len(specs)}]"
        shown = shown_path(Path(path))
        try:
            spec = load_spec(path, shown)
        except SpecError as exc:
            log(f"{tag} error: {exc}")
            result.failed[shown] = str(exc)
            result.spec_errors += 1
            continue
        if spec.name in names:
            msg = f"{shown}:1 name={spec.name}: model name already used by {names[spec.name]}"
            log(f"{tag} error: {msg}")
            result.failed[shown] = msg
            result.spec_errors += 1
            continue
        names[spec.name] = shown
        for w in spec.warnings:
            log(f"{tag} warning: {w}")
        urdf_sha = _urdf_sha(spec)
        if not force and _up_to_date(out / spec.name, spec.sha256, urdf_sha, fingerprint):
            log(f"{tag} {spec.name}: up to date")
            if compile_c:
                from modelgen.codegen.c_package import compile_package
                ok, note = compile_package(out / spec.name, spec.name)
                if not note.endswith("present"):
                    log(f"{tag} {spec.name}: {note}")
            result.skipped.append(spec.name)
            continue
        try:
            timing = _build_one(spec, out, fingerprint, urdf_sha, verify, tag, log, compile_c)
            result.built.append(spec.name)
            result.timings[spec.name] = timing
        except ModelgenError as exc:
            log(f"{tag} {spec.name}: FAILED, previous output kept\n{exc}")
            result.failed[spec.name] = str(exc)
    return result


def _urdf_sha(spec) -> str | None:
    if spec.urdf is None:
        return None
    from modelgen.spec.urdf import resolve_urdf
    return hashlib.sha256(resolve_urdf(spec.urdf, Path(spec.source).resolve()).read_bytes()).hexdigest()


def _up_to_date(folder: Path, sha: str, urdf_sha: str | None, fingerprint: str) -> bool:
    try:
        man = json.loads((folder / "manifest.json").read_text())
    except (OSError, ValueError):
        return False
    return (man.get("spec_sha256") == sha and man.get("urdf_sha256") == urdf_sha
            and man.get("generator", {}).get("fingerprint") == fingerprint)


def _write_support(out: Path) -> None:
    from modelgen.codegen.package import support_files, top_init_text
    files = dict(support_files())
    files["__init__.py"] = top_init_text()
    for name, text in files.items():
        _atomic_write(out / name, text)


def _atomic_write(path: Path, text: str) -> None:
    if path.exists() and path.read_text() == text:
        return
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    with os.fdopen(fd, "w") as fh:
        fh.write(text)
    os.replace(tmp, path)


def _build_one(spec, out: Path, fingerprint: str, urdf_sha, verify: bool, tag: str, log, compile_c: bool = True) -> dict:
    from modelgen.codegen.package import package_files
    from modelgen.model.derive import derive
    t0 = time.perf_counter()
    count = [0]

    def progress(kernel):
        count[0] += 1
        if sys.stdout.isatty():
            print(f"\r{tag} {spec.name}: deriving {kernel:<40}", end="", flush=True)
    try:
        model = derive(spec, progress)
    except (ValueError, NotImplementedError, RuntimeError) as exc:
        raise BuildError(f"derivation failed: {exc}") from None
    t_derive = time.perf_counter() - t0
    if sys.stdout.isatty():
        print("\r" + " " * 80 + "\r", end="")
    source = spec.source  # as shown to the user: relative to the working directory (the project root)
    extra = {"urdf_sha256": urdf_sha}
    files = package_files(model, modelgen.__version__, fingerprint, source, extra)
    stage = Path(tempfile.mkdtemp(dir=out, prefix=f".stage-{spec.name}-"))
    try:
        pkg_dir = stage / spec.name
        pkg_dir.mkdir()
        for name, text in files.items():
            (pkg_dir / name).write_text(text)
        t_c = time.perf_counter()
        c_ok, c_note = False, "C not compiled (--no-c)"
        if compile_c:
            from modelgen.codegen.c_package import compile_package
            c_ok, c_note = compile_package(pkg_dir, spec.name)
        t_c = time.perf_counter() - t_c
        t1 = time.perf_counter()
        ops = sum(r.op_count for r in model.routines)
        if verify:
            from modelgen.crosscheck.verify import error_table, failures, verify_package
            pkg = import_staged(stage, spec.name, out)
            errors = verify_package(pkg, spec)
            if c_ok:  # the C backend passes the same gate
                errors.update({f"c:{k}": v for k, v in verify_package(pkg.c_backend, spec).items()})
            bad = failures(errors)
            if bad:
                raise VerificationError(f"{spec.name} disagrees with Pinocchio (relative error > 1e-9); "
                                        f"use --no-verify to write it anyway\n{error_table(bad)}")
        t_verify = time.perf_counter() - t1
        _swap(pkg_dir, out / spec.name)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    log(f"{tag} {spec.name}: {len(model.routines)} kernels, {ops} ops, derived in {t_derive:.2f} s"
        + (f", verified in {t_verify:.2f} s" if verify else ", NOT verified (--no-verify)")
        + f"; {c_note}" + (f" in {t_c:.2f} s" if c_ok else ""))
    return {"derive_s": t_derive, "verify_s": t_verify, "kernels": len(model.routines), "ops": ops}


def import_staged(stage: Path, name: str, out: Path | None = None):
    """Import ``stage/<name>`` under a unique top-level name (support files from ``out``)."""
    if out is not None and Path(out).resolve() != Path(stage).resolve():
        for f in ("__init__.py", "_support.py", "_c_support.py"):
            shutil.copy(out / f, stage / f)
    top = f"_modelgen_stage_{abs(hash(str(stage)))}"
    spec = importlib.util.spec_from_file_location(top, stage / "__init__.py", submodule_search_locations=[str(stage)])
    module = importlib.util.module_from_spec(spec)
    sys.modules[top] = module
    spec.loader.exec_module(module)
    return importlib.import_module(f"{top}.{name}")


def _swap(new: Path, target: Path) -> None:
    """Replace ``target`` by ``new`` with two renames (the old folder is removed last)."""
    old = None
    if target.exists():
        old = target.with_name(f".{target.name}.old-{os.getpid()}")
        os.replace(target, old)
    os.replace(new, target)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
