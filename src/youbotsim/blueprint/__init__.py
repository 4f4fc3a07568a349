"""Blueprints: the target structure, its part types and its two constraint graphs.

A blueprint is a YAML file (format in ``blueprints/README.md``) loaded into the frozen
dataclasses below. Coordinates are in the build-area frame, whose origin is the blueprint
origin; the team scene puts the build area at the world origin.

Both graphs use the same edge direction: an edge ``(u, v)`` means *u must be placed before v*.

- G_p (physical dependencies, YAML key ``depends_on`` of part v): v cannot be stably placed
  until u has been (v rests on u, or needs it first), regardless of any other part.
- G_r (reachability constraints, YAML key ``reach_first`` of part v): once v is in place, a
  robot can no longer reach u's place, so u must be placed before v.

Loading (:func:`load_blueprint`, :func:`parse_blueprint`) validates fully and raises
:class:`~youbotsim.errors.BlueprintError` naming the file, the part and the field at fault.
:func:`validate_blueprint` runs the same structural and geometric checks on a
:class:`Blueprint` built in code.

Geometry. Every part is its collision box (``size`` of its type) centred at ``position`` and
rotated by its quaternion. With ``TOLERANCE`` = 1 mm:

- *overlap*: two boxes overlap when they interpenetrate by more than the tolerance along every
  separating axis. The test is exact for any rotation: boxes that are both *upright* (one box
  axis vertical, e.g. any yaw, or a panel stood on its edge) use a 2-D separating-axis test of
  their footprints plus their z intervals; any other pair uses the full 15-axis 3-D
  separating-axis test of oriented boxes. Touching (penetration <= 1 mm) is fine.
- *support*: part a rests on part b when a's lowest point is within the tolerance of b's highest
  point and their footprints overlap with positive area (by more than the tolerance along every
  2-D separating axis). Footprints are exact rotated rectangles for upright boxes; a tilted box
  uses the axis-aligned bounds of its footprint (an over-approximation, documented in the
  README). A part rests on the ground when its lowest point is within the tolerance of z = 0.
  Every part must rest on the ground or on at least one part, and must list every part it rests
  on in ``depends_on``. Candidate pairs come from a uniform spatial hash of the parts'
  axis-aligned bounds, so the checks cost O(n) for structures of similar-sized parts.
"""

from __future__ import annotations

import difflib
import heapq
import math
import os
import re
import statistics
from dataclasses import dataclass, field
from typing import Any, Iterable, Iterator, Mapping, Sequence

from youbotsim.errors import BlueprintError

#: geometric tolerance of the overlap and support checks [m]
TOLERANCE = 1e-3
#: largest accepted |coordinate| of a part position [m]
MAX_COORDINATE = 100.0
#: accepted range of a collision-box extent [m]
MIN_SIZE, MAX_SIZE = 1e-3, 10.0
#: largest accepted assembly duration tau [s] (one day)
MAX_TAU = 86400.0
#: largest accepted initial supply count
MAX_SUPPLY = 1_000_000
#: largest accepted |yaw| [rad]
MAX_YAW = 2.0 * math.pi + 1e-9
#: a quaternion is accepted when its norm is within this of 1 (it is then normalised)
QUATERNION_NORM_TOLERANCE = 1e-3
#: largest accepted blueprint file [bytes]
MAX_FILE_BYTES = 64 * 1024 * 1024
#: a box counts as upright when one of its axes is within this angle of vertical [rad]
UPRIGHT_ANGLE = 1e-3

#: allowed characters of part ids and type names (no spaces, no ``>``: cycles print as a -> b)
NAME_PATTERN = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.:/+\-]*$")

#: YAML keys: name -> required?
TOP_KEYS: dict[str, bool] = {"name": True, "description": False, "part_types": True, "parts": True}
TYPE_KEYS: dict[str, bool] = {
    "model": True,
    "size": True,
    "tau": True,
    "supply": True,
    "grip_width": True,
    "description": False,
}
PART_KEYS: dict[str, bool] = {
    "id": True,
    "type": True,
    "position": True,
    "yaw": False,
    "quaternion": False,
    "depends_on": False,
    "reach_first": False,
}


@dataclass(frozen=True)
class Pose:
    """A rigid pose in the build-area frame.

    Attributes:
        position: centre of the part's collision box [m].
        quaternion: orientation (w, x, y, z), unit norm.
    """

    position: tuple[float, float, float]
    quaternion: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)

    @staticmethod
    def from_yaw(position: tuple[float, float, float], yaw: float) -> "Pose":
        """A pose rotated by ``yaw`` [rad] about the vertical axis."""
        h = 0.5 * yaw
        return Pose(tuple(float(c) for c in position), (math.cos(h), 0.0, 0.0, math.sin(h)))

    @property
    def yaw(self) -> float:
        """Rotation about the vertical axis [rad] (exact for yaw-only quaternions)."""
        w, x, y, z = self.quaternion
        return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))

    def rotation_matrix(self) -> tuple[tuple[float, float, float], ...]:
        """R_build_part: columns are the part's x, y, z axes in the build-area frame."""
        return _quat_to_matrix(self.quaternion)


