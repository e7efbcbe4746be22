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
from concurrent.futures import ThreadPoolExecutor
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
    pool = ThreadPoolExecutor(max_workers=2)
    pending: list[_Staged] = []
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
            staged = _stage(spec, out, fingerprint, urdf_sha, tag)
        except ModelgenError as exc:
            log(f"{tag} {spec.name}: FAILED, previous output kept\n{exc}")
            result.failed[spec.name] = str(exc)
            continue
        # the C compiler runs in the background while the next model is derived
        staged.compiling = pool.submit(_compile, staged.pkg_dir, spec.name) if compile_c else None
        pending.append(staged)
        while len(pending) > 2:
            _finish(pending.pop(0), verify, log, result)
    for staged in pending:
        _finish(staged, verify, log, result)
    pool.shutdown()
    return result


def _compile(folder: Path, name: str) -> tuple[bool, str, float]:
    from modelgen.codegen.c_package import compile_package
    t = time.perf_counter()
    ok, note = compile_package(folder, name)
    return ok, note, time.perf_counter() - t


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


@dataclass
class _Staged:
    """A derived model written to a staging folder, waiting for its C compile and the gate."""

    spec: object
    model: object
    stage: Path
    out: Path
    tag: str
    t_derive: float
    compiling: object = None

    @property
    def pkg_dir(self) -> Path:
        return self.stage / self.spec.name


def _stage(spec, out: Path, fingerprint: str, urdf_sha, tag: str) -> _Staged:
    """Derive ``spec`` and write its package into a fresh staging folder inside ``out``."""
    from modelgen.codegen.package import package_files
    from modelgen.model.derive import derive
    t0 = time.perf_counter()

    def progress(kernel):
        if sys.stdout.isatty():
            print(f"\r{tag} {spec.name}: deriving {kernel:<40}", end="", flush=True)
    try:
        model = derive(spec, progress)
    except (ValueError, NotImplementedError, RuntimeError) as exc:
        raise BuildError(f"derivation failed: {exc}") from None
    finally:
        if sys.stdout.isatty():
            print("\r" + " " * 80 + "\r", end="")
    t_derive = time.perf_counter() - t0
    source = spec.source  # as shown to the user: relative to the working directory (the project root)
    files = package_files(model, modelgen.__version__, fingerprint, source, {"urdf_sha256": urdf_sha})
    stage = Path(tempfile.mkdtemp(dir=out, prefix=f".stage-{spec.name}-"))
    (stage / spec.name).mkdir()
    for name, text in files.items():
        (stage / spec.name / name).write_text(text)
    return _Staged(spec, model, stage, out, tag, t_derive)


def _finish(st: _Staged, verify: bool, log, result: BuildResult) -> None:
    """Wait for the compile, run the Pinocchio gate (NumPy and C), swap the package in place."""
    spec, model = st.spec, st.model
    try:
        c_ok, c_note, t_c = st.compiling.result() if st.compiling else (False, "C not compiled (--no-c)", 0.0)
        t1 = time.perf_counter()
        ops = sum(r.op_count for r in model.routines)
        if verify:
            from modelgen.crosscheck.verify import error_table, failures, verify_package
            pkg = import_staged(st.stage, spec.name, st.out)
            errors = verify_package(pkg, spec)
            if c_ok:  # the C backend passes the same gate
                errors.update({f"c:{k}": v for k, v in verify_package(pkg.c_backend, spec).items()})
            bad = failures(errors)
            if bad:
                raise VerificationError(f"{spec.name} disagrees with Pinocchio (relative error > 1e-9); "
                                        f"use --no-verify to write it anyway\n{error_table(bad)}")
        t_verify = time.perf_counter() - t1
        _swap(st.pkg_dir, st.out / spec.name)
    except ModelgenError as exc:
        log(f"{st.tag} {spec.name}: FAILED, previous output kept\n{exc}")
        result.failed[spec.name] = str(exc)
        return
    finally:
        shutil.rmtree(st.stage, ignore_errors=True)
    log(f"{st.tag} {spec.name}: {len(model.routines)} kernels, {ops} ops, derived in {st.t_derive:.2f} s"
        + (f", verified in {t_verify:.2f} s" if verify else ", NOT verified (--no-verify)")
        + f"; {c_note}" + (f" in {t_c:.2f} s" if c_ok else ""))
    result.built.append(spec.name)
    result.timings[spec.name] = {"derive_s": st.t_derive, "verify_s": t_verify, "compile_s": t_c,
                                 "kernels": len(model.routines), "ops": ops}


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
