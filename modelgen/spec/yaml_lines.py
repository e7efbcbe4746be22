"""Load YAML while remembering the line of every key, for error messages."""

from __future__ import annotations

from pathlib import Path

import yaml

from modelgen.errors import SpecError


class LineMap(dict):
    """Maps a key path (``joints[1].link.mass``) to its 1-based line number."""

    def line(self, path: str) -> int | None:
        while path:
            if path in self:
                return self[path]
            cut = max(path.rfind("."), path.rfind("["))
            path = path[:cut] if cut > 0 else ""
        return self.get("", None)


def load_yaml_with_lines(path: Path, shown: str) -> tuple[object, LineMap]:
    """Parse ``path``; return the plain Python data and its :class:`LineMap`.

    Duplicate keys are an error (YAML would silently keep the last one).
    """
    try:
        text = path.read_text()
    except OSError as exc:
        raise SpecError(shown, None, "", None, f"cannot read file: {exc.strerror}") from None
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark else None
        raise SpecError(shown, line, "", None, f"invalid YAML: {getattr(exc, 'problem', exc)}") from None
    lines = LineMap()
    if node is None:
        raise SpecError(shown, 1, "", None, "empty spec")
    constructor = yaml.SafeLoader(text)

    def build(n, key_path: str):
        lines.setdefault(key_path, n.start_mark.line + 1)
        if isinstance(n, yaml.MappingNode):
            out = {}
            for k_node, v_node in n.value:
                key = constructor.construct_object(k_node)
                if not isinstance(key, str):
                    raise SpecError(shown, k_node.start_mark.line + 1, key_path, key, "keys must be strings")
                sub = f"{key_path}.{key}" if key_path else key
                if key in out:
                    raise SpecError(shown, k_node.start_mark.line + 1, sub, None, "duplicate key")
                lines[sub] = k_node.start_mark.line + 1
                out[key] = build(v_node, sub)
            return out
        if isinstance(n, yaml.SequenceNode):
            return [build(v, f"{key_path}[{i}]") for i, v in enumerate(n.value)]
        return constructor.construct_object(n)

    data = build(node, "")
    constructor.dispose()
    return data, lines
