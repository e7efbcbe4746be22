"""A built package on disk: is it current, import it, compile it.

Used by the build (``modelgen/build.py``) and by the tools and tests that load a package from
a folder. Packages are self-contained (see "Code writers and generated packages" in
docs/developers.md), so importing one needs no parent package.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.util
import json
import os
import sys
from pathlib import Path

from modelgen.errors import BuildError

# support modules older generators wrote beside the packages (each package now holds its own)
LEGACY_SUPPORT = ("_support.py", "_c_support.py")


def output_state(folder: Path, sha: str, urdf_sha: str | None, fingerprint: str) -> str | None:
    """Whether ``folder`` holds the current package, intact.

    Parameters
    ----------
    folder : Path
        A package folder.
    sha : str
        sha256 of the spec it must have been built from.
    urdf_sha : str or None
        sha256 of the spec's URDF (None without one).
    fingerprint : str
        The generator fingerprint it must carry.

    Returns
    -------
    str or None
        None when current and every file the manifest lists has the listed sha256, else
        "missing", "stale" or "damaged: <file>".
    """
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


def remove_legacy_support(out: Path) -> None:
    """Remove the shared support modules older generators wrote beside the packages.

    They go once no package in ``out`` imports them (a package kept after a failed rebuild
    still may); only files that say DO NOT EDIT are removed.

    Parameters
    ----------
    out : Path
        An output folder.
    """
    for pkg in out.iterdir():
        with contextlib.suppress(OSError):
            if pkg.is_dir() and b"from .._support import" in (pkg / "__init__.py").read_bytes():
                return
    for name in LEGACY_SUPPORT:
        with contextlib.suppress(OSError):
            if b"DO NOT EDIT" in (out / name).read_bytes()[:400]:
                (out / name).unlink()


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

    The Python extension for single-state calls (``_mgcall.<key>.so``, see
    :mod:`modelgen.codegen.c_runtime`) is compiled beside it where the Python and NumPy headers
    are found (and ``$MODELGEN_NO_EXTENSION`` is not set); without it the C backend calls
    through ctypes.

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
            message = f"C library {target.name} present"
        else:
            cmd = c_runtime.compile_library(folder, cname, target)
            os.chmod(target, 0o777 & ~_umask())  # compile_library's temporary file made it 0600; cc would give 0755
            message = f"C compiled ({cmd[0]} {' '.join(c_runtime.CFLAGS)})"
    except c_runtime.CompilerNotFound as exc:
        return False, f"C kernels written, not compiled: {exc}"
    except RuntimeError as exc:
        raise BuildError(str(exc)) from None
    except OSError as exc:
        return False, f"C kernels not compiled: {exc.filename or folder}: {exc.strerror}"
    return True, message + _compile_extension(folder)


def _compile_extension(folder: Path) -> str:
    """Compile the single-state Python extension into ``folder``; a note for the build log ("" when done)."""
    from modelgen.codegen import c_runtime

    if c_runtime.extension_disabled():
        return f"; no Python extension (${c_runtime.NO_EXTENSION_ENV} set)"
    target = folder / c_runtime.extension_name()
    if target.is_file():
        return ""
    try:
        c_runtime.compile_extension(target)
    except (c_runtime.CompilerNotFound, RuntimeError, OSError) as exc:
        return f"; Python extension not compiled (single-state calls through ctypes): {str(exc).splitlines()[0]}"
    os.chmod(target, 0o777 & ~_umask())
    return ""


def _umask() -> int:
    """The process umask, read without setting it (os.umask would change it for every thread)."""
    try:
        with open("/proc/self/status") as fh:
            return int(next(line for line in fh if line.startswith("Umask:")).split()[1], 8)
    except (OSError, StopIteration, ValueError):
        umask = os.umask(0o077)
        os.umask(umask)
        return umask
