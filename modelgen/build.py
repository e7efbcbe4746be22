"""``modelgen build``: specs → verified generated packages, deterministic, incremental, atomic.

Each model is derived into a staging folder inside the output folder, imported from there,
verified against Pinocchio, and only then exchanged with ``<out>/<name>/`` in one atomic
``renameat2(RENAME_EXCHANGE)``: a reader, or a build killed at any point, sees the old or the
new package, never none and never a mix. Builds into one output folder are serialized by a
lock, and the build holding it first removes what killed builds left behind. Each spec is
isolated: any failure (a crash included) keeps that model's previous package and the other
specs still build. A model is skipped when its spec hash (and URDF hash) and generator
fingerprint match its manifest and every file the manifest lists has the listed sha256.
See "Atomic and serialized builds" in docs/developers.md.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import shutil
import sys
import time
import traceback
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import modelgen
from modelgen import outdir, packages
from modelgen.errors import BuildError, ModelgenError, SpecError, VerificationError
from modelgen.outdir import shown_path
from modelgen.spec.load import load_spec

GENERATOR_SOURCES = (
    "spec",
    "model",
    "algorithms",
    "derive",
    "codegen",
    "ir.py",
    "ir_passes.py",
    "build.py",
    "rotation.py",
    "symbolic.py",
    "__init__.py",
)


def generator_fingerprint() -> str:
    """sha256 over the sources that shape generated files (not the CLI, checks or experiments).

    A changed generator rebuilds every model.

    Returns
    -------
    str
        The first 16 hexadecimal digits of the hash.
    """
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
    """Outcome of :func:`build`.

    Parameters
    ----------
    built : list of str
        Names of the models built.
    skipped : list of str
        Names of the models already up to date.
    failed : dict of str to str
        Model name (or the spec as shown, before its name is known) → error message.
    timings : dict of str to dict
        Model name → ``derive_s``, ``verify_s``, ``compile_s`` (seconds), ``kernels`` and ``ops``.
    spec_errors : int
        Number of failures that were spec errors.
    """

    built: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    timings: dict[str, dict] = field(default_factory=dict)
    spec_errors: int = 0


def default_specs(root: Path = Path(".")) -> list[Path]:
    """The specs ``root/specs/*.yaml``, sorted.

    Parameters
    ----------
    root : Path, optional
        Folder holding ``specs/`` (default: the working directory).

    Returns
    -------
    list of Path
        The spec files.
    """
    return sorted((root / "specs").glob("*.yaml"))


def build(
    specs: list[Path],
    out: Path,
    verify: bool = True,
    force: bool = False,
    log: Callable[[str], None] = print,
    compile_c: bool = False,
    error_log: Callable[[str], None] | None = None,
) -> BuildResult:
    """Build ``specs`` into ``out``, each model atomically and independently of the others.

    Parameters
    ----------
    specs : list of Path
        Spec files, built in order.
    out : Path
        Output folder (created); one build at a time writes into it (a second one waits).
    verify : bool, optional
        Run the Pinocchio gate (NumPy, and C when compiled) before a package goes live.
    force : bool, optional
        Rebuild models that are up to date.
    log : callable, optional
        Receives one line (or one message) per event.
    compile_c : bool, optional
        Compile each model's C kernels into its package folder (on in ``modelgen build`` unless
        ``--no-c``) and gate the C backend too. The .so is never committed; without it the C
        backend compiles on first use.
    error_log : callable or None, optional
        Receives the failures instead of ``log`` (the CLI sends them to stderr).

    Returns
    -------
    BuildResult
        Built, skipped and failed models (a spec's failure never stops the others).

    Raises
    ------
    BuildError
        ``out`` is not a folder or cannot be written.
    """
    out = outdir.prepare_out(Path(out))
    result, names, pending = BuildResult(), {}, []
    with contextlib.ExitStack() as stack:
        try:
            stack.enter_context(outdir.out_lock(out, log))
            outdir.remove_leftovers(out, log)
            outdir.kill_point("locked")
            _write_support(out)
        except OSError as exc:
            raise BuildError(f"{exc.filename or out}: cannot write the output folder ({exc.strerror})") from None
        fingerprint = generator_fingerprint()
        pool = stack.enter_context(ThreadPoolExecutor(max_workers=2))

        def start(spec, shown: str, tag: str) -> _Staged | None:
            """Skip ``spec`` when its package is current and intact, else stage it (compiling in ``pool``)."""
            if spec.name in names:
                raise SpecError(shown, 1, "name", spec.name, f"model name already used by {names[spec.name]}")
            names[spec.name] = shown
            for w in spec.warnings:
                log(f"{tag} warning: {w}")
            urdf_sha = _urdf_sha(spec)
            state = "forced" if force else packages.output_state(out / spec.name, spec.sha256, urdf_sha, fingerprint)
            if state is None:
                log(f"{tag} {spec.name}: up to date")
                if compile_c:
                    ok, note = packages.compile_package(out / spec.name, spec.name)
                    if not note.endswith("present"):
                        log(f"{tag} {spec.name}: {note}")
                result.skipped.append(spec.name)
                return None
            if state.startswith("damaged"):
                log(f"{tag} {spec.name}: {state}, rebuilding")
            staged = _stage(spec, out, fingerprint, urdf_sha, tag)
            # the C compiler runs in the background while the next model is derived
            staged.compiling = pool.submit(_compile, staged.pkg_dir, spec.name) if compile_c else None
            return staged

        try:
            for i, path in enumerate(specs, 1):
                tag, shown, name = f"[{i}/{len(specs)}]", shown_path(Path(path)), None
                try:
                    spec = load_spec(path, shown)
                    name = spec.name
                    staged = start(spec, shown, tag)
                    if staged is not None:
                        pending.append(staged)
                except Exception as exc:
                    _report(exc, tag, shown if name is None else name, error_log or log, result)
                while len(pending) > 2:
                    _finish(pending.pop(0), verify, log, result, error_log or log)
            while pending:
                _finish(pending.pop(0), verify, log, result, error_log or log)
            packages.remove_legacy_support(out)
        finally:  # KeyboardInterrupt: drop what is staged; the live packages are untouched
            for st in pending:
                shutil.rmtree(st.stage, ignore_errors=True)
            pool.shutdown(wait=False, cancel_futures=True)
    return result


def _report(exc: Exception, tag: str, key: str, log, result: BuildResult) -> None:
    """Log and record the failure of one spec: its message, or one line for an unexpected crash."""
    if isinstance(exc, SpecError):
        log(f"{tag} error: {exc}")
        result.spec_errors += 1
        msg = str(exc)
    elif isinstance(exc, ModelgenError):
        log(f"{tag} {key}: FAILED, previous output kept\n{exc}")
        msg = str(exc)
    else:
        msg = _internal_error(exc)
        log(f"{tag} {key}: FAILED, previous output kept; {msg}")
    result.failed[key] = msg


def _internal_error(exc: BaseException) -> str:
    """One line for a crash: ``internal error (please report): Type: message (at file.py:line)``."""
    frames = traceback.extract_tb(exc.__traceback__)
    where = f" (at {Path(frames[-1].filename).name}:{frames[-1].lineno})" if frames else ""
    return f"internal error (please report): {type(exc).__name__}: {' '.join(str(exc).split())}{where}"


def _compile(folder: Path, name: str) -> tuple[bool, str, float]:
    t = time.perf_counter()
    ok, note = packages.compile_package(folder, name)
    return ok, note, time.perf_counter() - t


def _urdf_sha(spec) -> str | None:
    if spec.urdf is None:
        return None
    from modelgen.spec.urdf import resolve_urdf

    return hashlib.sha256(resolve_urdf(spec.urdf, Path(spec.source).resolve()).read_bytes()).hexdigest()


def _write_support(out: Path) -> None:
    """The output folder's ``__init__.py`` (``from <out> import <name>``)."""
    from modelgen.codegen.package import top_init_text

    outdir.atomic_write(out / "__init__.py", top_init_text())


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
    from modelgen.derive import derive
    from modelgen.derive.describe import describe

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
    files = package_files(describe(model), modelgen.__version__, fingerprint, {"urdf_sha256": urdf_sha})
    stage, _ = outdir.new_entry(out, f".stage-{spec.name}-", os.mkdir)
    try:
        (stage / spec.name).mkdir()
        for name, text in files.items():
            (stage / spec.name / name).write_text(text, encoding="utf-8", newline="\n")
            outdir.kill_point("staging")
        outdir.kill_point("staged")
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    return _Staged(spec, model, stage, out, tag, t_derive)


def _finish(st: _Staged, verify: bool, log, result: BuildResult, error_log) -> None:
    """Wait for the compile, run the Pinocchio gate (NumPy and C), swap the package in place."""
    spec, model = st.spec, st.model
    try:
        try:
            c_ok, c_note, t_c = st.compiling.result() if st.compiling else (False, "C not compiled (--no-c)", 0.0)
            t1 = time.perf_counter()
            ops = sum(r.op_count for r in model.routines)
            if verify:
                from modelgen.crosscheck.verify import error_table, failures, verify_package

                pkg = packages.import_staged(st.stage, spec.name)
                errors = verify_package(pkg, spec)
                if c_ok:  # the C backend passes the same gate
                    errors.update({f"c:{k}": v for k, v in verify_package(pkg.c_backend, spec).items()})
                bad = failures(errors)
                if bad:
                    raise VerificationError(
                        f"{spec.name} disagrees with Pinocchio (relative error > 1e-9); "
                        f"use --no-verify to write it anyway\n{error_table(bad)}"
                    )
            t_verify = time.perf_counter() - t1
            outdir.kill_point("verified")
            outdir.swap(st.pkg_dir, st.out / spec.name)
        finally:
            shutil.rmtree(st.stage, ignore_errors=True)  # the staging folder, now holding the old package
    except Exception as exc:
        _report(exc, st.tag, spec.name, error_log, result)
        return
    log(
        f"{st.tag} {spec.name}: {len(model.routines)} kernels, {ops} ops, derived in {st.t_derive:.2f} s"
        + (f", verified in {t_verify:.2f} s" if verify else ", NOT verified (--no-verify)")
        + f"; {c_note}"
        + (f" in {t_c:.2f} s" if c_ok else "")
    )
    result.built.append(spec.name)
    result.timings[spec.name] = {
        "derive_s": st.t_derive,
        "verify_s": t_verify,
        "compile_s": t_c,
        "kernels": len(model.routines),
        "ops": ops,
    }
