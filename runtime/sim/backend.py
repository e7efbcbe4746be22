"""Which kernels a plant evaluates: the generated package's NumPy functions or its C backend.

Every plant's ``backend=`` argument: 'numpy' evaluates the package's NumPy kernels, 'c' its
compiled C kernels (``model.c_backend``: same functions, same results to rounding, ~1 µs a call),
'auto' (default) the C kernels when ``model.c_backend`` loads and NumPy when the machine has no C
compiler (the c_backend's CompilerNotFound) or the package has no C backend.
"""

from __future__ import annotations

import importlib

import numpy as np

_SUFFIX = {"joint": "", "reduced": "_reduced", "drive": "_drive"}
BACKENDS = ("auto", "c", "numpy")


def _compiler_not_found(model):
    """The CompilerNotFound class of the ``_c_support`` module inside ``model``'s package."""
    package = model.__name__.removesuffix(".c_backend")
    try:
        return importlib.import_module(package + "._c_support").CompilerNotFound
    except (ImportError, AttributeError):
        return ()


def select_backend(model, backend: str = "auto"):
    """Choose the module whose functions a plant evaluates.

    Parameters
    ----------
    model : module
        A generated package (or its c_backend).
    backend : str
        'numpy' (``model`` itself), 'c' (``model.c_backend``) or 'auto' (C when it loads, else
        NumPy when no C compiler exists or the package has no C backend).

    Returns
    -------
    tuple
        (module, name) with name 'c' or 'numpy'.
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend={backend!r}: expected one of {list(BACKENDS)}")
    if backend == "numpy" or getattr(model, "__name__", "").endswith(".c_backend"):
        return model, ("c" if model.__name__.endswith(".c_backend") else "numpy")
    try:
        return model.c_backend, "c"
    except AttributeError:
        if backend == "c":
            raise ValueError(
                f"backend='c': model {model.NAME} has no c_backend (regenerate it with modelgen build)"
            ) from None
    except _compiler_not_found(model):
        if backend == "c":
            raise
    return model, "numpy"


def kernels(model, space: str):
    """Collect the generated functions of a model in one coordinate space.

    Parameters
    ----------
    model : module
        A generated package or its c_backend.
    space : str
        'joint', 'reduced' or 'drive'.

    Returns
    -------
    dict
        M, tau, G, fk, jacobian, fd (forward_dynamics_nofriction or None), n and names.
    """
    if space not in _SUFFIX:
        raise ValueError(f"space={space!r}: expected one of {sorted(_SUFFIX)}")
    s = _SUFFIX[space]
    if not hasattr(model, "M" + s):
        raise ValueError(f"model {model.NAME} has no {space} coordinates (no M{s})")
    k = {name: getattr(model, name + s) for name in ("M", "tau", "G", "fk", "jacobian")}
    k["fd"] = getattr(model, "forward_dynamics_nofriction" + s, None)
    k["n"] = {
        "joint": model.NQ,
        "reduced": getattr(model, "NQ_REDUCED", None),
        "drive": getattr(model, "NQ_DRIVE", None),
    }[space]
    k["names"] = {
        "joint": model.JOINT_NAMES,
        "reduced": getattr(model, "REDUCED_NAMES", None),
        "drive": getattr(model, "MOTOR_NAMES", None),
    }[space]
    return k


def _checked_fd(fd, M_fn, tau_fn, n, p):
    """The generated forward_dynamics_nofriction(q, qd, tau, p) if present and equal to the
    M-solve at a test state, else None (so a different signature never silently changes the
    physics)."""
    if fd is None:
        return None
    rng = np.random.default_rng(0)
    q, v, t = rng.normal(size=n), rng.normal(size=n), rng.normal(size=n)
    try:
        a = np.asarray(fd(q, v, t, p))
    except Exception:
        return None
    ref = np.linalg.solve(M_fn(q, p), t - tau_fn(q, v, np.zeros(n), p))
    return fd if a.shape == (n,) and np.allclose(a, ref, rtol=1e-9, atol=1e-12) else None


def raw_kernel(mod, kernel, public, probe_inputs, shape):
    """Return the C backend's unchecked single-state entry of a kernel, if it is safe to use.

    ``LIBRARY.single``: ``f(*inputs, out)`` on contiguous float64 arrays of exactly the kernel's
    sizes, no argument checks, no allocation. Callers guarantee dtype, size and contiguity.

    Parameters
    ----------
    mod : module
        The backend module.
    kernel : str
        Kernel name.
    public : callable
        The public function of the same kernel.
    probe_inputs : tuple of numpy.ndarray
        Inputs at which the raw entry must equal ``public``.
    shape : tuple of int
        Output shape.

    Returns
    -------
    callable or None
        The raw entry, or None when ``mod`` is not a C backend or the entry disagrees.
    """
    lib = getattr(mod, "LIBRARY", None)
    if lib is None or not hasattr(lib, "single"):
        return None
    try:
        raw = lib.single(kernel, len(probe_inputs) + 1)
        out = np.empty(shape)
        raw(*probe_inputs, out)
        ref = np.asarray(public(*probe_inputs))
    except Exception:  # a changed C-support API: use the public function
        return None
    return raw if ref.shape == out.shape and np.array_equal(out, ref) else None


def bind_kernels(model, space: str, p, backend: str) -> dict:
    """Select the backend and collect what every plant shares.

    Parameters
    ----------
    model : module
        A generated package.
    space : str
        'joint', 'reduced' or 'drive'.
    p : array_like or None
        Parameter vector (model.PARAM_NAMES), None for model.P0.
    backend : str
        'auto', 'c' or 'numpy' (:func:`select_backend`).

    Returns
    -------
    dict
        The kernel table of :func:`kernels` (M, tau, G, fk, jacobian, fd, n, names) plus
        ``p`` (NP,) and ``backend`` (the name of the backend used); the plant sets its own
        attributes from it.
    """
    mod, name = select_backend(model, backend)
    k = kernels(mod, space)
    k["p"] = np.array(model.P0 if p is None else p, dtype=float)
    k["backend"], k["module"] = name, mod
    return k
