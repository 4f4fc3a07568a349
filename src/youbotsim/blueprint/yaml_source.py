"""Reading blueprint YAML with line numbers, so that errors can say where in the file they are.

A safe loader whose mappings are :class:`LineDict` (a dict that remembers the line of itself and
of each key) and that refuses duplicate keys, naming the part whose mapping holds them.

The loader is bounded: before any value is built, the document's node graph is walked once
(aliases are shared nodes, so the walk is linear in the file) and refused when its values,
counted with every alias expanded, exceed :data:`~youbotsim.limits.YAML_MAX_VALUES`, when it
nests deeper than :data:`~youbotsim.limits.YAML_MAX_DEPTH`, or when an alias refers to the node
that holds it. A value that cannot be built (an integer of thousands of digits, a date such as
2001-02-30) is refused with its line. :func:`describe` shows a value in a message without
building its full ``repr``.
"""

from __future__ import annotations

import re

import reprlib
from typing import Any, Iterator

from youbotsim.errors import BlueprintError
from youbotsim.limits import YAML_MAX_DEPTH, YAML_MAX_VALUES

#: the widest a value is shown in a message [characters]
DESCRIBE_WIDTH = 40

_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxlist, _REPR.maxtuple, _REPR.maxdict = 2, 4, 4, 3
_REPR.maxset = _REPR.maxfrozenset = 4
_REPR.maxstring = _REPR.maxother = _REPR.maxlong = DESCRIBE_WIDTH


def describe(value: Any, width: int = DESCRIBE_WIDTH) -> str:
    """A ``repr`` of ``value`` cut to ``width`` characters, built in bounded time and memory
    (nested and shared values are elided, never expanded)."""
    try:
        text = _REPR.repr(value)
    except Exception:  # noqa: BLE001 - e.g. an int too long to print: name its type instead
        text = f"<{type(value).__name__}>"
    text = " ".join(text.split())
    return text if len(text) <= width else text[: width - 3] + "..."


def one_line(text: str, width: int = 160) -> str:
    """``text`` with its whitespace runs made single spaces, cut to ``width`` characters."""
    text = " ".join(str(text)[: 4 * width].split())
    return text if len(text) <= width else text[: width - 3] + "..."


def key_label(value: Any, width: int = 60) -> str:
    """``str(value)`` on one line, cut to ``width`` characters: a key or an id in a message."""
    return one_line(value if isinstance(value, str) else describe(value, width), width)


class LineDict(dict):
    """A YAML mapping that remembers the (1-based) line of itself and of each key."""

    line: int = 0
    key_lines: dict[Any, int]
    duplicate_lines: set[int]


class _TooLarge(Exception):
    """The document is over a bound: ``message`` says which; ``line`` is 1-based (0: unknown);
    ``place`` is the (part, field, kind) of :class:`BlueprintError` holding that line."""

    def __init__(self, message: str, node: Any) -> None:
        self.message = message
        self.line, self.column = node.start_mark.line + 1, node.start_mark.column + 1
        self.place: tuple[str | None, str | None, str] = (None, None, "part")


class _BadValue(Exception):
    """A scalar at ``line``, ``column`` (1-based) cannot be built: ``message``."""

    def __init__(self, message: str, line: int, column: int) -> None:
        self.message, self.line, self.column = message, line, column
        self.place: tuple[str | None, str | None, str] = (None, None, "part")


class _DuplicateKey(Exception):
    """A mapping repeats ``key`` at ``line`` (first at ``first``); ``key`` None: an unhashable key."""

    def __init__(self, key: Any, line: int, first: int) -> None:
        self.key, self.line, self.first = key, line, first


_MERGE_TAG = "tag:yaml.org,2002:merge"

#: a float as YAML 1.2 writes it (an exponent with or without its sign, with or without a
#: decimal point): ``1e3``, ``1.0e6``, ``-2.5E-3``
YAML12_FLOAT = re.compile(r"^[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)[eE][-+]?[0-9]+$")


