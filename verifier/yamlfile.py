"""YAML loading that remembers where every key and value came from.

Error messages must name ``file:line`` and the key, so the loader records the line of
every mapping key and sequence item next to the plain Python value.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import InputError

#: PyYAML's reader compiles this class of the printable characters when it is imported
#: (``yaml.reader.Reader.NON_PRINTABLE``, the same text): about 11 ms of CPU, a thirtieth of
#: a whole ``verify simulate``, because the negated class spans every code point.
YAML_NON_PRINTABLE = ("[^\x09\x0A\x0D\x20-\x7E\x85\xA0-\uD7FF\uE000-\uFFFD"
                      "\U00010000-\U0010ffff]")
#: the same set of characters written as the ranges it leaves out: compiled in about 1 ms
#: (tests/test_yaml_budgets.py checks that both match the same code points)
NON_PRINTABLE_RANGES = ("[\x00-\x08\x0B\x0C\x0E-\x1F\x7F-\x84\x86-\x9F\uD800-\uDFFF"
                        "\uFFFE\uFFFF]")


def _precompile_reader_pattern() -> None:
    """Puts the quick equivalent in the ``re`` module's cache under the reader's pattern, so
    the reader's ``re.compile`` finds it compiled. Only a speed-up: with a ``re`` whose cache
    is not this dict, or once PyYAML is imported, nothing is done and the reader compiles
    its own pattern as it always did."""
    import sys

    cache = getattr(re, "_cache", None)
    if "yaml" in sys.modules or not isinstance(cache, dict):
        return
    cache.setdefault((str, YAML_NON_PRINTABLE, 0), re.compile(NON_PRINTABLE_RANGES))


_precompile_reader_pattern()
import yaml  # noqa: E402  (after the pattern is in re's cache)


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
        """An InputError with ``message`` naming the file, the line of ``path`` and ``path``
        as field."""
        return InputError(message, file=self.file, line=self.line(path), field=path or None)


# Budgets checked while the document is composed, before any value is built or validated:
# a file beyond them is refused at the line where it goes beyond, so nothing downstream (the
# schema validator, an error message) ever walks an alias bomb or a pathological nesting.
MAX_DEPTH = 100            #: nesting of mappings and lists, aliases expanded
MAX_VALUES = 200_000       #: values of the document once every alias is expanded
MAX_FILE_BYTES = 16 * 2**20

_STD = "tag:yaml.org,2002:"
_ALLOWED_TAGS = {_STD + t for t in ("str", "int", "float", "bool", "null", "seq", "map",
                                     "timestamp")}


def _line_of(text: str, index: int) -> int:
    return text.count("\n", 0, index) + 1


class _Loader(yaml.SafeLoader):
    """SafeLoader whose composer enforces :data:`MAX_DEPTH` and :data:`MAX_VALUES`.

    The expanded size of each anchored node is counted once (memoised by node), so counting
    costs no more than composing; an alias to a node still being composed (a recursive
    structure) is refused as well.
    """

    def __init__(self, stream, file: str):
        super().__init__(stream)
        self.name = file
        self._depth = 0
        self._values = 0
        self._open_anchors: list[str] = []
        self._size: dict[int, tuple[int, int]] = {}

    def _fail(self, mark, message: str):
        raise InputError(message, file=self.name, line=mark.line + 1 if mark else None)

    def _measure(self, node) -> tuple[int, int]:
        """(values, height) of ``node`` with aliases expanded, memoised."""
        key = id(node)
        if key not in self._size:
            if isinstance(node, yaml.MappingNode):
                kids = [n for pair in node.value for n in pair]
            elif isinstance(node, yaml.SequenceNode):
                kids = node.value
            else:
                kids = []
            sizes = [self._measure(k) for k in kids]   # children are measured already
            self._size[key] = (1 + sum(v for v, _ in sizes),
                               1 + max((h for _, h in sizes), default=0))
        return self._size[key]

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            if event.anchor in self._open_anchors:
                self._fail(event.start_mark, f"alias '*{event.anchor}' refers to a node that "
                           "contains it (a recursive structure)")
            node = super().compose_node(parent, index)   # undefined alias: a YAML error
            values, height = self._measure(node)
            self._values += values
            if self._values > MAX_VALUES:
                self._fail(event.start_mark, f"alias '*{event.anchor}': the document expands "
                           f"to more than {MAX_VALUES} values")
            if self._depth + height > MAX_DEPTH:
                self._fail(event.start_mark, f"alias '*{event.anchor}': nesting deeper than "
                           f"{MAX_DEPTH} levels")
            return node
        event = self.peek_event()
        self._values += 1
        if self._values > MAX_VALUES:
            self._fail(event.start_mark, f"the document has more than {MAX_VALUES} values")
        collection = isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent))
        if collection:
            self._depth += 1
            if self._depth > MAX_DEPTH:
                self._fail(event.start_mark, f"nesting deeper than {MAX_DEPTH} levels")
        anchor = getattr(event, "anchor", None)
        if anchor is not None:
            self._open_anchors.append(anchor)
        try:
            node = super().compose_node(parent, index)
        finally:
            if anchor is not None:
                self._open_anchors.pop()
            if collection:
                self._depth -= 1
        if anchor is not None:
            self._measure(node)
        return node


def _check_tag(loader: _Loader, node: yaml.Node, key: bool = False):
    if node.tag == _STD + "merge" and key:
        raise InputError("the merge key '<<' is not supported: write the keys out",
                         file=loader.name, line=node.start_mark.line + 1)
    if node.tag not in _ALLOWED_TAGS:
        raise InputError(f"YAML tag '{node.tag.replace(_STD, '!!')}' is not supported "
                         "(plain text, numbers, true/false, lists and mappings only)",
                         file=loader.name, line=node.start_mark.line + 1)


def _scalar(loader: _Loader, node: yaml.Node, key: bool = False) -> Any:
    _check_tag(loader, node, key)
    if not isinstance(node, yaml.ScalarNode):
        raise InputError("a mapping key must be plain text", file=loader.name,
                         line=node.start_mark.line + 1)
    if node.tag == _STD + "timestamp":
        return node.value      # a date stays the text written: no datetime objects downstream
    try:
        return loader.construct_object(node, deep=True)
    except (yaml.YAMLError, ValueError, TypeError, OverflowError) as exc:
        msg = getattr(exc, "problem", None) or str(exc).splitlines()[0][:120]
        raise InputError(f"invalid {node.tag.replace(_STD, '!!')} value: {msg}", file=loader.name,
                         line=node.start_mark.line + 1) from None


def _construct(loader: _Loader, node: yaml.Node, path: str, lines: dict[str, int],
               done: dict[int, Any] | None = None) -> Any:
    # an alias (*a) is the same node object again: build it once, or nested aliases make the
    # work grow exponentially (a "billion laughs" file would hang the tool)
    done = {} if done is None else done
    lines.setdefault(path, node.start_mark.line + 1)
    if id(node) in done:
        return done[id(node)]
    _check_tag(loader, node)
    if isinstance(node, yaml.MappingNode):
        out: dict[str, Any] = {}
        for key_node, value_node in node.value:
            key = _scalar(loader, key_node, key=True)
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
    return _scalar(loader, node)


def load_yaml_text(text: str, file: str) -> Node:
    """Parse ``text`` (named ``file`` in messages) into a :class:`Node`.

    Every failure is an :class:`InputError` with the file and line: YAML syntax, a NUL or
    other non-printable character, a custom tag (``!foo``, ``!!python/name``), the merge
    key ``<<``, the depth and alias-expansion budgets, a recursive alias.
    """
    if "\0" in text:
        raise InputError("NUL character in the file (not allowed in YAML)", file=file,
                         line=_line_of(text, text.index("\0")))
    loader = None
    try:
        loader = _Loader(text, file)
        root = loader.get_single_node()
        if root is None:
            raise InputError("file is empty", file=file, line=1)
        lines: dict[str, int] = {}
        value = _construct(loader, root, "", lines)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark else None
        msg = (exc.problem or exc.context or "invalid YAML").strip()
        raise InputError(f"YAML syntax error: {msg}", file=file, line=line) from None
    except yaml.reader.ReaderError as exc:
        char = exc.character if isinstance(exc.character, int) else ord(exc.character)
        raise InputError(f"character U+{char:04X} is not allowed in YAML", file=file,
                         line=_line_of(text, exc.position)) from None
    except yaml.YAMLError as exc:
        raise InputError(f"YAML error: {str(exc).splitlines()[0]}", file=file) from None
    finally:
        if loader is not None:
            loader.dispose()
    return Node(value=value, file=file, lines=lines)


def read_text_file(path: str | Path, what: str = "file") -> str:
    """Text of a UTF-8 file, the one place that turns ``OSError`` and ``UnicodeError`` into
    a located :class:`InputError`. At most :data:`MAX_FILE_BYTES` are read, so a device
    (``/dev/zero``) or a huge file is refused instead of filling the memory."""
    path = Path(path)
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_FILE_BYTES + 1)
    except IsADirectoryError:
        raise InputError(f"is a folder, not a {what}", file=str(path)) from None
    except OSError as exc:
        raise InputError(f"cannot read {what}: {exc.strerror or exc}", file=str(path)) from None
    if len(data) > MAX_FILE_BYTES:
        raise InputError(f"larger than {MAX_FILE_BYTES} bytes: not a {what}", file=str(path))
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise InputError(f"not UTF-8 text: byte 0x{data[exc.start]:02x} at offset "
                         f"{exc.start}", file=str(path), line=line) from None
    return text.removeprefix("\ufeff")


def load_yaml(path: str | Path) -> Node:
    """Load a YAML file; a missing, unreadable or undecodable file is an :class:`InputError`."""
    return load_yaml_text(read_text_file(path), str(path))
