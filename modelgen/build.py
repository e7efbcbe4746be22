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
import importlib
import importlib.util
import json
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
from modelgen import outdir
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
# support modules older generators wrote beside the packages (each package now holds its own)
LEGACY_SUPPORT = ("_support.py", "_c_support.py")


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
            state = "forced" if force else _output_state(out / spec.name, spec.sha256, urdf_sha, fingerprint)
            if state is None:
                log(f"{tag} {spec.name}: up to date")
                if compile_c:
                    ok, note = compile_package(out / spec.name, spec.name)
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
            _remove_legacy_support(out)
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
    ok, note = compile_package(folder, name)
    return ok, note, time.perf_counter() - t


def _urdf_sha(spec) -> str | None:
    if spec.urdf is None:
        return None
    from modelgen.spec.urdf import resolve_urdf

    return hashlib.sha256(resolve_urdf(spec.urdf, Path(spec.source).resolve()).read_bytes()).hexdigest()


def _output_state(folder: Path, sha: str, urdf_sha: str | None, fingerprint: str) -> str | None:
    """None when ``folder`` holds the current package intact, else "missing", "stale" or "damaged: <file>"."""
    if not folder.is_dir():
        return "missing"
    try:
        man = json.loads((folder / "manifest.json").read_bytes())
    except (OSError, ValueError):
        return "damaged: manifest.json"
    generator = man.get("generator") if isinstance(man, dict) else None
    files = man.get("files") if isinstance(man, dict) else None
    if not (
        isinstance(generator, dict)
        and isinstance(files, dict)
        and man.get("spec_sha256") == sha
        and man.get("urdf_sha256") == urdf_sha
        and generator.get("fingerprint") == fingerprint
    ):
        return "stale"  # manifests written before the "files" list count as stale
    for name, digest in sorted(files.items()):
        try:
            intact = Path(name).name == name and hashlib.sha256((folder / name).read_bytes()).hexdigest() == digest
        except OSError:
            intact = False
        if not intact:
            return f"damaged: {name}"
    return None


def _write_support(out: Path) -> None:
    """The output folder's ``__init__.py`` (``from <out> import <name>``)."""
    from modelgen.codegen.package import top_init_text

    outdir.atomic_write(out / "__init__.py", top_init_text())


def _remove_legacy_support(out: Path) -> None:
    """Remove the shared support modules older generators wrote beside the packages, once no
    package in ``out`` imports them (a package kept after a failed rebuild still may)."""
    for pkg in out.iterdir():
        with contextlib.suppress(OSError):
            if pkg.is_dir() and b"from .._support import" in (pkg / "__init__.py").read_bytes():
                return
    for name in LEGACY_SUPPORT:
        with contextlib.suppress(OSError):
            if b"DO NOT EDIT" in (out / name).read_bytes()[:400]:
                (out / name).unlink()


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

                pkg = import_staged(st.stage, spec.name)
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


def import_staged(folder: Path, name: str):
    """Import the self-contained package ``folder/<name>`` (a staging or any output folder).

    Parameters
    ----------
    folder : Path
        The folder holding the package folder ``<name>``.
    name : str
        Model name.

    Returns
    -------
    module
        The package, imported under a name unique to its path (``<name>_<hash>``), so several
        copies of one model can be loaded side by side; its relative imports need no parent.
    """
    pkg_dir = (Path(folder) / name).resolve()
    top = f"{name}_{hashlib.sha256(str(pkg_dir).encode()).hexdigest()[:12]}"
    for key in [k for k in sys.modules if k == top or k.startswith(top + ".")]:
        del sys.modules[key]  # a rebuilt package in the same folder is imported afresh
    spec = importlib.util.spec_from_file_location(
        top, pkg_dir / "__init__.py", submodule_search_locations=[str(pkg_dir)]
    )
    module = importlib.util.module_from_spec(spec)
    sys.modules[top] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[top]
        raise
    return module


def compile_package(folder, name: str) -> tuple[bool, str]:
    """Compile the package in ``folder`` into ``folder/_<name>.<key>.so`` unless it is there.

    Parameters
    ----------
    folder : Path
        Package folder holding ``<name>.h`` and ``<name>.c``.
    name : str
        Model name.

    Returns
    -------
    tuple of (bool, str)
        (compiled or present, message for the build log). A missing compiler or missing or
        unreadable C files are not errors: the NumPy package works and the C backend compiles
        on first use where it can.

    Raises
    ------
    BuildError
        The compiler rejected the kernels (its output in the message).
    """
    from modelgen.codegen import c_runtime
    from modelgen.codegen.c_printer import c_identifier

    folder = Path(folder)
    cname = c_identifier(name)
    try:
        target = folder / c_runtime.library_name(folder, cname)
        if target.is_file():
            return True, f"C library {target.name} present"
        cmd = c_runtime.compile_library(folder, cname, target)
    except c_runtime.CompilerNotFound as exc:
        return False, f"C kernels written, not compiled: {exc}"
    except RuntimeError as exc:
        raise BuildError(str(exc)) from None
    except OSError as exc:
        return False, f"C kernels not compiled: {exc.filename or folder}: {exc.strerror}"
    os.chmod(target, 0o777 & ~_umask())  # compile_library's temporary file made it 0600; cc would give 0755
    return True, f"C compiled ({cmd[0]} {' '.join(c_runtime.CFLAGS)})"


def _umask() -> int:
    """The process umask, read without setting it (os.umask would change it for every thread)."""
    try:
        with open("/proc/self/status") as fh:
            return int(next(line for line in fh if line.startswith("Umask:")).split()[1], 8)
    except (OSError, StopIteration, ValueError):
        umask = os.umask(0o077)
        os.umask(umask)
        return umask