@dataclass(frozen=True)
class PartType:
    """A kind of part.

    Attributes:
        name: unique type name, e.g. ``beam``.
        model: MJCF file of the part, relative to ``models/parts/`` (may not exist yet).
        size: full extents (x, y, z) of the part's collision box in its own frame [m].
        tau: assembly duration τ of one part of this type [s] (> 0).
        supply: initial number of parts of this type in the cache (>= 0).
        grip_width: width of the part between the finger pads when grasped [m]; the finger
            mounts are set for it.
        description: free text (optional).
    """

    name: str
    model: str
    size: tuple[float, float, float]
    tau: float
    supply: int
    grip_width: float
    description: str = ""


@dataclass(frozen=True)
class Part:
    """One assembly operation: a part of a type placed at a target pose.

    Attributes:
        id: unique id within the blueprint.
        type: name of its :class:`PartType`.
        pose: target pose of the part frame (the centre of its collision box).
        depends_on: G_p predecessors: parts that must be placed before this one because it
            rests on them or needs them first.
        reach_first: G_r predecessors: parts that must be placed before this one because this
            part, once placed, would block the robots' access to them.
    """

    id: str
    type: str
    pose: Pose
    depends_on: tuple[str, ...] = ()
    reach_first: tuple[str, ...] = ()


@dataclass(frozen=True)
class Blueprint:
    """A validated target structure.

    Attributes:
        name: blueprint name.
        source: the file it was read from, or ``"<string>"``.
        part_types: types by name.
        parts: parts in file order.
        description: free text (optional).
    """

    name: str
    source: str
    part_types: Mapping[str, PartType]
    parts: tuple[Part, ...]
    description: str = ""
    _by_id: Mapping[str, Part] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_by_id", {p.id: p for p in self.parts})

    def __len__(self) -> int:
        return len(self.parts)

    def __iter__(self) -> Iterator[Part]:
        return iter(self.parts)

    def part(self, part_id: str) -> Part:
        """The part with id ``part_id`` (KeyError if absent)."""
        return self._by_id[part_id]

    def type_of(self, part_id: str) -> PartType:
        """The :class:`PartType` of part ``part_id``."""
        return self.part_types[self._by_id[part_id].type]

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(p.id for p in self.parts)

    def gp_edges(self) -> list[tuple[str, str]]:
        """E_p as (u, v) pairs: u before v."""
        return [(u, p.id) for p in self.parts for u in p.depends_on]

    def gr_edges(self) -> list[tuple[str, str]]:
        """E_r as (u, v) pairs: u before v."""
        return [(u, p.id) for p in self.parts for u in p.reach_first]

    def type_counts(self) -> dict[str, int]:
        """Number of parts of each type, in the order the types are declared."""
        counts = {name: 0 for name in self.part_types}
        for p in self.parts:
            counts[p.type] = counts.get(p.type, 0) + 1
        return counts


# ------------------------------------------------------------------------------------------
# Graph helpers
# ------------------------------------------------------------------------------------------


def find_cycle(nodes: Sequence[str], edges: Iterable[tuple[str, str]]) -> list[str] | None:
    """A directed cycle of the graph, or None if it is acyclic.

    Args:
        nodes: node ids; the search starts from them in this order (deterministic result).
        edges: (u, v) pairs, u -> v. Edges naming unknown nodes are ignored.

    Returns:
        ``[a, b, ..., a]`` (first node repeated at the end) with every consecutive pair an
        edge, or None. Iterative, so deep graphs do not hit the recursion limit.
    """
    succ: dict[str, list[str]] = {n: [] for n in nodes}
    for u, v in edges:
        if u in succ and v in succ:
            succ[u].append(v)
    state = dict.fromkeys(succ, 0)  # 0 new, 1 on the stack, 2 done
    for root in nodes:
        if state[root]:
            continue
        path = [root]
        iters = [iter(succ[root])]
        state[root] = 1
        while iters:
            nxt = next(iters[-1], None)
            if nxt is None:
                state[path.pop()] = 2
                iters.pop()
            elif state[nxt] == 1:
                return path[path.index(nxt):] + [nxt]
            elif state[nxt] == 0:
                state[nxt] = 1
                path.append(nxt)
                iters.append(iter(succ[nxt]))
    return None


