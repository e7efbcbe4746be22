"""DO NOT EDIT: copied by modelgen build from modelgen/codegen/c_runtime.py.

Locate, compile and call the C kernels of a generated package (standard library + NumPy only).

This module's own source is written into every generated package as ``_c_support.py`` by
``modelgen build`` (so a package copied anywhere can load or compile its own kernels); the
build also uses it to compile each model, so the compile logic exists once.

A model's shared library is named ``_<name>.<key>.so`` where ``key`` hashes the C sources, the
Python-glue source below and the compiler flags. It is looked up in the package folder (where
``modelgen build`` puts it; ``*.so`` is never committed) and in the per-user cache
(``$MODELGEN_CACHE``, else ``$XDG_CACHE_HOME/modelgen``, else ``~/.cache/modelgen``); when
neither has it, the package's own ``<name>.c`` is compiled into the cache on first use with
``$CC`` (else ``cc``, ``gcc``, ``clang``). A stale library can never load: its key differs.

Calls from Python go through ctypes. The fast path passes the NumPy arrays themselves
(``py_object``) to a small trampoline that reads each array's data pointer from the object
header, so the per-call cost is one ctypes call; the layout is checked once at load time
against ``ndarray.ctypes.data`` and, if it differs (another Python implementation), every call
falls back to passing plain addresses. Single-state calls keep the GIL (``PyDLL``: sub-µs
kernels, cheaper than releasing it); batch calls release it (``CDLL``).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shlex
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

CFLAGS = ("-std=c99", "-O2", "-fPIC", "-shared")
LIBS = ("-lm",)
MAX_ARGS = 8  # trampolines exist for kernels with up to MAX_ARGS pointer arguments (inputs + outputs)

# Python glue compiled into every model's library (never part of the plain C API in <name>.h).
# mg_call<k>(fn, a1, ..., ak): a1..ak are NumPy arrays (PyObject *); the data pointer of an
# ndarray is the first field after the object header (NumPy's PyArrayObject_fields).
_SHIM_HEAD = """/* DO NOT EDIT: Python (ctypes) glue written by modelgen; not part of the C API. */
#include <stddef.h>
#define MG_DATA(obj) (*(double *const *)((const char *)(obj) + MG_HEADER))
size_t mg_probe(const void *obj) { return (size_t)MG_DATA(obj); }
"""


def shim_source(header_bytes: int) -> str:
    """C source of the Python glue: ``mg_probe`` and the trampolines ``mg_call2`` … ``mg_call<MAX_ARGS>``.

    Parameters
    ----------
    header_bytes : int
        Offset of an ndarray's data pointer from the object's start (``sizeof(PyObject)``).

    Returns
    -------
    str
        The glue's C99 text.
    """
    lines = [_SHIM_HEAD.replace("MG_HEADER", str(header_bytes))]
    for k in range(2, MAX_ARGS + 1):
        params = ", ".join(["const double *"] * (k - 1) + ["double *"])
        objs = ", ".join(f"const void *a{i}" for i in range(k))
        call = ", ".join(f"MG_DATA(a{i})" for i in range(k))
        lines.append(f"void mg_call{k}(void (*fn)({params}), {objs}) {{ fn({call}); }}")
    return "\n".join(lines) + "\n"


HEADER_BYTES = object.__basicsize__  # sizeof(PyObject) on this interpreter (16 on 64-bit CPython)


class CompilerNotFound(RuntimeError):
    """No C compiler is found, or the compiler cannot be run."""

    pass


def cache_dir() -> Path:
    """The per-user library cache: ``$MODELGEN_CACHE``, else ``$XDG_CACHE_HOME/modelgen``, else ``~/.cache/modelgen``.

    Returns
    -------
    Path
        The cache folder (not created).
    """
    if os.environ.get("MODELGEN_CACHE"):
        return Path(os.environ["MODELGEN_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "modelgen"


def find_compiler() -> list[str] | None:
    """The C compiler command: ``$CC`` (split like a shell word list), else cc, gcc or clang.

    Returns
    -------
    list of str or None
        The command words, or None when no compiler is found.
    """
    if os.environ.get("CC"):
        cmd = shlex.split(os.environ["CC"])
        return cmd if cmd and shutil.which(cmd[0]) else None
    for name in ("cc", "gcc", "clang"):
        if shutil.which(name):
            return [name]
    return None


def library_key(folder: Path, name: str) -> str:
    """Key of a model's library: a hash of ``<name>.h``, ``<name>.c``, the glue source and the flags.

    Parameters
    ----------
    folder : Path
        Folder holding ``<name>.h`` and ``<name>.c``.
    name : str
        The model's C identifier.

    Returns
    -------
    str
        16 hexadecimal digits.
    """
    h = hashlib.sha256()
    for part in (
        (folder / f"{name}.h").read_bytes(),
        (folder / f"{name}.c").read_bytes(),
        shim_source(HEADER_BYTES).encode(),
        " ".join(CFLAGS + LIBS).encode(),
    ):
        h.update(hashlib.sha256(part).digest())
    return h.hexdigest()[:16]


def library_name(folder: Path, name: str) -> str:
    """File name ``_<name>.<key>.so`` of a model's library (see :func:`library_key`).

    Parameters
    ----------
    folder : Path
        Folder holding ``<name>.h`` and ``<name>.c``.
    name : str
        The model's C identifier.

    Returns
    -------
    str
        The library's file name.
    """
    return f"_{name}.{library_key(folder, name)}.so"


def compile_library(
    folder: Path, name: str, target: Path, compiler: list[str] | None = None, flags: tuple[str, ...] = CFLAGS
) -> list[str]:
    """Compile ``folder/<name>.c`` and the glue into the shared library ``target`` (atomically).

    Parameters
    ----------
    folder : Path
        Folder holding ``<name>.c``.
    name : str
        The model's C identifier.
    target : Path
        Path of the library to write (its folder is created).
    compiler : list of str or None, optional
        Compiler command; None: :func:`find_compiler`.
    flags : tuple of str, optional
        Compiler flags.

    Returns
    -------
    list of str
        The command run.

    Raises
    ------
    CompilerNotFound
        No compiler is found or it cannot be run.
    RuntimeError
        Compilation fails (the message has the compiler's output).
    """
    compiler = compiler or find_compiler()
    if compiler is None:
        raise CompilerNotFound(
            f"{name}: no C compiler found (set $CC, or install cc, gcc or clang); "
            f"the NumPy functions of the package work without one"
        )
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f"modelgen-{name}-") as tmp:
        shim = Path(tmp) / "_mg_shim.c"
        shim.write_text(shim_source(HEADER_BYTES))
        out = Path(tmp) / target.name
        cmd = [*compiler, *flags, "-o", str(out), str(Path(folder) / f"{name}.c"), str(shim), *LIBS]
        try:
            res = subprocess.run(cmd, capture_output=True, text=True)
        except OSError as exc:
            raise CompilerNotFound(f"{name}: cannot run C compiler {compiler[0]!r}: {exc}") from None
        if res.returncode != 0:
            raise RuntimeError(f"{name}: compiling the C kernels failed ({' '.join(cmd)}):\n{res.stdout}{res.stderr}")
        fd, staged = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.")
        os.close(fd)
        shutil.copyfile(out, staged)
        os.replace(staged, target)
    return cmd


def locate_library(folder: Path, name: str, compile_missing: bool = True) -> Path:
    """Path of the model's library: package folder, then cache, else compiled into the cache.

    Parameters
    ----------
    folder : Path
        The package folder (holding ``<name>.h`` and ``<name>.c``).
    name : str
        The model's C identifier.
    compile_missing : bool, optional
        Compile a missing library into the cache; False: raise instead.

    Returns
    -------
    Path
        The library's path.

    Raises
    ------
    FileNotFoundError
        The library is missing and ``compile_missing`` is False.
    CompilerNotFound
        The library is missing and no compiler is found.
    """
    folder = Path(folder)
    lib = library_name(folder, name)
    for candidate in (folder / lib, cache_dir() / lib):
        if candidate.is_file():
            return candidate
    if not compile_missing:
        raise FileNotFoundError(f"{name}: no compiled C library {lib} in {folder} or {cache_dir()}")
    target = cache_dir() / lib
    compile_library(folder, name, target)
    return target


class Library:
    """The loaded kernels of one model: ``call(kernel, *arrays)`` and ``batch(kernel, n, ...)``.

    Parameters
    ----------
    folder : Path
        The package folder (holding ``<name>.h`` and ``<name>.c``).
    name : str
        The model's C identifier.
    path : Path or None, optional
        The library to load; None: :func:`locate_library`.
    """

    def __init__(self, folder: Path, name: str, path: Path | None = None):
        self.name = name
        self.path = Path(path) if path is not None else locate_library(folder, name)
        self.dll = ctypes.CDLL(str(self.path))  # batch calls release the GIL
        self._held = ctypes.PyDLL(str(self.path))  # single-state calls keep it (sub-µs kernels)
        probe = self._held.mg_probe
        probe.argtypes, probe.restype = [ctypes.py_object], ctypes.c_size_t
        a = np.zeros(3)
        self.fast = probe(a) == a.ctypes.data
        self._tramp = {}
        for k in range(2, MAX_ARGS + 1):
            t = getattr(self._held, f"mg_call{k}")
            t.argtypes, t.restype = [ctypes.c_void_p] + [ctypes.py_object] * k, None
            self._tramp[k] = t

    def single(self, kernel: str, nargs: int):
        """``f(*arrays)`` calling ``<name>_<kernel>`` on contiguous float64 arrays (inputs, then output).

        Parameters
        ----------
        kernel : str
            The routine's name.
        nargs : int
            Number of pointer arguments (inputs + outputs), at most ``MAX_ARGS``.

        Returns
        -------
        callable
            ``f(*arrays)``, writing into the last array.
        """
        fn = getattr(self.dll, f"{self.name}_{kernel}")
        if self.fast:
            tramp, address = self._tramp[nargs], ctypes.cast(fn, ctypes.c_void_p).value

            def call(*arrays):
                tramp(address, *arrays)
        else:
            fn.argtypes, fn.restype = [ctypes.c_void_p] * nargs, None

            def call(*arrays):
                fn(*[a.ctypes.data for a in arrays])

        return call

    def batch(self, kernel: str, n_inputs: int, n_outputs: int = 1):
        """``f(n, [(array, step), ...], outs)`` calling ``<name>_<kernel>_batch``.

        Parameters
        ----------
        kernel : str
            The routine's name.
        n_inputs : int
            Number of inputs.
        n_outputs : int
            Number of outputs.

        Returns
        -------
        callable
            ``f(n, [(array, step), ...], outs)``; a step of 0 shares the input across the ``n``
            states; ``outs`` is the list of output arrays.
        """
        fn = getattr(self.dll, f"{self.name}_{kernel}_batch")
        fn.argtypes = [ctypes.c_size_t] + [ctypes.c_void_p, ctypes.c_size_t] * n_inputs + [ctypes.c_void_p] * n_outputs
        fn.restype = None

        def call(n, inputs, outs):
            args = []
            for a, step in inputs:
                args += [a.ctypes.data, step]
            fn(n, *args, *[o.ctypes.data for o in outs])

        return call


_F8 = np.dtype(np.float64)


def evaluate(single, batch, shapes, args, check):
    """General path of a C-backed function: ``args`` = ((value, size, name), ...).

    ``check(value, size, name)`` is the package's NumPy argument check (``_support.real_array``),
    so both backends accept and reject the same inputs; the checked arrays are made contiguous
    float64 and their leading dimensions broadcast; one state calls ``single``, more call
    ``batch`` (an input without leading dimensions is shared with step 0).

    Parameters
    ----------
    single : callable
        The single-state kernel call (see :meth:`Library.single`).
    batch : callable
        The batched kernel call (see :meth:`Library.batch`).
    shapes : tuple of tuple of int
        Shape of one state's result, per output.
    args : sequence of tuple
        ``(value, size, name)`` of every input.
    check : callable
        ``check(value, size, name)`` returning the checked array or raising.

    Returns
    -------
    numpy.ndarray or tuple of numpy.ndarray
        The result (a tuple for several outputs), each of shape ``shape`` or ``lead + shape`` for
        leading dimensions ``lead``.
    """
    arrays, single_state = [], True
    for v, n, name in args:
        a = np.ascontiguousarray(check(v, n, name), dtype=_F8)
        arrays.append(a)
        single_state = single_state and a.ndim == 1
    lead = () if single_state else np.broadcast_shapes(*[a.shape[:-1] for a in arrays])
    outs = [np.empty(lead + tuple(shape)) for shape in shapes]
    result = outs[0] if len(outs) == 1 else tuple(outs)
    if not lead:
        single(*arrays, *outs)
        return result
    count = int(np.prod(lead))
    inputs = []
    for a in arrays:
        if a.ndim == 1:
            inputs.append((a, 0))
        else:
            if a.shape[:-1] != lead:
                a = np.ascontiguousarray(np.broadcast_to(a, lead + a.shape[-1:]))
            inputs.append((a, a.shape[-1]))
    batch(count, inputs, outs)
    return result


def package_library(module_file: str, name: str) -> Library:
    """The Library of the generated package whose ``c_backend.py`` is ``module_file``.

    Parameters
    ----------
    module_file : str
        Path of the package's ``c_backend.py`` (its ``__file__``).
    name : str
        The model's C identifier.

    Returns
    -------
    Library
        The loaded kernels.
    """
    return Library(Path(module_file).parent, name)
