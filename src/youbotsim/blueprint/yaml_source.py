"""Reading blueprint YAML with line numbers, so that errors can say where in the file they are.

A safe loader whose mappings are :class:`LineDict` (a dict that remembers the line of itself and
of each key) and that refuses duplicate keys, naming the part whose mapping holds them.
"""

from __future__ import annotations

from typing import Any, Iterator

from youbotsim.errors import BlueprintError


class LineDict(dict):
    """A YAML mapping that remembers the (1-based) line of itself and of each key."""

    line: int = 0
    key_lines: dict[Any, int]
    duplicate_lines: set[int]


class _DuplicateKey(Exception):
    """A mapping repeats ``key`` at ``line`` (first at ``first``); ``key`` None: an unhashable key."""

    def __init__(self, key: Any, line: int, first: int) -> None:
        self.key, self.line, self.first = key, line, first


def _make_loader(strict: bool = True) -> type:
    """A safe YAML loader whose mappings are :class:`LineDict`; ``strict`` refuses duplicate keys."""
    import yaml

    base = getattr(yaml, "CSafeLoader", yaml.SafeLoader)

    class Loader(base):  # type: ignore[misc, valid-type]
        pass

    def construct_map(loader: Any, node: Any) -> Iterator[LineDict]:
        data = LineDict()
        data.line = node.start_mark.line + 1
        data.key_lines = {}
        data.duplicate_lines = set()
        yield data
        loader.flatten_mapping(node)
        for key_node, value_node in node.value:
            key = loader.construct_object(key_node, deep=True)
            line = key_node.start_mark.line + 1
            try:
                hash(key)
            except TypeError:
                raise _DuplicateKey(None, line, 0) from None
            if key in data:
                if strict:
                    raise _DuplicateKey(key, line, data.key_lines[key])
                data.duplicate_lines.add(line)
            data[key] = loader.construct_object(value_node, deep=False)
            data.key_lines[key] = line

    Loader.add_constructor("tag:yaml.org,2002:map", construct_map)
    return Loader


_LOADER: type | None = None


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
    except _DuplicateKey as exc:
        if exc.key is None:
            raise BlueprintError(
                source, None, None, f"line {exc.line}: a mapping key must be a plain value"
            ) from None
        raise BlueprintError(
            source, _owner_of_line(text, exc.line), str(exc.key),
            f"duplicate key {exc.key!r} at line {exc.line} (first given at line {exc.first})",
        ) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        what = " ".join(str(exc.problem or exc.context or "invalid YAML").split())
        raise BlueprintError(source, None, None, f"YAML syntax error{where}: {what}") from None
    except yaml.YAMLError as exc:
        what = " ".join(str(exc).split())
        raise BlueprintError(source, None, None, f"YAML error: {what}") from None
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
                return str(name)
    parts = data.get("parts")
    if isinstance(parts, list):
        for i, p in enumerate(parts):
            if has_dup(p):
                pid = p.get("id") if isinstance(p, dict) else None
                return str(pid) if isinstance(pid, (str, int)) and not isinstance(pid, bool) else f"#{i}"
    return None


def line_note(obj: Any, key: Any = None) -> str:
    """`` (line N)`` for a loaded mapping (or one of its keys), or ``""``."""
    if isinstance(obj, LineDict):
        n = obj.key_lines.get(key, obj.line) if key is not None else obj.line
        return f" (line {n})"
    return ""
