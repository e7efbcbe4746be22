"""Names in a spec and the identifiers generated from them: the rules, the limits, the reserved names.

A model name becomes a Python package and a C prefix, so it is an ASCII identifier that is not a
Python keyword, does not start with ``_`` (the output folder's own modules do) and has no ``__``
(reserved in C). Joint, link, frame and motor names are free text without spaces or control
characters (URDF names such as ``panda_link0`` or ``thumb-tip.1`` stay as they are); a frame's
(or link's) kernels are named from :func:`kernel_stem` of it, so two frames whose stems, prefixed
by any frame kernel, give the same kernel name are an error at load time.
"""

from __future__ import annotations

import keyword
import re
import unicodedata

MAX_NAME = 128  # characters of any name
MAX_MODEL_NAME = 64
MAX_DESCRIPTION = 4096

RESERVED_PARAMETERS = ("sin", "cos", "sqrt", "tan", "pi", "q", "qd", "qdd", "p")
FRAME_KERNELS = ("fk", "jacobian", "jacobian_dot", "jacobian_dot_qd")  # kernel name: f"{kernel}_{stem}{suffix}"
COORDINATE_SUFFIXES = ("", "_reduced", "_drive")

_MODEL = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
_ASCII_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def kernel_stem(name: str) -> str:
    """``name`` with every character but ASCII letters, digits and ``_`` replaced by ``_``.

    Parameters
    ----------
    name : str
        A frame name.

    Returns
    -------
    str
        The stem of its kernel names.
    """
    return re.sub(r"[^A-Za-z0-9_]", "_", name)


def text_problem(text: str, limit: int, newlines: bool = False) -> str | None:
    """Why ``text`` cannot be spec text (too long, control characters, lone surrogates), or None.

    Parameters
    ----------
    text : str
        The text.
    limit : int
        Maximum length in characters.
    newlines : bool, optional
        Allow newline and tab.

    Returns
    -------
    str or None
        The reason, or None when ``text`` is valid.
    """
    if len(text) > limit:
        return f"too long ({len(text)} characters; at most {limit})"
    for ch in text:
        if newlines and ch in "\n\t":
            continue
        if unicodedata.category(ch) in ("Cc", "Cs", "Cn", "Zl", "Zp"):
            return f"the character U+{ord(ch):04X} is not allowed"
    return None


def name_problem(name: object) -> str | None:
    """Why ``name`` cannot name a joint, link, frame or motor, or None.

    Parameters
    ----------
    name : object
        The value given as a name.

    Returns
    -------
    str or None
        The reason, or None when ``name`` is valid.
    """
    if not isinstance(name, str) or not name.strip() or any(c.isspace() for c in name):
        return "expected a non-empty name without spaces"
    return text_problem(name, MAX_NAME)


def _identifier_problem(name: object, pattern: re.Pattern, expected: str, limit: int) -> str | None:
    """The checks that model and parameter names share: pattern, length, Python keyword."""
    if not isinstance(name, str) or not pattern.fullmatch(name):
        return f"expected an ASCII identifier {expected}"
    if len(name) > limit:
        return f"too long ({len(name)} characters; at most {limit})"
    if keyword.iskeyword(name):
        return f"'{name}' is a Python keyword; choose another name"
    return None


def model_name_problem(name: object) -> str | None:
    """Why ``name`` cannot name a model (a Python package and a C prefix), or None.

    Parameters
    ----------
    name : object
        The value given as a name.

    Returns
    -------
    str or None
        The reason, or None when ``name`` is valid.
    """
    problem = _identifier_problem(name, _MODEL, "starting with a letter (letters, digits, underscore)", MAX_MODEL_NAME)
    if problem is None and "__" in name:
        return "a double underscore is reserved (C identifiers)"
    return problem


def parameter_name_problem(name: object) -> str | None:
    """Why ``name`` cannot name a parameter (it appears in formulas), or None.

    Parameters
    ----------
    name : object
        The value given as a name.

    Returns
    -------
    str or None
        The reason, or None when ``name`` is valid.
    """
    problem = _identifier_problem(
        name, _ASCII_IDENTIFIER, "(letters, digits, underscore; not starting with a digit)", MAX_NAME
    )
    if problem is None and name in RESERVED_PARAMETERS:
        return f"'{name}' is reserved; choose another name"
    if problem is None and name.startswith("__"):
        return "names starting with '__' are reserved"
    return problem


def frame_kernel_names(frame: str) -> set[str]:
    """Every kernel name that frame ``frame`` gets (all coordinate sets).

    Parameters
    ----------
    frame : str
        A frame name.

    Returns
    -------
    set of str
        ``<kernel>_<stem><suffix>`` for every frame kernel and coordinate suffix.
    """
    stem = kernel_stem(frame)
    return {f"{k}_{stem}{s}" for k in FRAME_KERNELS for s in COORDINATE_SUFFIXES}