def _make_loader(strict: bool = True) -> type:
    """A safe YAML loader whose mappings are :class:`LineDict`; ``strict`` refuses duplicate keys."""
    import yaml

    base = getattr(yaml, "CSafeLoader", yaml.SafeLoader)

    class Loader(base):  # type: ignore[misc, valid-type]
        def get_single_data(self) -> Any:
            node = self.get_single_node()
            if node is None:
                return None
            check_node_graph(node)
            try:
                return self.construct_document(node)
            except _BadValue as exc:
                exc.place = _place_of(node, exc.line, exc.column)
                raise

        def construct_object(self, node: Any, deep: bool = False) -> Any:
            try:
                return super().construct_object(node, deep)
            except (ValueError, OverflowError) as exc:  # int() and date() of a bad scalar
                mark = node.start_mark
                why = one_line(str(exc), 100)
                if "integer string conversion" in why:  # Python's guard against huge ints
                    why = "an integer of more than 4300 digits"
                raise _BadValue(f"cannot read the value ({why})", mark.line + 1, mark.column + 1) from None

    def construct_map(loader: Any, node: Any) -> Iterator[LineDict]:
        data = LineDict()
        data.line = node.start_mark.line + 1
        data.key_lines = {}
        data.duplicate_lines = set()
        yield data
        explicit = sum(1 for k, _ in node.value if k.tag != _MERGE_TAG)
        loader.flatten_mapping(node)  # merged pairs (``<<: *anchor``) first, then the mapping's own
        merged = len(node.value) - explicit
        from_merge: set[Any] = set()
        for i, (key_node, value_node) in enumerate(node.value):
            key = loader.construct_object(key_node, deep=True)
            line = key_node.start_mark.line + 1
            try:
                hash(key)
            except TypeError:
                raise _DuplicateKey(None, line, 0) from None
            if key in data and i >= merged and key not in from_merge:
                if strict:
                    raise _DuplicateKey(key, line, data.key_lines[key])
                data.duplicate_lines.add(line)
            data[key] = loader.construct_object(value_node, deep=False)
            data.key_lines[key] = line
            # a merged key may be given again by the mapping itself: that is an override
            if i < merged:
                from_merge.add(key)
            else:
                from_merge.discard(key)

    Loader.add_constructor("tag:yaml.org,2002:map", construct_map)
    # YAML 1.2's floats: PyYAML (YAML 1.1) reads 1e3 and 1.0e6 as text (its exponent needs a sign)
    Loader.add_implicit_resolver("tag:yaml.org,2002:float", YAML12_FLOAT, list("-+0123456789."))
    return Loader


def _children(node: Any) -> list[Any]:
    """The child nodes of a composed YAML node (keys and values of a mapping)."""
    import yaml

    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    return []


def check_node_graph(root: Any) -> None:
    """Refuse a composed document that is too large with its aliases expanded, nests too deep
    or refers to itself; one iterative walk, each shared (aliased) node visited once.

    Raises:
        _TooLarge: over :data:`YAML_MAX_VALUES` values, over :data:`YAML_MAX_DEPTH` levels, or
            a recursive alias.
    """
    try:
        _walk(root)
    except _TooLarge as exc:
        exc.place = _place_of(root, exc.line, exc.column)
        raise


def _walk(root: Any) -> None:
    """:func:`check_node_graph` without naming the place."""
    sizes: dict[int, int] = {}
    depths: dict[int, int] = {}
    on_path: set[int] = set()  # nodes whose children are being walked: the ancestors
    stack: list[tuple[Any, bool]] = [(root, False)]
    while stack:
        node, finished = stack.pop()
        nid = id(node)
        if finished:
            on_path.discard(nid)
            kids = _children(node)
            size = 1 + sum(sizes[id(k)] for k in kids)
            depth = 1 + max((depths[id(k)] for k in kids), default=0)
            if size > YAML_MAX_VALUES:
                raise _TooLarge(
                    f"has more than {YAML_MAX_VALUES:,} YAML values counting every alias (*name) "
                    "expanded; write the values out or use fewer aliases", node)
            if depth > YAML_MAX_DEPTH:
                raise _TooLarge(f"nests lists and mappings more than {YAML_MAX_DEPTH} levels deep", node)
            sizes[nid], depths[nid] = size, depth
        elif nid in on_path:
            raise _TooLarge("a YAML alias (*name) refers to a list or mapping that contains it", node)
        elif nid not in sizes:
            on_path.add(nid)
            stack.append((node, True))
            stack.extend((k, False) for k in _children(node) if id(k) not in sizes)


_LOADER: type | None = None