def topological_order(blueprint: Blueprint, graph: str = "both") -> tuple[str, ...]:
    """A placement order that respects the chosen graph(s).

    Args:
        blueprint: a validated blueprint.
        graph: ``"p"`` (G_p), ``"r"`` (G_r) or ``"both"`` (G_p ∪ G_r).

    Returns:
        All part ids; among the parts available at each step the earliest in file order comes
        first (Kahn's algorithm with a heap), so the result is deterministic.

    Raises:
        ValueError: unknown ``graph`` or the graph has a cycle.
    """
    if graph not in ("p", "r", "both"):
        raise ValueError(f"graph must be 'p', 'r' or 'both', got {graph!r}")
    index = {p.id: i for i, p in enumerate(blueprint.parts)}
    succ: list[list[int]] = [[] for _ in blueprint.parts]
    indeg = [0] * len(blueprint.parts)
    for p in blueprint.parts:
        preds = set()
        if graph in ("p", "both"):
            preds.update(p.depends_on)
        if graph in ("r", "both"):
            preds.update(p.reach_first)
        for u in preds:
            succ[index[u]].append(index[p.id])
            indeg[index[p.id]] += 1
    heap = [i for i, d in enumerate(indeg) if d == 0]
    heapq.heapify(heap)
    order: list[str] = []
    while heap:
        i = heapq.heappop(heap)
        order.append(blueprint.parts[i].id)
        for j in succ[i]:
            indeg[j] -= 1
            if indeg[j] == 0:
                heapq.heappush(heap, j)
    if len(order) != len(blueprint.parts):
        raise ValueError(f"blueprint {blueprint.name!r}: the graph has a cycle")
    return tuple(order)


# ------------------------------------------------------------------------------------------
# Loading
# ------------------------------------------------------------------------------------------


def load_blueprint(path: str | os.PathLike[str]) -> Blueprint:
    """Read and fully validate a blueprint file.

    Args:
        path: the YAML file.

    Raises:
        BlueprintError: the file cannot be read or is not a valid blueprint.
    """
    src = os.fspath(path)
    try:
        if os.path.isdir(src):
            raise BlueprintError(src, None, None, "is a directory, not a blueprint file")
        size = os.path.getsize(src)
        if size > MAX_FILE_BYTES:
            raise BlueprintError(
                src, None, None, f"file is {size} bytes; blueprints over {MAX_FILE_BYTES} are refused"
            )
        with open(src, "rb") as fh:
            raw = fh.read()
    except FileNotFoundError:
        raise BlueprintError(src, None, None, "no such file") from None
    except PermissionError:
        raise BlueprintError(src, None, None, "permission denied") from None
    except OSError as exc:
        raise BlueprintError(src, None, None, f"cannot read the file: {exc.strerror or exc}") from None
    if b"\x00" in raw:
        raise BlueprintError(src, None, None, "is a binary file (it contains NUL bytes), not YAML")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise BlueprintError(
            src, None, None, f"is not UTF-8 text (invalid byte at offset {exc.start})"
        ) from None
    return parse_blueprint(text, source=src)


def parse_blueprint(text: str, source: str = "<string>", check_geometry: bool = True) -> Blueprint:
    """Parse and fully validate blueprint YAML text.

    Args:
        text: the YAML document.
        source: file name used in error messages and stored in :attr:`Blueprint.source`.
        check_geometry: run the overlap and support checks (on by default; only a generator
            that guarantees them itself should turn them off).

    Raises:
        BlueprintError: the text is not a valid blueprint.
    """
    data = _load_yaml(text, source)
    bp = _build(data, source)
    validate_blueprint(bp, check_geometry=check_geometry)
    return bp


class _LineDict(dict):
    """A YAML mapping that remembers the (1-based) line of itself and of each key."""

    line: int = 0
    key_lines: dict[Any, int]
    duplicate_lines: set[int]


class _DuplicateKey(Exception):
    def __init__(self, key: Any, line: int, first: int) -> None:
        self.key, self.line, self.first = key, line, first


def _make_loader(strict: bool = True) -> type:
    """A safe YAML loader whose mappings are :class:`_LineDict`; ``strict`` refuses duplicate keys."""
    import yaml

    base = getattr(yaml, "CSafeLoader", yaml.SafeLoader)

    class Loader(base):  # type: ignore[misc, valid-type]
        pass

    def construct_map(loader: Any, node: Any) -> Iterator[_LineDict]:
        data = _LineDict()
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


def _load_yaml(text: str, source: str) -> Any:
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
        if isinstance(obj, _LineDict):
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


def _line(obj: Any, key: Any = None) -> str:
    """`` (line N)`` for a loaded mapping (or one of its keys), or ``""``."""
    if isinstance(obj, _LineDict):
        n = obj.key_lines.get(key, obj.line) if key is not None else obj.line
        return f" (line {n})"
    return ""


def _check_keys(
    obj: Mapping[Any, Any], spec: Mapping[str, bool], source: str, part: str | None, what: str
) -> None:
    for key in obj:
        if not isinstance(key, str) or key not in spec:
            close = difflib.get_close_matches(str(key), list(spec), n=1, cutoff=0.6)
            hint = f"; did you mean {close[0]!r}?" if close else f"; valid keys: {', '.join(spec)}"
            raise BlueprintError(
                source, part, str(key), f"unknown key {key!r} in {what}{hint}{_line(obj, key)}"
            )
    for key, required in spec.items():
        if required and key not in obj:
            raise BlueprintError(source, part, key, f"missing key {key!r} in {what}{_line(obj)}")


