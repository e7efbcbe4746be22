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

Single-state calls go through a small CPython extension, ``_mgcall.<key>.so`` (its C source
:func:`extension_source`, the same for every model): ``kernel(...)`` wraps the address of one
kernel of the loaded library in a callable that checks its arguments are exact float64
C-contiguous 1-d ndarrays of the kernel's sizes, creates the output array(s), calls the kernel
and returns the result, or returns None for anything else (the caller then takes the general
path, :func:`evaluate`). Its key also hashes the Python ABI tag (``EXT_SUFFIX``) and NumPy's
version, so an extension built for another interpreter or NumPy never loads; it is looked up
and compiled like the library (it needs the Python and NumPy headers). Where it cannot be
compiled or loaded, or ``$MODELGEN_NO_EXTENSION`` is set (not ``0``), single-state calls go
through ctypes instead: the NumPy arrays themselves (``py_object``) are passed to a trampoline
that reads each array's data pointer from the object header, the layout checked once at load
time against ``ndarray.ctypes.data`` (if it differs, plain addresses are passed). Single-state
calls keep the GIL (sub-µs kernels, cheaper than releasing it); batch calls release it (``CDLL``).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shlex
import shutil
import subprocess
import sys
import sysconfig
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

EXTENSION = "_mgcall"  # module name of the CPython extension (PyInit__mgcall)
NO_EXTENSION_ENV = "MODELGEN_NO_EXTENSION"  # set (not "0"): single-state calls go through ctypes
MAX_DIMS = 4  # the extension creates outputs of up to MAX_DIMS dimensions

