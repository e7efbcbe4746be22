"""Load YAML while remembering the line of every key, for error messages; bounded in size.

Only YAML's safe types are built (PyYAML's SafeLoader): no tags that construct objects. The
input is bounded before it is expanded: at most :data:`MAX_BYTES` of UTF-8, nesting at most
:data:`MAX_DEPTH` deep, and at most :data:`MAX_NODES` values after anchors and aliases are
expanded (an alias bomb is rejected, not expanded). A recursive alias is an error. Merge keys
(``<<: *defaults``) work as in YAML 1.1: the mapping's own keys win over merged ones.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from modelgen.errors import SpecError

MAX_BYTES = 256 * 1024
MAX_DEPTH = 32
MAX_NODES = 50_000
MERGE_TAG = "tag:yaml.org,2002:merge"
LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml's parser where PyYAML has it (10x faster)


class LineMap(dict):
    """Maps a key path (``joints[1].link.mass``) to its 1-based line number."""

    def line(self, path: str) -> int | None:
        """Line of ``path``, else of its closest recorded ancestor (e.g. ``joints[1]``), else of the root.

        Parameters
        ----------
        path : str
            Key path such as ``joints[1].link.mass``.

        Returns
        -------
        int or None
            1-based line, or None when unknown.
        """
        while path:
            if path in self:
                return self[path]
            cut = max(path.rfind("."), path.rfind("["))
            path = path[:cut] if cut > 0 else ""
        return self.get("", None)


def read_text(path: Path, shown: str, max_bytes: int = MAX_BYTES) -> str:
    """The UTF-8 text of ``path`` (a leading BOM dropped), or SpecError naming the file and line.

    Parameters
    ----------
    path : Path
        File to read.
    shown : str
        The file name used in error messages.
    max_bytes : int, optional
        Size limit in bytes.

    Returns
    -------
    str
        The text.

    Raises
    ------
    SpecError
        The file cannot be read, is larger than ``max_bytes`` or is not UTF-8.
    """
    try:
        with open(path, "rb") as fh:
            raw = fh.read(max_bytes + 1)
    except OSError as exc:
        raise SpecError(shown, None, "", None, f"cannot read file: {exc.strerror or exc}") from None
    if len(raw) > max_bytes:
        raise SpecError(shown, None, "", None, f"file too large (more than {max_bytes // 1024} KiB)")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise SpecError(
            shown, line, "", None, f"not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset {exc.start})"
        ) from None
    return text[1:] if text.startswith("\ufeff") else text


def _one_line(text: object, limit: int = 120) -> str:
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _yaml_error(exc: yaml.YAMLError, shown: str, text: str) -> SpecError:
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    line = mark.line + 1 if mark is not None else None
    if isinstance(exc, yaml.reader.ReaderError):
        char = exc.character if isinstance(exc.character, int) else ord(exc.character)
        line = text[: exc.position].count("\n") + 1
        reason = f"the character U+{char:04X} is not allowed in YAML"
    else:
        reason = _one_line(getattr(exc, "problem", None) or exc)
    return SpecError(shown, line, "", None, f"invalid YAML: {reason}")


def _check_shape(text: str, shown: str) -> None:
    """Reject nesting deeper than MAX_DEPTH from the event stream, before composing."""
    depth = 0
    try:
        for event in yaml.parse(text, Loader=LOADER):
            if isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
                depth += 1
                if depth > MAX_DEPTH:
                    raise SpecError(
                        shown, event.start_mark.line + 1, "", None, f"YAML nested more than {MAX_DEPTH} levels deep"
                    )
            elif isinstance(event, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
                depth -= 1
    except yaml.YAMLError as exc:
        raise _yaml_error(exc, shown, text) from None


def load_yaml_with_lines(path: Path, shown: str) -> tuple[object, LineMap]:
    """Parse ``path``; return the plain Python data and its :class:`LineMap`.

    Duplicate keys are an error (YAML would silently keep the last one).

    Parameters
    ----------
    path : Path
        The YAML file.
    shown : str
        The file name used in error messages.

    Returns
    -------
    data : object
        The parsed data (safe YAML types only).
    lines : LineMap
        Key path → line of every key.

    Raises
    ------
    SpecError
        The file is unreadable, too large, too deep, has too many nodes, a recursive alias, a duplicate
        key, is empty or is not valid YAML.
    """
    text = read_text(path, shown)
    _check_shape(text, shown)
    try:
        node = yaml.compose(text, Loader=LOADER)
    except yaml.YAMLError as exc:
        raise _yaml_error(exc, shown, text) from None
    if node is None:
        raise SpecError(shown, 1, "", None, "empty spec")
    lines = LineMap()
    constructor = yaml.SafeLoader("")
    count = 0
    active: set[int] = set()  # nodes being built: an alias back to one of them is recursive

    def fail(n, key_path: str, reason: str, value=None):
        raise SpecError(shown, n.start_mark.line + 1, key_path, value, reason)

    def scalar(n, key_path: str):
        try:
            return constructor.construct_object(n)
        except Exception as exc:
            fail(n, key_path, f"invalid YAML value: {_one_line(getattr(exc, 'problem', None) or exc)}")

    def pairs(n, key_path: str) -> list:
        """The mapping's (key node, value node) pairs, merge keys resolved (own keys first)."""
        own, merged = [], []
        for k_node, v_node in n.value:
            if k_node.tag != MERGE_TAG:
                own.append((k_node, v_node))
                continue
            sources = v_node.value if isinstance(v_node, yaml.SequenceNode) else [v_node]
            for src in sources:
                if not isinstance(src, yaml.MappingNode):
                    fail(k_node, key_path, "a merge key '<<' takes a mapping or a list of mappings")
                if id(src) in active:
                    fail(k_node, key_path, "recursive alias")
                merged.extend(pairs(src, key_path))
        return own + merged

    def build(n, key_path: str):
        nonlocal count
        count += 1
        if count > MAX_NODES:
            fail(n, key_path, f"YAML too large after expanding aliases (more than {MAX_NODES} values)")
        lines.setdefault(key_path, n.start_mark.line + 1)
        if not isinstance(n, (yaml.MappingNode, yaml.SequenceNode)):
            return scalar(n, key_path)
        if id(n) in active:
            fail(n, key_path, "recursive alias (an anchor used inside itself)")
        if n.tag not in ("tag:yaml.org,2002:map", "tag:yaml.org,2002:seq"):
            fail(n, key_path, f"unsupported YAML tag {n.tag}")
        active.add(id(n))
        try:
            if isinstance(n, yaml.SequenceNode):
                return [build(v, f"{key_path}[{i}]") for i, v in enumerate(n.value)]
            out: dict = {}
            for k_node, v_node in pairs(n, key_path):
                if not isinstance(k_node, yaml.ScalarNode):
                    fail(k_node, key_path, "keys must be strings")
                key = scalar(k_node, key_path)
                if not isinstance(key, str):
                    fail(k_node, key_path, "keys must be strings", key)
                sub = f"{key_path}.{key}" if key_path else key
                if key in out:
                    if any(k is k_node for k, _ in n.value):
                        fail(k_node, sub, "duplicate key")
                    continue  # a merged key that the mapping itself (or an earlier merge) sets
                lines[sub] = k_node.start_mark.line + 1
                out[key] = build(v_node, sub)
            return out
        finally:
            active.discard(id(n))

    data = build(node, "")
    constructor.dispose()
    return data, lines
