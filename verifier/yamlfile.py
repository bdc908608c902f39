"""YAML loading that remembers where every key and value came from.

Error messages must name ``file:line`` and the key, so the loader records the line of
every mapping key and sequence item next to the plain Python value.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from .errors import InputError


@dataclass
class Node:
    """A loaded YAML document: plain ``value`` plus line numbers of keys by dotted path."""

    value: Any
    file: str
    lines: dict[str, int] = field(default_factory=dict)

    def line(self, path: str) -> int | None:
        """Line of ``path`` (``a.b.0.c``), or of its nearest recorded parent."""
        while path:
            if path in self.lines:
                return self.lines[path]
            path = path.rpartition(".")[0]
        return self.lines.get("", 1)

    def error(self, path: str, message: str) -> InputError:
        return InputError(message, file=self.file, line=self.line(path), field=path or None)


class _Loader(yaml.SafeLoader):
    pass


def _construct(loader: _Loader, node: yaml.Node, path: str, lines: dict[str, int],
               done: dict[int, Any] | None = None) -> Any:
    # an alias (*a) is the same node object again: build it once, or nested aliases make the
    # work grow exponentially (a "billion laughs" file would hang the tool)
    done = {} if done is None else done
    lines.setdefault(path, node.start_mark.line + 1)
    if id(node) in done:
        return done[id(node)]
    if isinstance(node, yaml.MappingNode):
        out: dict[str, Any] = {}
        for key_node, value_node in node.value:
            key = loader.construct_object(key_node, deep=True)
            if not isinstance(key, str):
                key = str(key)
            sub = f"{path}.{key}" if path else key
            if key in out:
                raise InputError(f"duplicate key '{key}'", file=loader.name,
                                 line=key_node.start_mark.line + 1, field=sub)
            lines[sub] = key_node.start_mark.line + 1
            out[key] = _construct(loader, value_node, sub, lines, done)
        done[id(node)] = out
        return out
    if isinstance(node, yaml.SequenceNode):
        items = []
        for i, item in enumerate(node.value):
            sub = f"{path}.{i}" if path else str(i)
            lines[sub] = item.start_mark.line + 1
            items.append(_construct(loader, item, sub, lines, done))
        done[id(node)] = items
        return items
    return loader.construct_object(node, deep=True)


def load_yaml_text(text: str, file: str) -> Node:
    """Parse ``text`` (named ``file`` in messages) into a :class:`Node`."""
    loader = _Loader(text)
    loader.name = file
    try:
        root = loader.get_single_node()
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark else None
        msg = (exc.problem or exc.context or "invalid YAML").strip()
        raise InputError(f"YAML syntax error: {msg}", file=file, line=line) from None
    except yaml.YAMLError as exc:
        raise InputError(f"YAML error: {exc}", file=file) from None
    finally:
        loader.dispose()
    if root is None:
        raise InputError("file is empty", file=file, line=1)
    lines: dict[str, int] = {}
    value = _construct(loader, root, "", lines)
    return Node(value=value, file=file, lines=lines)


def load_yaml(path: str | Path) -> Node:
    """Load a YAML file; a missing or unreadable file is an :class:`InputError`."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"cannot read file: {exc.strerror}", file=str(path)) from None
    return load_yaml_text(text, str(path))