# The CPython extension: one callable type for every kernel of every model (MG_CASES: one call
# per number of pointer arguments, written by extension_source).
_EXT_HEAD = """/* DO NOT EDIT: CPython extension written by modelgen (see _c_support.py); not part of the C API. */
#define PY_SSIZE_T_CLEAN
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <Python.h>
#include <stddef.h>
#include <numpy/arrayobject.h>

#define MG_MAX MG_MAX_ARGS
#define MG_DIMS MG_MAX_DIMS
typedef double *D;
typedef void (*mg_fn)(void);

typedef struct {
    PyObject_HEAD
    vectorcallfunc vectorcall;
    mg_fn fn;
    PyObject *owner; /* keeps the kernels' library loaded */
    int n_in, n_out, scalar;
    npy_intp size[MG_MAX];
    int nd[MG_MAX];
    npy_intp dims[MG_MAX][MG_DIMS];
} Kernel;

static PyArray_Descr *f8; /* np.dtype(np.float64) */

static void mg_invoke(mg_fn fn, int k, D *a)
{
    switch (k) {
MG_CASES
    }
}

/* f(*arrays): the result, or None when an argument is not an exact float64 aligned C-contiguous
   1-d ndarray of the kernel's size (or keywords are given, or their number differs) */
static PyObject *kernel_call(PyObject *obj, PyObject *const *args, size_t nargsf, PyObject *kwnames)
{
    Kernel *self = (Kernel *)obj;
    Py_ssize_t nargs = PyVectorcall_NARGS(nargsf), i;
    D ptr[MG_MAX];
    PyObject *outs[MG_MAX], *tuple;
    double value;
    if (kwnames != NULL || nargs != self->n_in) {
        Py_RETURN_NONE;
    }
    for (i = 0; i < nargs; ++i) {
        PyArrayObject *a = (PyArrayObject *)args[i];
        if (Py_TYPE(args[i]) != &PyArray_Type || PyArray_NDIM(a) != 1 || PyArray_DIM(a, 0) != self->size[i]
            || PyArray_DESCR(a) != f8 || !PyArray_CHKFLAGS(a, NPY_ARRAY_C_CONTIGUOUS | NPY_ARRAY_ALIGNED)) {
            Py_RETURN_NONE;
        }
        ptr[i] = (D)PyArray_DATA(a);
    }
    if (self->scalar) { /* one (1,) output, returned as a NumPy float64 */
        ptr[nargs] = &value;
        mg_invoke(self->fn, self->n_in + 1, ptr);
        return PyArray_Scalar(&value, f8, NULL);
    }
    for (i = 0; i < self->n_out; ++i) {
        Py_INCREF(f8); /* stolen by PyArray_NewFromDescr */
        outs[i] = PyArray_NewFromDescr(&PyArray_Type, f8, self->nd[i], self->dims[i], NULL, NULL, 0, NULL);
        if (outs[i] == NULL) {
            while (i--) {
                Py_DECREF(outs[i]);
            }
            return NULL;
        }
        ptr[nargs + i] = (D)PyArray_DATA((PyArrayObject *)outs[i]);
    }
    mg_invoke(self->fn, self->n_in + self->n_out, ptr);
    if (self->n_out == 1) {
        return outs[0];
    }
    tuple = PyTuple_New(self->n_out);
    for (i = 0; i < self->n_out; ++i) {
        if (tuple == NULL) {
            Py_DECREF(outs[i]);
        } else {
            PyTuple_SET_ITEM(tuple, i, outs[i]);
        }
    }
    return tuple;
}

static void kernel_dealloc(PyObject *obj)
{
    Py_XDECREF(((Kernel *)obj)->owner);
    PyObject_Free(obj);
}

static PyTypeObject KernelType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "_mgcall.Kernel",
    .tp_basicsize = sizeof(Kernel),
    .tp_dealloc = kernel_dealloc,
    .tp_vectorcall_offset = offsetof(Kernel, vectorcall),
    .tp_call = PyVectorcall_Call,
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_HAVE_VECTORCALL,
    .tp_doc = "A compiled kernel: f(*arrays) is its result, or None for arguments it does not take.",
};

static int mg_bad(const char *what)
{
    PyErr_SetString(PyExc_ValueError, what);
    return -1;
}

static int mg_sizes(PyObject *tuple, npy_intp *out, Py_ssize_t max)
{
    Py_ssize_t i, n = PyTuple_GET_SIZE(tuple);
    if (n > max) {
        return mg_bad("kernel: too many entries");
    }
    for (i = 0; i < n; ++i) {
        out[i] = PyLong_AsSsize_t(PyTuple_GET_ITEM(tuple, i));
        if (out[i] < 0) {
            return PyErr_Occurred() ? -1 : mg_bad("kernel: negative size");
        }
    }
    return (int)n;
}

/* kernel(owner, address, sizes, shapes, scalar) */
static PyObject *make_kernel(PyObject *module, PyObject *args)
{
    PyObject *owner, *sizes, *shapes;
    unsigned long long address;
    int scalar, i;
    Kernel *k;
    (void)module;
    if (!PyArg_ParseTuple(args, "OKO!O!p", &owner, &address, &PyTuple_Type, &sizes, &PyTuple_Type, &shapes, &scalar)) {
        return NULL;
    }
    if (address == 0 || PyTuple_GET_SIZE(shapes) < 1 || PyTuple_GET_SIZE(sizes) + PyTuple_GET_SIZE(shapes) > MG_MAX
        || (scalar && PyTuple_GET_SIZE(shapes) != 1)) {
        PyErr_SetString(PyExc_ValueError, "kernel: unsupported address, number of arguments or outputs");
        return NULL;
    }
    k = PyObject_New(Kernel, &KernelType);
    if (k == NULL) {
        return NULL;
    }
    k->vectorcall = kernel_call;
    k->fn = (mg_fn)(size_t)address;
    Py_INCREF(owner);
    k->owner = owner;
    k->scalar = scalar;
    k->n_out = (int)PyTuple_GET_SIZE(shapes);
    k->n_in = mg_sizes(sizes, k->size, MG_MAX);
    for (i = 0; k->n_in >= 0 && i < k->n_out; ++i) {
        PyObject *shape = PyTuple_GET_ITEM(shapes, i);
        k->nd[i] = PyTuple_Check(shape) ? mg_sizes(shape, k->dims[i], MG_DIMS) : mg_bad("kernel: shape not a tuple");
        if (k->nd[i] < 0) {
            k->n_in = -1;
        }
    }
    if (k->n_in < 0) {
        Py_DECREF(k);
        return NULL;
    }
    return (PyObject *)k;
}

static PyMethodDef mg_methods[] = {
    {"kernel", make_kernel, METH_VARARGS, "kernel(owner, address, sizes, shapes, scalar): a Kernel."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef mg_module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "_mgcall",
    .m_doc = "Single-state calls of modelgen's compiled kernels.",
    .m_size = -1,
    .m_methods = mg_methods,
};

PyMODINIT_FUNC PyInit__mgcall(void)
{
    import_array();
    if (PyType_Ready(&KernelType) < 0) {
        return NULL;
    }
    f8 = PyArray_DescrFromType(NPY_DOUBLE);
    return PyModule_Create(&mg_module);
}
"""


def extension_source() -> str:
    """C source of the CPython extension ``_mgcall`` (the same for every model).

    Returns
    -------
    str
        The extension's C text.
    """
    cases = []
    for k in range(1, MAX_ARGS + 1):
        params = ", ".join(["D"] * k)
        call = ", ".join(f"a[{i}]" for i in range(k))
        cases.append(f"    case {k}: ((void (*)({params}))fn)({call}); break;")
    return (
        _EXT_HEAD.replace("MG_MAX_ARGS", str(MAX_ARGS))
        .replace("MG_MAX_DIMS", str(MAX_DIMS))
        .replace("MG_CASES", "\n".join(cases))
    )


