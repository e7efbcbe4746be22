"""Errors a user can act on.

Every spec error reads ``file:line key.path=value: reason`` so that an editor can jump
to the culprit. The CLI prints ``str(error)`` and exits 2 without a traceback.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class ModelgenError(Exception):
    """Base class of the errors the CLI reports without a traceback."""


class SpecError(ModelgenError):
    """A spec (YAML or URDF) that cannot be turned into a model.

    Parameters
    ----------
    file : str
        Path of the spec as given by the user.
    line : int or None
        1-based line of the offending key, or None when unknown.
    path : str
        Key path such as ``joints[1].link.mass``.
    value : object
        The offending value (printed with ``=``), or None.
    reason : str
        What is wrong and what was expected.
    """

    def __init__(self, file: str, line: int | None, path: str, value, reason: str):
        self.file, self.line, self.path, self.value, self.reason = file, line, path, value, reason
        where = f"{printable(str(file), 300)}:{line}" if line else printable(str(file), 300)
        key = printable(path, 120) or "<root>"
        shown = "" if value is None else f"={short(value)}"
        super().__init__(f"{where} {key}{shown}: {printable(reason, 600)}")


class VerificationError(ModelgenError):
    """The generated model disagrees with the independent (Pinocchio) computation."""


class BuildError(ModelgenError):
    """A build step failed; the previous output is untouched."""


def printable(text: str, limit: int) -> str:
    """``text`` on one line for a terminal: non-printable characters as escapes, at most ``limit`` long.

    Parameters
    ----------
    text : str
        Any text.
    limit : int
        Maximum length (a longer text is cut and ends with ``...``).

    Returns
    -------
    str
        The printable text.
    """
    if not text.isprintable():
        text = "".join(ch if ch.isprintable() else repr(ch)[1:-1] for ch in text)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def short(value) -> str:
    """``value`` on one line, at most 60 characters: a printable string as is, anything else as its repr.

    Parameters
    ----------
    value : object
        Any value.

    Returns
    -------
    str
        The short text (a longer one is cut and ends with ``...``).
    """
    text = value if isinstance(value, str) and value.isprintable() else repr(value)  # one line, always
    return text if len(text) <= 60 else text[:57] + "..."


def did_you_mean(word: str, choices: Iterable[str]) -> str:
    """Return ``' (did you mean 'x'?)'`` for the closest choice, or ``''``.

    Parameters
    ----------
    word : str
        The unknown word.
    choices : iterable of str
        The valid words.

    Returns
    -------
    str
        The hint (with a leading space), or ``''`` when no choice is close.
    """
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.5)
    return f" (did you mean '{close[0]}'?)" if close else ""
