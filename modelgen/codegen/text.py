"""Text from a spec (names, description, file path) as it may appear in generated files.

Spec text is never pasted into generated source: each function here returns text that is inert
in its context, whatever the input, and reads as the input where the input is ordinary.

- :func:`py_docstring`: a triple-quoted Python literal whose value is exactly the text;
- :func:`c_comment`: text for the inside of a C block comment (no ``*/``, ``/*``, line
  splices or trigraphs; control characters percent-encoded);
- :func:`c_string`: the inside of a C string literal;
- :func:`markdown`: text with Markdown's markup characters escaped (``modelgen show``).
"""

from __future__ import annotations

import re


def _escape_char(ch: str) -> str:
    code = ord(ch)
    if code < 0x100:
        return f"\\x{code:02x}"
    return f"\\u{code:04x}" if code < 0x10000 else f"\\U{code:08x}"


def py_docstring(text: str, indent: str = "") -> str:
    """``text`` as a triple-quoted Python string literal that evaluates to ``text``.

    Backslashes and double quotes are escaped (so ``\"\"\"`` cannot close the literal), newlines are
    kept, and every other non-printable character becomes a ``\\x``/``\\u`` escape. With
    ``indent`` (a docstring inside a function), every non-empty line after the first is indented
    by it and a multi-line literal closes on its own indented line, as ``inspect.cleandoc`` expects.

    Parameters
    ----------
    text : str
        Any text.
    indent : str, optional
        Indentation of the literal's lines after the first (``""``: none).

    Returns
    -------
    str
        The literal, ``\"\"\"`` included.
    """
    if indent and "\n" in text:
        first, *rest = text.split("\n")
        text = "\n".join([first, *[indent + line if line else "" for line in rest], indent])
    out = []
    for ch in text:
        if ch == "\\":
            out.append("\\\\")
        elif ch == '"':
            out.append('\\"')
        elif ch == "\n" or ch.isprintable():
            out.append(ch)
        else:
            out.append(_escape_char(ch))
    return '"""' + "".join(out) + '"""'


def _percent(ch: str) -> str:
    return "".join(f"%{b:02X}" for b in ch.encode("utf-8", "surrogatepass"))


def c_comment(text: str) -> str:
    """``text`` safe inside ``/* ... */`` on one line.

    ``%``, backslash, control and other non-printable characters are percent-encoded (``%5C``);
    a ``/`` after ``*``, a ``*`` after ``/`` and a ``?`` after ``?`` are too, so the text can
    neither close the comment, open a nested one (``-Wcomment``), splice lines nor form a trigraph.

    Parameters
    ----------
    text : str
        Any text.

    Returns
    -------
    str
        The encoded text.
    """
    out: list[str] = []
    prev = ""
    for ch in text:
        if ch in "%\\" or not ch.isprintable() or (prev, ch) in (("*", "/"), ("/", "*"), ("?", "?")):
            out.append(_percent(ch))
            prev = "%"
        else:
            out.append(ch)
            prev = ch
    return "".join(out)


def c_string(text: str) -> str:
    """The inside of a C string literal printing ``text``.

    ``\\``, ``"``, ``?``, ``%`` and non-printable characters become octal escapes (ASCII only, so the
    execution character set does not matter).

    Parameters
    ----------
    text : str
        Any text.

    Returns
    -------
    str
        The escaped text, without the enclosing quotes.
    """
    out = []
    for ch in text:
        if ch.isascii() and ch.isprintable() and ch not in '\\"?%':
            out.append(ch)
        else:
            out.extend(f"\\{b:03o}" for b in ch.encode("utf-8", "surrogatepass"))
    return "".join(out)


_MARKDOWN = re.compile(r"([\\`*_\[\]<>|&#$])")
_BLOCK_START = re.compile(r"^([-+=>]|\d+[.)])")


def markdown(text: str) -> str:
    """``text`` for a Markdown paragraph or table cell.

    Inline markup characters are backslash-escaped, newlines become spaces and a list or quote marker
    at the start is escaped, so a description cannot add headings, lists, links, HTML or table columns.

    Parameters
    ----------
    text : str
        Any text.

    Returns
    -------
    str
        The escaped text, on one line.
    """
    out = _MARKDOWN.sub(r"\\\1", " ".join(text.split()))
    return "\\" + out if _BLOCK_START.match(out) else out