def _place_of(root: Any, line: int, column: int) -> tuple[str | None, str | None, str]:
    """(part id or part type name, field, kind) whose YAML holds 1-based ``line`` and ``column``,
    as far as the composed nodes tell (``None`` where they do not)."""
    import yaml

    pos = (line - 1, column - 1)

    def inside(first: Any, last: Any) -> bool:
        return (first.start_mark.line, first.start_mark.column) <= pos <= (last.end_mark.line, last.end_mark.column)

    def holding(pairs: Any) -> tuple[Any, Any] | None:
        for k, v in pairs:
            if inside(k, v):
                return k, v
        return None

    def scalar(node: Any) -> str | None:
        return key_label(node.value) if isinstance(node, yaml.ScalarNode) else None

    if not isinstance(root, yaml.MappingNode):
        return None, None, "part"
    top = holding(root.value)
    if top is None:
        return None, None, "part"
    key, value = top
    field = scalar(key)
    if field == "part_types" and isinstance(value, yaml.MappingNode):
        inner = holding(value.value)
        if inner is not None and isinstance(inner[1], yaml.MappingNode):
            sub = holding(inner[1].value)
            return scalar(inner[0]), scalar(sub[0]) if sub else None, "part type"
    if field == "parts" and isinstance(value, yaml.SequenceNode):
        for item in value.value:
            if inside(item, item) and isinstance(item, yaml.MappingNode):
                ids = [scalar(v) for k, v in item.value if scalar(k) == "id"]
                sub = holding(item.value)
                return (ids[0] if ids else None), scalar(sub[0]) if sub else None, "part"
    return None, field, "part"


def load_yaml(text: str, source: str) -> Any:
    """The YAML document ``text`` with :class:`LineDict` mappings.

    Raises:
        BlueprintError: a syntax error, a duplicate or unhashable key, or nesting too deep
            (``source`` names the file).
    """
    import yaml

    global _LOADER
    if _LOADER is None:
        _LOADER = _make_loader()
    try:
        return yaml.load(text, Loader=_LOADER)  # noqa: S506 - a SafeLoader subclass
    except _TooLarge as exc:
        where = f" (line {exc.line})" if exc.line else ""
        part, field, kind = exc.place
        raise BlueprintError(source, part, field, f"{exc.message}{where}", kind=kind) from None
    except _BadValue as exc:
        part, field, kind = exc.place
        raise BlueprintError(
            source, part, field, f"{exc.message} at line {exc.line}, column {exc.column}", kind=kind
        ) from None
    except _DuplicateKey as exc:
        if exc.key is None:
            raise BlueprintError(
                source, None, None, f"line {exc.line}: a mapping key must be a plain value"
            ) from None
        raise BlueprintError(
            source, _owner_of_line(text, exc.line), key_label(exc.key),
            f"duplicate key {describe(exc.key)} at line {exc.line} (first given at line {exc.first})",
        ) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        what = one_line(str(exc.problem or exc.context or "invalid YAML"))
        raise BlueprintError(source, None, None, f"YAML syntax error{where}: {what}") from None
    except yaml.YAMLError as exc:
        raise BlueprintError(source, None, None, f"YAML error: {one_line(str(exc))}") from None
    except RecursionError:
        raise BlueprintError(source, None, None, "YAML nesting is too deep") from None


def _owner_of_line(text: str, line: int) -> str | None:
    """The part id (or part type name) whose YAML mapping has a duplicate key at ``line``."""
    import yaml

    try:
        data = yaml.load(text, Loader=_make_loader(strict=False))  # noqa: S506 - safe loader
    except Exception:  # noqa: BLE001 - best effort, only to name the part in a message
        return None

    def has_dup(obj: Any) -> bool:
        if isinstance(obj, LineDict):
            if line in obj.duplicate_lines:
                return True
            return any(has_dup(v) for v in obj.values())
        if isinstance(obj, list):
            return any(has_dup(v) for v in obj)
        return False

    if not isinstance(data, dict):
        return None
    types = data.get("part_types")
    if isinstance(types, dict):
        for name, props in types.items():
            if has_dup(props):
                return key_label(name)
    parts = data.get("parts")
    if isinstance(parts, list):
        for i, p in enumerate(parts):
            if has_dup(p):
                pid = p.get("id") if isinstance(p, dict) else None
                return key_label(pid) if isinstance(pid, (str, int)) and not isinstance(pid, bool) else f"#{i}"
    return None


def line_note(obj: Any, key: Any = None) -> str:
    """`` (line N)`` for a loaded mapping (or one of its keys), or ``""``."""
    if isinstance(obj, LineDict):
        n = obj.key_lines.get(key, obj.line) if key is not None else obj.line
        return f" (line {n})"
    return ""