def _describe(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _number(value: Any, source: str, part: str | None, fld: str, where: str = "") -> float:
    """A finite real number from YAML (bools and strings refused)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        hint = ""
        if isinstance(value, str):
            try:
                float(value)
                hint = (" (YAML 1.1 reads a number such as 1e3 without a decimal point as text;"
                        " write 1.0e3)")
            except ValueError:
                pass
        raise BlueprintError(source, part, fld, f"must be a number, got {_describe(value)}{hint}{where}")
    x = float(value)
    if not math.isfinite(x):
        raise BlueprintError(source, part, fld, f"must be finite, got {x}{where}")
    return x


def _vector(value: Any, n: int, source: str, part: str | None, fld: str, where: str) -> tuple[float, ...]:
    if not isinstance(value, list) or len(value) != n:
        raise BlueprintError(
            source, part, fld, f"must be a list of {n} numbers, got {_describe(value)}{where}"
        )
    return tuple(_number(v, source, part, fld, where) for v in value)


def _name(value: Any, source: str, part: str | None, fld: str, what: str, where: str) -> str:
    """An id or type name: a string (or integer) of allowed characters."""
    if isinstance(value, bool) or not isinstance(value, (str, int)):
        raise BlueprintError(source, part, fld, f"{what} must be a string, got {_describe(value)}{where}")
    text = str(value)
    if not NAME_PATTERN.match(text):
        raise BlueprintError(
            source, part, fld,
            f"{what} {text!r} may only contain letters, digits and _ . : / + - "
            f"(and must not start with a symbol){where}",
        )
    return text


def _build(data: Any, source: str) -> Blueprint:
    """Turn loaded YAML into a Blueprint, checking shapes, keys and value types."""
    if data is None:
        raise BlueprintError(
            source, None, None, "is empty; expected a mapping with keys name, part_types, parts"
        )
    if not isinstance(data, dict):
        raise BlueprintError(
            source, None, None,
            f"top level must be a mapping with keys name, part_types, parts, got a {type(data).__name__}",
        )
    _check_keys(data, TOP_KEYS, source, None, "the top level")
    name = data["name"]
    if not isinstance(name, str) or not name.strip():
        raise BlueprintError(source, None, "name", f"must be a non-empty string, got {_describe(name)}")
    description = data.get("description", "")
    if description is None:
        description = ""
    if not isinstance(description, str):
        raise BlueprintError(source, None, "description", f"must be a string, got {_describe(description)}")

    raw_types = data["part_types"]
    if not isinstance(raw_types, dict) or not raw_types:
        raise BlueprintError(
            source, None, "part_types",
            f"must be a non-empty mapping of type name -> properties, got {_describe(raw_types)}{_line(data, 'part_types')}",
        )
    part_types: dict[str, PartType] = {}
    for tname_raw, props in raw_types.items():
        where = _line(raw_types, tname_raw)
        tname = _name(tname_raw, source, str(tname_raw), "part_types", "part type name", where)
        part_types[tname] = _build_type(tname, props, source, where)

    raw_parts = data["parts"]
    if not isinstance(raw_parts, list) or not raw_parts:
        raise BlueprintError(
            source, None, "parts",
            f"must be a non-empty list of parts, got {_describe(raw_parts)}{_line(data, 'parts')}",
        )
    parts = [_build_part(i, raw, part_types, source) for i, raw in enumerate(raw_parts)]
    return Blueprint(name=name.strip(), source=source, part_types=part_types,
                     parts=tuple(parts), description=description.strip())


def _as_type_error(exc: BlueprintError, tname: str) -> BlueprintError:
    """``exc`` re-labelled so that it names the part *type* ``tname``, not a part."""
    if exc.part == tname and exc.kind == "part":
        return BlueprintError(exc.file, exc.part, exc.field, exc.message, kind="part type")
    return exc


def _build_type(tname: str, props: Any, source: str, where: str) -> PartType:
    try:
        return _build_type_unlabelled(tname, props, source, where)
    except BlueprintError as exc:
        raise _as_type_error(exc, tname) from None


def _build_type_unlabelled(tname: str, props: Any, source: str, where: str) -> PartType:
    if not isinstance(props, dict):
        raise BlueprintError(
            source, tname, None,
            f"part type {tname!r} must be a mapping with keys {', '.join(k for k, r in TYPE_KEYS.items() if r)}{where}",
        )
    _check_keys(props, TYPE_KEYS, source, tname, f"part type {tname!r}")
    model = props["model"]
    if not isinstance(model, str) or not model.strip():
        raise BlueprintError(source, tname, "model", f"must be a file name under models/parts/, got {_describe(model)}{_line(props, 'model')}")
    size = _vector(props["size"], 3, source, tname, "size", _line(props, "size"))
    tau = _number(props["tau"], source, tname, "tau", _line(props, "tau"))
    supply_raw = props["supply"]
    if isinstance(supply_raw, float) and supply_raw.is_integer():
        supply_raw = int(supply_raw)
    if isinstance(supply_raw, bool) or not isinstance(supply_raw, int):
        raise BlueprintError(
            source, tname, "supply",
            f"must be a whole number of parts >= 0, got {_describe(supply_raw)}{_line(props, 'supply')}",
        )
    grip = _number(props["grip_width"], source, tname, "grip_width", _line(props, "grip_width"))
    desc = props.get("description", "") or ""
    if not isinstance(desc, str):
        raise BlueprintError(source, tname, "description", f"must be a string, got {_describe(desc)}")
    pt = PartType(name=tname, model=model.strip(), size=size, tau=tau, supply=supply_raw,  # type: ignore[arg-type]
                  grip_width=grip, description=desc.strip())
    _check_type_values(pt, source, props)
    return pt


def _build_part(index: int, raw: Any, part_types: Mapping[str, PartType], source: str) -> Part:
    label = f"#{index}"  # until the id is known
    if not isinstance(raw, dict):
        raise BlueprintError(
            source, label, None, f"parts[{index}] must be a mapping with keys id, type, position, got {_describe(raw)}"
        )
    if "id" in raw:
        label = _name(raw["id"], source, label, "id", "part id", _line(raw, "id"))
    _check_keys(raw, PART_KEYS, source, label, f"parts[{index}]")
    pid = label
    tname = _name(raw["type"], source, pid, "type", "part type", _line(raw, "type"))
    if tname not in part_types:
        close = difflib.get_close_matches(tname, list(part_types), n=1, cutoff=0.6)
        hint = f"; did you mean {close[0]!r}?" if close else f"; declared types: {', '.join(part_types)}"
        raise BlueprintError(source, pid, "type", f"unknown part type {tname!r}{hint}{_line(raw, 'type')}")
    position = _vector(raw["position"], 3, source, pid, "position", _line(raw, "position"))
    if "yaw" in raw and "quaternion" in raw:
        raise BlueprintError(
            source, pid, "quaternion", f"give either yaw or quaternion, not both{_line(raw, 'quaternion')}"
        )
    if "quaternion" in raw:
        where = _line(raw, "quaternion")
        q = _vector(raw["quaternion"], 4, source, pid, "quaternion", where)
        norm = math.sqrt(sum(c * c for c in q))
        if norm < 1e-9:
            raise BlueprintError(source, pid, "quaternion", f"is zero and cannot be normalised{where}")
        if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
            raise BlueprintError(
                source, pid, "quaternion",
                f"must be a unit quaternion [w, x, y, z], got norm {norm:.6g}{where}",
            )
        pose = Pose(position, tuple(c / norm for c in q))  # type: ignore[arg-type]
    else:
        yaw = _number(raw.get("yaw", 0.0), source, pid, "yaw", _line(raw, "yaw"))
        if abs(yaw) > MAX_YAW:
            raise BlueprintError(source, pid, "yaw", f"must be within ±2π rad, got {yaw}{_line(raw, 'yaw')}")
        pose = Pose.from_yaw(position, yaw)  # type: ignore[arg-type]
    refs = {}
    for key in ("depends_on", "reach_first"):
        value = raw.get(key, [])
        where = _line(raw, key)
        if value is None:
            value = []
        if not isinstance(value, list):
            raise BlueprintError(source, pid, key, f"must be a list of part ids, got {_describe(value)}{where}")
        refs[key] = tuple(_name(v, source, pid, key, "part id", where) for v in value)
    return Part(id=pid, type=tname, pose=pose, depends_on=refs["depends_on"], reach_first=refs["reach_first"])


# ------------------------------------------------------------------------------------------
# Validation
# ------------------------------------------------------------------------------------------


def _check_type_values(pt: PartType, source: str, props: Mapping[str, Any] | None = None) -> None:
    try:
        _check_type_values_unlabelled(pt, source, props)
    except BlueprintError as exc:
        raise _as_type_error(exc, pt.name) from None


def _check_type_values_unlabelled(
    pt: PartType, source: str, props: Mapping[str, Any] | None = None
) -> None:
    t = pt.name

    def at(key: str) -> str:
        return _line(props, key) if props is not None else ""

    if not pt.model.endswith(".xml") or pt.model.startswith("/") or ".." in pt.model.split("/"):
        raise BlueprintError(
            source, t, "model",
            f"must be an MJCF file name relative to models/parts/ ending in .xml, got {pt.model!r}{at('model')}",
        )
    if len(pt.size) != 3:
        raise BlueprintError(source, t, "size", f"must have 3 extents, got {len(pt.size)}{at('size')}")
    for s in pt.size:
        if not math.isfinite(s) or not MIN_SIZE <= s <= MAX_SIZE:
            raise BlueprintError(
                source, t, "size",
                f"extents must be between {MIN_SIZE} and {MAX_SIZE} m, got {list(pt.size)}{at('size')}",
            )
    if not math.isfinite(pt.tau) or pt.tau <= 0.0:
        raise BlueprintError(source, t, "tau", f"assembly duration must be > 0 s, got {pt.tau}{at('tau')}")
    if pt.tau > MAX_TAU:
        raise BlueprintError(source, t, "tau", f"assembly duration must be <= {MAX_TAU:g} s, got {pt.tau}{at('tau')}")
    if isinstance(pt.supply, bool) or not isinstance(pt.supply, int) or not 0 <= pt.supply <= MAX_SUPPLY:
        raise BlueprintError(
            source, t, "supply", f"must be a whole number between 0 and {MAX_SUPPLY}, got {pt.supply!r}{at('supply')}"
        )
    if not math.isfinite(pt.grip_width) or not 0.0 < pt.grip_width <= max(pt.size):
        raise BlueprintError(
            source, t, "grip_width",
            f"must be > 0 and no larger than the part ({max(pt.size)} m), got {pt.grip_width}{at('grip_width')}",
        )


def validate_blueprint(bp: Blueprint, check_geometry: bool = True) -> None:
    """Check a blueprint's values, references, graphs and (optionally) geometry.

    Raises:
        BlueprintError: the first problem found, naming the part and the field.
    """
    src = bp.source
    for tname, pt in bp.part_types.items():
        if tname != pt.name:
            raise BlueprintError(src, tname, "part_types", f"type is filed under {tname!r} but named {pt.name!r}")
        _check_type_values(pt, src)
    seen: dict[str, int] = {}
    for i, p in enumerate(bp.parts):
        if p.id in seen:
            raise BlueprintError(src, p.id, "id", f"duplicate id: parts[{seen[p.id]}] and parts[{i}] are both {p.id!r}")
        seen[p.id] = i
    for p in bp.parts:
        if p.type not in bp.part_types:
            raise BlueprintError(src, p.id, "type", f"unknown part type {p.type!r}")
        _check_pose(p, src)
        for key, refs in (("depends_on", p.depends_on), ("reach_first", p.reach_first)):
            listed: set[str] = set()
            for ref in refs:
                if ref == p.id:
                    raise BlueprintError(src, p.id, key, f"a part cannot list itself: cycle {p.id} -> {p.id}")
                if ref not in seen:
                    close = difflib.get_close_matches(ref, list(seen), n=1, cutoff=0.8)
                    hint = f"; did you mean {close[0]!r}?" if close else ""
                    raise BlueprintError(src, p.id, key, f"refers to unknown part {ref!r}{hint}")
                if ref in listed:
                    raise BlueprintError(src, p.id, key, f"lists {ref!r} twice")
                listed.add(ref)
    _check_cycles(bp)
    if check_geometry:
        _check_geometry(bp)


def _check_pose(p: Part, src: str) -> None:
    pos, q = p.pose.position, p.pose.quaternion
    if len(pos) != 3 or not all(math.isfinite(c) for c in pos):
        raise BlueprintError(src, p.id, "position", f"must be 3 finite numbers, got {pos}")
    if any(abs(c) > MAX_COORDINATE for c in pos):
        raise BlueprintError(
            src, p.id, "position", f"is more than {MAX_COORDINATE:g} m from the origin: {list(pos)}"
        )
    if len(q) != 4 or not all(math.isfinite(c) for c in q):
        raise BlueprintError(src, p.id, "quaternion", f"must be 4 finite numbers, got {q}")
    if abs(math.sqrt(sum(c * c for c in q)) - 1.0) > 1e-6:
        raise BlueprintError(src, p.id, "quaternion", f"must have unit norm, got {q}")


def _check_cycles(bp: Blueprint) -> None:
    ids = bp.ids
    gp, gr = bp.gp_edges(), bp.gr_edges()
    arrows = "(u -> v means u must be placed before v)"
    for key, label, edges in (("depends_on", "G_p (depends_on)", gp), ("reach_first", "G_r (reach_first)", gr)):
        cyc = find_cycle(ids, edges)
        if cyc is not None:
            # Name the part that declares the closing edge cyc[-2] -> cyc[-1]; start there.
            cyc = _rotate(cyc, len(cyc) - 2)
            raise BlueprintError(bp.source, cyc[0], key, f"cycle in {label}: {' -> '.join(cyc)} {arrows}")
    both = gp + gr
    cyc = find_cycle(ids, both)
    if cyc is not None:
        gp_set = set(gp)
        # Name a part whose reach_first closes the cycle (the cycle must use both graphs).
        k = next(k for k in range(len(cyc) - 1) if (cyc[k], cyc[k + 1]) not in gp_set)
        cyc = _rotate(cyc, k)
        raise BlueprintError(
            bp.source, cyc[0], "reach_first",
            f"cycle in G_p ∪ G_r (depends_on and reach_first together): {' -> '.join(cyc)} {arrows}",
        )


def _rotate(cycle: list[str], k: int) -> list[str]:
    """Rotate closed cycle ``[a, b, ..., a]`` so that it starts at the head of edge k+1.

    The returned cycle starts at ``cycle[k + 1]`` (the part declaring edge k) and is closed.
    """
    core = cycle[:-1]
    start = (k + 1) % len(core)
    out = core[start:] + core[:start]
    return out + [out[0]]


# ------------------------------------------------------------------------------------------
# Geometry
# ------------------------------------------------------------------------------------------


def _quat_to_matrix(q: Sequence[float]) -> tuple[tuple[float, float, float], ...]:
    w, x, y, z = q
    return (
        (1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
        (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
        (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)),
    )


@dataclass(frozen=True)
class Box:
    """A part's collision box in the build-area frame.

    Attributes:
        centre: box centre [m].
        axes: the box's x, y, z axes as unit vectors in the build-area frame.
        half: half extents along those axes [m].
        extent: half extents of the axis-aligned bounds [m].
        footprint: ``(u, a, v, b)``: the horizontal cross-section as a rectangle with unit axes
            u, v (2-D) and half sizes a, b [m]; exact for upright boxes, the axis-aligned bounds
            of the footprint otherwise.
        upright: one box axis is vertical (within ``UPRIGHT_ANGLE``).
    """

    centre: tuple[float, float, float]
    axes: tuple[tuple[float, float, float], ...]
    half: tuple[float, float, float]
    extent: tuple[float, float, float]
    footprint: tuple[tuple[float, float], float, tuple[float, float], float]
    upright: bool

    @property
    def bottom(self) -> float:
        """Lowest z of the box [m]."""
        return self.centre[2] - self.extent[2]

    @property
    def top(self) -> float:
        """Highest z of the box [m]."""
        return self.centre[2] + self.extent[2]


def part_box(pose: Pose, size: Sequence[float]) -> Box:
    """The collision box of a part of full extents ``size`` [m] at ``pose``."""
    R = _quat_to_matrix(pose.quaternion)
    axes = tuple((R[0][j], R[1][j], R[2][j]) for j in range(3))
    half = (0.5 * size[0], 0.5 * size[1], 0.5 * size[2])
    extent = tuple(sum(abs(R[i][j]) * half[j] for j in range(3)) for i in range(3))
    vertical = max(range(3), key=lambda j: abs(axes[j][2]))
    upright = abs(axes[vertical][2]) >= math.cos(UPRIGHT_ANGLE)
    if upright:
        j, k = (m for m in range(3) if m != vertical)
        u = _unit2(axes[j][0], axes[j][1])
        v = _unit2(axes[k][0], axes[k][1])
        footprint = (u, half[j], v, half[k])
    else:
        footprint = ((1.0, 0.0), extent[0], (0.0, 1.0), extent[1])
    return Box(tuple(pose.position), axes, half, extent, footprint, upright)  # type: ignore[arg-type]


def _unit2(x: float, y: float) -> tuple[float, float]:
    n = math.hypot(x, y)
    return (x / n, y / n)


def footprint_penetration(a: Box, b: Box) -> float:
    """Smallest overlap of the two footprints over the 2-D separating axes [m].

    Positive: the footprints overlap by at least that much in every direction; <= 0: they
    touch or are apart.
    """
    (ua, aa, va, ba), (ub, ab, vb, bb) = a.footprint, b.footprint
    dx, dy = b.centre[0] - a.centre[0], b.centre[1] - a.centre[1]
    best = math.inf
    for nx, ny in (ua, va, ub, vb):
        ra = aa * abs(ua[0] * nx + ua[1] * ny) + ba * abs(va[0] * nx + va[1] * ny)
        rb = ab * abs(ub[0] * nx + ub[1] * ny) + bb * abs(vb[0] * nx + vb[1] * ny)
        pen = ra + rb - abs(dx * nx + dy * ny)
        if pen < best:
            best = pen
    return best


def box_penetration(a: Box, b: Box) -> float:
    """Smallest overlap of two oriented boxes over the separating axes [m].

    Positive means the boxes interpenetrate by at least that much along every separating axis
    (the 3 + 3 face normals and the 9 edge cross products); <= 0 means touching or apart.
    Exact for any rotation; upright pairs use the equivalent footprint test plus z intervals.
    """
    d = tuple(b.centre[i] - a.centre[i] for i in range(3))
    if a.upright and b.upright:
        pz = a.extent[2] + b.extent[2] - abs(d[2])
        return min(pz, footprint_penetration(a, b))
    axes: list[tuple[float, float, float]] = list(a.axes) + list(b.axes)
    for ea in a.axes:
        for eb in b.axes:
            c = (ea[1] * eb[2] - ea[2] * eb[1], ea[2] * eb[0] - ea[0] * eb[2], ea[0] * eb[1] - ea[1] * eb[0])
            n = math.sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2])
            if n > 1e-9:
                axes.append((c[0] / n, c[1] / n, c[2] / n))
    best = math.inf
    for n in axes:
        ra = sum(a.half[j] * abs(a.axes[j][0] * n[0] + a.axes[j][1] * n[1] + a.axes[j][2] * n[2]) for j in range(3))
        rb = sum(b.half[j] * abs(b.axes[j][0] * n[0] + b.axes[j][1] * n[1] + b.axes[j][2] * n[2]) for j in range(3))
        pen = ra + rb - abs(d[0] * n[0] + d[1] * n[1] + d[2] * n[2])
        if pen < best:
            best = pen
    return best


def part_boxes(bp: Blueprint) -> list[Box]:
    """The collision box of every part, in file order."""
    return [part_box(p.pose, bp.part_types[p.type].size) for p in bp.parts]


def candidate_pairs(boxes: Sequence[Box], margin: float = TOLERANCE) -> list[tuple[int, int]]:
    """Index pairs (i < j) whose axis-aligned bounds, grown by ``margin`` [m], meet.

    A uniform 3-D spatial hash with cells of twice the median box extent; boxes that would
    span more than 8 cells along an axis are checked against every other box instead. Sorted,
    so the result is deterministic.
    """
    n = len(boxes)
    if n < 2:
        return []
    cell = max(2.0 * statistics.median(2.0 * max(b.extent) for b in boxes), 4.0 * margin)
    grid: dict[tuple[int, int, int], list[int]] = {}
    big: list[int] = []
    lo_hi: list[tuple[tuple[float, ...], tuple[float, ...]]] = []
    for i, b in enumerate(boxes):
        lo = tuple(b.centre[k] - b.extent[k] - margin for k in range(3))
        hi = tuple(b.centre[k] + b.extent[k] + margin for k in range(3))
        lo_hi.append((lo, hi))
        ilo = [math.floor(lo[k] / cell) for k in range(3)]
        ihi = [math.floor(hi[k] / cell) for k in range(3)]
        if any(ihi[k] - ilo[k] >= 8 for k in range(3)):
            big.append(i)
            continue
        for cx in range(ilo[0], ihi[0] + 1):
            for cy in range(ilo[1], ihi[1] + 1):
                for cz in range(ilo[2], ihi[2] + 1):
                    grid.setdefault((cx, cy, cz), []).append(i)
    pairs: set[tuple[int, int]] = set()
    for members in grid.values():
        m = len(members)
        for x in range(m):
            i = members[x]
            for y in range(x + 1, m):
                j = members[y]
                pairs.add((i, j) if i < j else (j, i))
    for i in big:
        for j in range(n):
            if j != i:
                pairs.add((i, j) if i < j else (j, i))

    def meet(i: int, j: int) -> bool:
        (la, ha), (lb, hb) = lo_hi[i], lo_hi[j]
        return all(la[k] <= hb[k] and lb[k] <= ha[k] for k in range(3))

    return sorted(p for p in pairs if meet(*p))


def support_relations(bp: Blueprint, tol: float = TOLERANCE) -> tuple[dict[str, list[str]], set[str]]:
    """What every part rests on, from the geometry alone.

    Returns:
        ``(rests_on, on_ground)``: ``rests_on[id]`` lists (in file order) the parts whose top
        meets this part's bottom over a positive footprint area; ``on_ground`` holds the ids of
        parts whose bottom is at z = 0.

    Raises:
        BlueprintError: two parts overlap, or a part reaches below the ground.
    """
    boxes = part_boxes(bp)
    return _relations(bp, boxes, tol)


def _relations(bp: Blueprint, boxes: Sequence[Box], tol: float) -> tuple[dict[str, list[str]], set[str]]:
    src, parts = bp.source, bp.parts
    on_ground: set[str] = set()
    for p, b in zip(parts, boxes):
        if b.bottom < -tol:
            raise BlueprintError(
                src, p.id, "position",
                f"reaches {-b.bottom * 1000:.1f} mm below the ground (bottom at z = {b.bottom:.4f} m)",
            )
        if b.bottom <= tol:
            on_ground.add(p.id)
    rests: dict[int, list[int]] = {}
    for i, j in candidate_pairs(boxes, tol):
        a, b = boxes[i], boxes[j]
        pz = a.extent[2] + b.extent[2] - abs(b.centre[2] - a.centre[2])
        if pz > tol:
            pen = box_penetration(a, b)
            if pen > tol:
                raise BlueprintError(
                    src, parts[j].id, "position",
                    f"overlaps part {parts[i].id!r} by {pen * 1000:.1f} mm (collision boxes "
                    f"interpenetrate; touching within {tol * 1000:g} mm is allowed)",
                )
        elif pz >= -tol and footprint_penetration(a, b) > tol:
            upper, lower = (j, i) if b.centre[2] > a.centre[2] else (i, j)
            rests.setdefault(upper, []).append(lower)
    rests_on = {parts[u].id: [parts[v].id for v in sorted(lows)] for u, lows in rests.items()}
    return rests_on, on_ground


def _check_geometry(bp: Blueprint) -> None:
    rests_on, on_ground = support_relations(bp)
    boxes = None
    for p in bp.parts:
        lows = rests_on.get(p.id, [])
        if not lows and p.id not in on_ground:
            if boxes is None:
                boxes = {q.id: part_box(q.pose, bp.part_types[q.type].size) for q in bp.parts}
            raise BlueprintError(
                bp.source, p.id, "position",
                f"floats: its bottom (z = {boxes[p.id].bottom:.4f} m) is neither on the ground "
                "nor on the top of another part",
            )
        declared = set(p.depends_on)
        for low in lows:
            if low not in declared:
                raise BlueprintError(
                    bp.source, p.id, "depends_on",
                    f"rests on part {low!r} (its bottom meets the top of {low!r}) but does not list "
                    f"it in depends_on",
                )