def _ext_flags() -> tuple[str, ...]:
    """Compiler flags of the extension (without include folders): CFLAGS in C11 (+ macOS linking)."""
    flags = tuple("-std=c11" if f == "-std=c99" else f for f in CFLAGS)
    return flags + (("-undefined", "dynamic_lookup") if sys.platform == "darwin" else ())


def _ext_includes() -> list[str] | None:
    """Folders of the Python and NumPy headers, or None when either is missing."""
    py_inc = sysconfig.get_paths().get("include") or ""
    np_inc = np.get_include()
    if not (
        os.path.isfile(os.path.join(py_inc, "Python.h"))
        and os.path.isfile(os.path.join(np_inc, "numpy", "arrayobject.h"))
    ):
        return None
    return [py_inc, np_inc]


def extension_key() -> str:
    """Key of the extension: a hash of its source, its flags, the Python ABI tag and NumPy's version.

    Returns
    -------
    str
        16 hexadecimal digits.
    """
    h = hashlib.sha256()
    for part in (
        extension_source(),
        " ".join(_ext_flags() + LIBS),
        sysconfig.get_config_var("EXT_SUFFIX") or sys.implementation.cache_tag or "",
        f"numpy {np.__version__}",
    ):
        h.update(hashlib.sha256(part.encode()).digest())
    return h.hexdigest()[:16]


def extension_name() -> str:
    """File name ``_mgcall.<key>.so`` of the extension (see :func:`extension_key`).

    Returns
    -------
    str
        The extension's file name.
    """
    return f"{EXTENSION}.{extension_key()}.so"


def extension_disabled() -> bool:
    """Whether ``$MODELGEN_NO_EXTENSION`` is set (and not ``0``): single-state calls use ctypes.

    Returns
    -------
    bool
        True when the extension must not be used.
    """
    return os.environ.get(NO_EXTENSION_ENV, "0") not in ("", "0")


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
    sources = {"_mg_shim.c": shim_source(HEADER_BYTES)}
    return _compile(name, [str(Path(folder) / f"{name}.c")], sources, target, compiler, flags)


def compile_extension(target: Path, compiler: list[str] | None = None) -> list[str]:
    """Compile the CPython extension (:func:`extension_source`) into ``target`` (atomically).

    Parameters
    ----------
    target : Path
        Path of the extension to write (its folder is created).
    compiler : list of str or None, optional
        Compiler command; None: :func:`find_compiler`.

    Returns
    -------
    list of str
        The command run.

    Raises
    ------
    CompilerNotFound
        No compiler is found or it cannot be run.
    RuntimeError
        The Python or NumPy headers are missing, or compilation fails.
    """
    includes = _ext_includes()
    if includes is None:
        raise RuntimeError(f"{EXTENSION}: the Python or NumPy C headers are missing")
    flags = _ext_flags() + tuple(f"-I{d}" for d in includes)
    return _compile(EXTENSION, [], {f"{EXTENSION}.c": extension_source()}, target, compiler, flags)


def _compile(name: str, files: list[str], sources: dict, target: Path, compiler, flags) -> list[str]:
    """Compile ``files`` and the texts ``sources`` (file name → C text) into ``target``: the one compile logic."""
    compiler = compiler or find_compiler()
    if compiler is None:
        raise CompilerNotFound(
            f"{name}: no C compiler found (set $CC, or install cc, gcc or clang); "
            f"the NumPy functions of the package work without one"
        )
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f"modelgen-{name}-") as tmp:
        paths = []
        for file_name, text in sources.items():
            (Path(tmp) / file_name).write_text(text)
            paths.append(str(Path(tmp) / file_name))
        out = Path(tmp) / target.name
        cmd = [*compiler, *flags, "-o", str(out), *files, *paths, *LIBS]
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


_EXTENSIONS: dict = {}  # path → the loaded extension module (each file is loaded once)


def locate_extension(folder: Path, compile_missing: bool = True) -> Path | None:
    """Path of the extension: package folder, then cache, else compiled into the cache where possible.

    Parameters
    ----------
    folder : Path
        The package folder.
    compile_missing : bool, optional
        Compile a missing extension into the cache (when a compiler and the headers are found).

    Returns
    -------
    Path or None
        The extension's path; None when it is disabled (``$MODELGEN_NO_EXTENSION``), missing and
        not compiled, or its compilation failed.
    """
    if extension_disabled():
        return None
    ext = extension_name()
    for candidate in (Path(folder) / ext, cache_dir() / ext):
        if candidate.is_file():
            return candidate
    if not compile_missing or _ext_includes() is None:
        return None
    try:
        compile_extension(cache_dir() / ext)
    except (CompilerNotFound, RuntimeError, OSError):
        return None
    return cache_dir() / ext


