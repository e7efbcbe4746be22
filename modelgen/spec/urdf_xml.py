"""A small, bounded XML reader for URDF files that keeps the line of every element.

ElementTree drops line numbers, so the file is parsed with :mod:`xml.parsers.expat` into
:class:`Element` nodes carrying their start-tag line. The reader refuses, with a
:class:`~modelgen.errors.SpecError` naming the file and line: files over :data:`MAX_BYTES`,
more than :data:`MAX_ELEMENTS` elements, bytes that are not UTF-8, and any document type
declaration (a DTD is where entity expansion and external entities live; URDFs need neither).
"""

from __future__ import annotations

import dataclasses
import xml.parsers.expat as expat
from pathlib import Path

from modelgen.errors import SpecError

MAX_BYTES = 16 * 1024 * 1024
MAX_ELEMENTS = 20_000


@dataclasses.dataclass
class Element:
    """One XML element: ``tag``, ``attrib``, 1-based ``line`` of its start tag, ``children``.

    Parameters
    ----------
    tag : str
        Element name.
    attrib : dict of str to str
        Its attributes.
    line : int
        1-based line of its start tag.
    children : list of Element, optional
        Its child elements, in file order.
    """

    tag: str
    attrib: dict[str, str]
    line: int
    children: list[Element] = dataclasses.field(default_factory=list)

    def get(self, key: str, default: str | None = None) -> str | None:
        """The attribute ``key``, or ``default`` when the element has none.

        Parameters
        ----------
        key : str
            Attribute name.
        default : str or None, optional
            Value when the attribute is missing.

        Returns
        -------
        str or None
            The attribute's value.
        """
        return self.attrib.get(key, default)

    def findall(self, tag: str) -> list[Element]:
        """Direct children named ``tag``, in file order.

        Parameters
        ----------
        tag : str
            Element name.

        Returns
        -------
        list of Element
            The matching children.
        """
        return [c for c in self.children if c.tag == tag]


def read_xml(path: Path, shown: str, max_bytes: int = MAX_BYTES, max_elements: int = MAX_ELEMENTS) -> Element:
    """Parse the XML file at ``path`` into :class:`Element` nodes and return the root.

    Parameters
    ----------
    path : Path
        File to read.
    shown : str
        The file name used in error messages.
    max_bytes : int, optional
        Size limit in bytes beyond which the file is rejected.
    max_elements : int, optional
        Element count beyond which the file is rejected.

    Returns
    -------
    Element
        The root element.

    Raises
    ------
    SpecError
        ``shown:line <xml>: reason`` for a syntax error, a DTD, non-UTF-8 bytes or a limit.
    """

    def fail(line: int | None, reason: str):
        raise SpecError(shown, line, "<xml>", None, reason)

    try:
        with open(path, "rb") as f:
            raw = f.read(max_bytes + 1)
    except OSError as exc:
        fail(None, f"cannot read the URDF: {exc.strerror}")
    if len(raw) > max_bytes:
        fail(None, f"the file is larger than the {max_bytes // (1024 * 1024)} MiB limit for a URDF")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        fail(
            raw.count(b"\n", 0, exc.start) + 1,
            f"byte 0x{raw[exc.start]:02x} at offset {exc.start} is not UTF-8; save the URDF as UTF-8",
        )
    parser = expat.ParserCreate()
    parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    stack: list[Element] = []
    roots: list[Element] = []
    count = 0

    def start(tag: str, attrib: dict[str, str]) -> None:
        nonlocal count
        count += 1
        if count > max_elements:
            fail(parser.CurrentLineNumber, f"more than {max_elements} elements: too large for a URDF")
        el = Element(tag, attrib, parser.CurrentLineNumber)
        (stack[-1].children if stack else roots).append(el)
        stack.append(el)

    def doctype(*_args) -> None:
        fail(
            parser.CurrentLineNumber,
            "a document type declaration (<!DOCTYPE ...>, <!ENTITY ...>) is not "
            "allowed in a URDF: entities are refused (no expansion, no external files)",
        )

    parser.StartElementHandler = start
    parser.EndElementHandler = lambda tag: stack.pop()
    parser.StartDoctypeDeclHandler = doctype
    parser.EntityDeclHandler = doctype
    try:
        parser.Parse(text, True)
    except expat.ExpatError as exc:
        fail(exc.lineno, f"invalid XML: {expat.ErrorString(exc.code)} (column {exc.offset + 1})")
    return roots[0]