def load_extension(folder: Path):
    """The extension module for a package in ``folder`` (see :func:`locate_extension`), or None.

    Parameters
    ----------
    folder : Path
        The package folder.

    Returns
    -------
    module or None
        The loaded extension; None where it is disabled, cannot be compiled or does not load
        (another interpreter, another NumPy): single-state calls then go through ctypes.
    """
    path = locate_extension(folder)
    if path is None:
        return None
    if str(path) not in _EXTENSIONS:
        import importlib.machinery
        import importlib.util

        try:
            loader = importlib.machinery.ExtensionFileLoader(EXTENSION, str(path))
            spec = importlib.util.spec_from_file_location(EXTENSION, str(path), loader=loader)
            module = importlib.util.module_from_spec(spec)
            loader.exec_module(module)
        except (ImportError, OSError):
            module = None
        _EXTENSIONS[str(path)] = module
    return _EXTENSIONS[str(path)]


class Library:
    """The loaded kernels of one model: ``kernel(...)``, ``single(...)`` and ``batch(...)``.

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
        self.extension = load_extension(folder)  # None: single-state calls go through ctypes
        probe = self._held.mg_probe
        probe.argtypes, probe.restype = [ctypes.py_object], ctypes.c_size_t
        a = np.zeros(3)
        self.fast = probe(a) == a.ctypes.data
        self._tramp = {}
        for k in range(2, MAX_ARGS + 1):
            t = getattr(self._held, f"mg_call{k}")
            t.argtypes, t.restype = [ctypes.c_void_p] + [ctypes.py_object] * k, None
            self._tramp[k] = t

    def kernel(self, kernel: str, sizes: tuple, shapes: tuple, scalar: bool = False):
        """``(fast, single, batch)`` of ``<name>_<kernel>``: the three calls a public function makes.

        Parameters
        ----------
        kernel : str
            The routine's name.
        sizes : tuple of int
            Size of each input (the parameter vector last).
        shapes : tuple of tuple of int
            Shape of each output.
        scalar : bool, optional
            The single output, of shape (1,), is returned as a NumPy float.

        Returns
        -------
        tuple
            ``fast(*inputs)``: the result (a tuple for several outputs), or None unless every
            input is an exact float64 C-contiguous ndarray of its size; ``single`` and ``batch``
            as :meth:`single` and :meth:`batch` (for :func:`evaluate`).
        """
        nargs = len(sizes) + len(shapes)
        single, batch = self.single(kernel, nargs), self.batch(kernel, len(sizes), len(shapes))
        address = ctypes.cast(getattr(self.dll, f"{self.name}_{kernel}"), ctypes.c_void_p).value
        if self.extension is not None:
            fast = self.extension.kernel(self, address, tuple(sizes), tuple(map(tuple, shapes)), scalar)
        elif self.fast:
            fast = _ctypes_fast(self._tramp[nargs], address, sizes, shapes, scalar)
        else:
            fast = _ctypes_fast(single, None, sizes, shapes, scalar)
        return fast, single, batch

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


def _ctypes_fast(call, address, sizes, shapes, scalar):
    """The ctypes ``fast`` call of :meth:`Library.kernel` (where the extension is not loaded).

    Written for the kernel's arity and sizes (as :func:`collections.namedtuple` writes its
    class), so its checks cost what the same lines in the public function would; it calls
    ``call(address, *arrays)`` (a trampoline) or, when ``address`` is None, ``call(*arrays)``.
    """
    args = ", ".join(f"a{i}" for i in range(len(sizes)))
    cond = " and ".join(
        f"type(a{i}) is nd and a{i}.shape == ({n},) and a{i}.dtype is f8 and a{i}.flags.c_contiguous"
        for i, n in enumerate(sizes)
    )
    outs = ", ".join(f"o{k}" for k in range(len(shapes)))
    head = ("address, " if address is not None else "") + (args + ", " if args else "")
    lines = [f"def fast({args}):", f"    if {cond or 'True'}:"]
    lines += [f"        o{k} = empty({tuple(shape)!r})" for k, shape in enumerate(shapes)]
    lines += [f"        call({head}{outs})", f"        return {'o0[0]' if scalar else outs}", "    return None"]
    scope = {"nd": np.ndarray, "f8": _F8, "empty": np.empty, "call": call, "address": address}
    exec("\n".join(lines), scope)  # the text above is written from ints only
    return scope["fast"]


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
