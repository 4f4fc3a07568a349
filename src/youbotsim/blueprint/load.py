"""Loading blueprints: a YAML file or text turned into a validated
:class:`~youbotsim.blueprint.model.Blueprint` (format in ``blueprints/README.md``).

The builders check shapes, keys and value types and name the file, the part, the field and the
line at fault; :func:`parse_blueprint` then runs :func:`~youbotsim.blueprint.validate.validate_blueprint`.
"""

from __future__ import annotations

import difflib
import math
import os
import re
import stat
from typing import Any, Mapping

from youbotsim.blueprint.model import Blueprint, Part, PartType, Pose, SiteSpec
from youbotsim.blueprint.validate import as_type_error, check_type_values, validate_blueprint
from youbotsim.blueprint.yaml_source import describe, key_label, line_note, load_yaml
from youbotsim.errors import BlueprintError
from youbotsim.limits import BLUEPRINT_MAX_BYTES, NAME_MAX_CHARS

#: largest accepted blueprint file [bytes]
MAX_FILE_BYTES = BLUEPRINT_MAX_BYTES
#: largest accepted |yaw| [rad]
MAX_YAW = 2.0 * math.pi + 1e-9
#: a quaternion is accepted when its norm is within this of 1 (it is then normalised)
QUATERNION_NORM_TOLERANCE = 1e-3
#: allowed characters of part ids and type names (no spaces, no ``>``: cycles print as a -> b)
NAME_PATTERN = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.:/+\-]*$")
#: a part model's file name under models/parts/ (no ``..``: checked by validate)
MODEL_PATTERN = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.\-]*(/[A-Za-z0-9_][A-Za-z0-9_.\-]*)*\.xml$")

#: YAML keys: name -> required?
TOP_KEYS: dict[str, bool] = {"name": True, "description": False, "part_types": True, "parts": True, "site": False}
SITE_KEYS: dict[str, bool] = {"cache_center": False, "cache_side": False}
#: values of ``site.cache_side``
CACHE_SIDES = ("south", "north", "east", "west")
#: largest accepted |coordinate| of ``site.cache_center`` [m]
MAX_SITE_COORD = 100.0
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


def load_blueprint(path: str | os.PathLike[str]) -> Blueprint:
    """Read and fully validate a blueprint file.

    Args:
        path: the YAML file (a regular file, or a pipe such as ``/dev/stdin``).

    Raises:
        BlueprintError: the file cannot be read or is not a valid blueprint.
    """
    src = os.fspath(path)
    raw = read_bounded(src)
    if b"\x00" in raw:
        raise BlueprintError(src, None, None, "is a binary file (it contains NUL bytes), not YAML")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise BlueprintError(
            src, None, None, f"is not UTF-8 text (invalid byte at offset {exc.start})"
        ) from None
    return parse_blueprint(text, source=src)


def read_bounded(src: str, limit: int = MAX_FILE_BYTES) -> bytes:
    """The bytes of file ``src``, at most ``limit`` of them, read in chunks (so that Ctrl-C
    stops a read from a pipe, and /dev/zero or an endless pipe end after ``limit`` bytes).

    Raises:
        BlueprintError: no such file, a folder or a device, unreadable, or over ``limit`` bytes.
    """
    try:
        st = os.stat(src)
    except (FileNotFoundError, NotADirectoryError):
        raise BlueprintError(src, None, None, "no such file") from None
    except PermissionError:
        raise BlueprintError(src, None, None, "permission denied") from None
    except (OSError, ValueError) as exc:  # a name too long, a symlink loop, a NUL byte
        raise BlueprintError(src, None, None, f"is not a usable file name ({_reason(exc)})") from None
    if stat.S_ISDIR(st.st_mode):
        raise BlueprintError(src, None, None, "is a directory, not a blueprint file")
    if not (stat.S_ISREG(st.st_mode) or stat.S_ISFIFO(st.st_mode)):
        raise BlueprintError(src, None, None, "is a device or a socket, not a blueprint file")
    too_big = f"blueprints over {limit:,} bytes are refused"
    if st.st_size > limit:
        raise BlueprintError(src, None, None, f"file is {st.st_size:,} bytes; {too_big}")
    chunks: list[bytes] = []
    total = 0
    try:
        with (_open_fifo(src) if stat.S_ISFIFO(st.st_mode) else open(src, "rb")) as fh:
            while True:
                chunk = fh.read(min(1 << 16, limit + 1 - total))
                if not chunk:
                    break
                chunks.append(chunk)
                total += len(chunk)
                if total > limit:
                    raise BlueprintError(src, None, None, f"file is more than {limit:,} bytes; {too_big}")
    except PermissionError:
        raise BlueprintError(src, None, None, "permission denied") from None
    except OSError as exc:
        raise BlueprintError(src, None, None, f"cannot read the file: {_reason(exc)}") from None
    return b"".join(chunks)


#: how long a named pipe may stay without a writer before it is refused [s]
FIFO_WRITER_WAIT = 30.0


def _open_fifo(src: str, timeout: float | None = None) -> Any:
    """The named pipe ``src`` open for reading once it has a writer (data, or a writer that has
    come and gone). A plain open blocks until a writer comes, so a pipe nobody writes to would
    hang the command; the pipe is opened without blocking, polled, then read blocking from the
    same descriptor (closing it in between could drop what was written). Linux reports no
    hang-up on a pipe before its first writer.

    Raises:
        BlueprintError: no writer within ``timeout`` seconds (default :data:`FIFO_WRITER_WAIT`).
    """
    import fcntl
    import select

    timeout = FIFO_WRITER_WAIT if timeout is None else timeout
    fd = os.open(src, os.O_RDONLY | os.O_NONBLOCK)
    try:
        poller = select.poll()
        poller.register(fd, select.POLLIN | select.POLLHUP)
        if not poller.poll(int(timeout * 1000)):
            raise BlueprintError(src, None, None, f"is a named pipe that nothing wrote to within {timeout:g} s")
        fcntl.fcntl(fd, fcntl.F_SETFL, fcntl.fcntl(fd, fcntl.F_GETFL) & ~os.O_NONBLOCK)
    except BaseException:
        os.close(fd)
        raise
    return os.fdopen(fd, "rb")


def _reason(exc: Exception) -> str:
    """The OS's words for ``exc``, without the file name it repeats."""
    return str(getattr(exc, "strerror", None) or exc)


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
    data = load_yaml(text, source)
    bp = build_blueprint(data, source)
    validate_blueprint(bp, check_geometry=check_geometry)
    return bp


def build_blueprint(data: Any, source: str) -> Blueprint:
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
        raise BlueprintError(source, None, "name", f"must be a non-empty string, got {describe(name)}{line_note(data, 'name')}")
    if len(name) > NAME_MAX_CHARS or not name.isprintable():
        raise BlueprintError(
            source, None, "name",
            f"must be one line of printable text of at most {NAME_MAX_CHARS} characters, got {describe(name)}{line_note(data, 'name')}",
        )
    description = _text(data.get("description", ""), source, None, "description", line_note(data, "description"))

    raw_types = data["part_types"]
    if not isinstance(raw_types, dict) or not raw_types:
        raise BlueprintError(
            source, None, "part_types",
            f"must be a non-empty mapping of type name -> properties, got {describe(raw_types)}{line_note(data, 'part_types')}",
        )
    part_types: dict[str, PartType] = {}
    for tname_raw, props in raw_types.items():
        where = line_note(raw_types, tname_raw)
        tname = _name(tname_raw, source, key_label(tname_raw), "part_types", "part type name", where)
        part_types[tname] = _build_type(tname, props, source, where)

    raw_parts = data["parts"]
    if not isinstance(raw_parts, list) or not raw_parts:
        raise BlueprintError(
            source, None, "parts",
            f"must be a non-empty list of parts, got {describe(raw_parts)}{line_note(data, 'parts')}",
        )
    parts = [_build_part(i, raw, part_types, source) for i, raw in enumerate(raw_parts)]
    site = _build_site(data["site"], source, line_note(data, "site")) if "site" in data else None
    return Blueprint(name=name.strip(), source=source, part_types=part_types,
                     parts=tuple(parts), description=description.strip(), site=site)


def _build_site(raw: Any, source: str, where: str) -> SiteSpec | None:
    """The ``site:`` section (format: blueprints/README.md); errors name ``site.<key>``."""
    if raw is None:
        return None
    if not isinstance(raw, dict):
        raise BlueprintError(source, None, "site", f"must be a mapping with keys {', '.join(SITE_KEYS)}, got {describe(raw)}{where}")
    for key in raw:
        if not isinstance(key, str) or key not in SITE_KEYS:
            close = difflib.get_close_matches(str(key), list(SITE_KEYS), n=1, cutoff=0.6)
            hint = f"; did you mean {close[0]!r}?" if close else f"; valid keys: {', '.join(SITE_KEYS)}"
            raise BlueprintError(source, None, f"site.{key}", f"unknown key {key!r} in site{hint}{line_note(raw, key)}")
    if "cache_center" in raw and "cache_side" in raw:
        raise BlueprintError(source, None, "site.cache_side", f"give either cache_center or cache_side, not both{line_note(raw, 'cache_side')}")
    center = None
    if "cache_center" in raw:
        w = line_note(raw, "cache_center")
        center = _vector(raw["cache_center"], 2, source, None, "site.cache_center", w)
        if max(abs(c) for c in center) > MAX_SITE_COORD:
            raise BlueprintError(source, None, "site.cache_center", f"each coordinate must be within ±{MAX_SITE_COORD:g} m, got {list(center)}{w}")
    side = None
    if "cache_side" in raw:
        side = raw["cache_side"]
        if not isinstance(side, str) or side not in CACHE_SIDES:
            raise BlueprintError(source, None, "site.cache_side", f"must be one of {', '.join(CACHE_SIDES)}, got {describe(side)}{line_note(raw, 'cache_side')}")
    return SiteSpec(cache_center=center, cache_side=side)  # type: ignore[arg-type]


def _build_type(tname: str, props: Any, source: str, where: str) -> PartType:
    """Part type ``tname`` from its YAML mapping; errors name the type (``where``: its line)."""
    try:
        return _build_type_unlabelled(tname, props, source, where)
    except BlueprintError as exc:
        raise as_type_error(exc, tname) from None


def _build_type_unlabelled(tname: str, props: Any, source: str, where: str) -> PartType:
    """:func:`_build_type` with errors labelled as parts."""
    if not isinstance(props, dict):
        raise BlueprintError(
            source, tname, None,
            f"part type {tname!r} must be a mapping with keys {', '.join(k for k, r in TYPE_KEYS.items() if r)}{where}",
        )
    _check_keys(props, TYPE_KEYS, source, tname, f"part type {tname!r}")
    model = props["model"]
    if not isinstance(model, str) or not model.strip():
        raise BlueprintError(source, tname, "model", f"must be a file name under models/parts/, got {describe(model)}{line_note(props, 'model')}")
    if len(model) > NAME_MAX_CHARS or not MODEL_PATTERN.match(model.strip()):
        raise BlueprintError(
            source, tname, "model",
            f"must be a file name under models/parts/ of letters, digits and _ . - / ending in .xml, "
            f"got {describe(model)}{line_note(props, 'model')}",
        )
    size = _vector(props["size"], 3, source, tname, "size", line_note(props, "size"))
    tau = _number(props["tau"], source, tname, "tau", line_note(props, "tau"))
    supply_raw = props["supply"]
    if isinstance(supply_raw, float) and supply_raw.is_integer():
        supply_raw = int(supply_raw)
    if isinstance(supply_raw, bool) or not isinstance(supply_raw, int):
        raise BlueprintError(
            source, tname, "supply",
            f"must be a whole number of parts >= 0, got {describe(supply_raw)}{line_note(props, 'supply')}",
        )
    grip = _number(props["grip_width"], source, tname, "grip_width", line_note(props, "grip_width"))
    desc = _text(props.get("description", ""), source, tname, "description", line_note(props, "description"))
    pt = PartType(name=tname, model=model.strip(), size=size, tau=tau, supply=supply_raw,  # type: ignore[arg-type]
                  grip_width=grip, description=desc.strip())
    check_type_values(pt, source, props)
    return pt


def _build_part(index: int, raw: Any, part_types: Mapping[str, PartType], source: str) -> Part:
    """Part ``parts[index]`` from its YAML mapping ``raw``."""
    label = f"#{index}"  # until the id is known
    if not isinstance(raw, dict):
        raise BlueprintError(
            source, label, None, f"parts[{index}] must be a mapping with keys id, type, position, got {describe(raw)}"
        )
    if "id" in raw:
        label = _name(raw["id"], source, label, "id", "part id", line_note(raw, "id"))
    _check_keys(raw, PART_KEYS, source, label, f"parts[{index}]")
    pid = label
    tname = _name(raw["type"], source, pid, "type", "part type", line_note(raw, "type"))
    if tname not in part_types:
        close = difflib.get_close_matches(tname, list(part_types), n=1, cutoff=0.6)
        hint = f"; did you mean {close[0]!r}?" if close else f"; declared types: {_first(part_types)}"
        raise BlueprintError(source, pid, "type", f"unknown part type {tname!r}{hint}{line_note(raw, 'type')}")
    position = _vector(raw["position"], 3, source, pid, "position", line_note(raw, "position"))
    if "yaw" in raw and "quaternion" in raw:
        raise BlueprintError(
            source, pid, "quaternion", f"give either yaw or quaternion, not both{line_note(raw, 'quaternion')}"
        )
    if "quaternion" in raw:
        where = line_note(raw, "quaternion")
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
        yaw = _number(raw.get("yaw", 0.0), source, pid, "yaw", line_note(raw, "yaw"))
        if abs(yaw) > MAX_YAW:
            raise BlueprintError(source, pid, "yaw", f"must be within ±2π rad, got {yaw}{line_note(raw, 'yaw')}")
        pose = Pose.from_yaw(position, yaw)  # type: ignore[arg-type]
    refs = {}
    for key in ("depends_on", "reach_first"):
        value = raw.get(key, [])
        where = line_note(raw, key)
        if value is None:
            value = []
        if not isinstance(value, list):
            raise BlueprintError(source, pid, key, f"must be a list of part ids, got {describe(value)}{where}")
        refs[key] = tuple(_name(v, source, pid, key, "part id", where) for v in value)
    return Part(id=pid, type=tname, pose=pose, depends_on=refs["depends_on"], reach_first=refs["reach_first"])


def _check_keys(
    obj: Mapping[Any, Any], spec: Mapping[str, bool], source: str, part: str | None, what: str
) -> None:
    """No unknown key in mapping ``obj`` (``what`` names it) and every required key of ``spec``."""
    for key in obj:
        if not isinstance(key, str) or key not in spec:
            shown = key_label(key)
            close = difflib.get_close_matches(shown, list(spec), n=1, cutoff=0.6) if len(shown) < 60 else []
            hint = f"; did you mean {close[0]!r}?" if close else f"; valid keys: {', '.join(spec)}"
            raise BlueprintError(
                source, part, shown, f"unknown key {describe(key)} in {what}{hint}{line_note(obj, key)}"
            )
    for key, required in spec.items():
        if required and key not in obj:
            raise BlueprintError(source, part, key, f"missing key {key!r} in {what}{line_note(obj)}")


def _first(names: Any, n: int = 8) -> str:
    """The first ``n`` of ``names``, comma-separated, with a count of the rest."""
    names = list(names)
    more = f" and {len(names) - n} more" if len(names) > n else ""
    return ", ".join(key_label(x) for x in names[:n]) + more


def _text(value: Any, source: str, part: str | None, fld: str, where: str) -> str:
    """Free text (a description): a string of valid Unicode, stripped; ``None`` is ``""``."""
    if value is None:
        return ""
    if not isinstance(value, str):
        raise BlueprintError(source, part, fld, f"must be a string, got {describe(value)}{where}")
    try:
        value.encode("utf-8")
    except UnicodeEncodeError as exc:
        raise BlueprintError(
            source, part, fld, f"must be valid Unicode text (it holds the lone surrogate "
            f"{value[exc.start]!r}){where}"
        ) from None
    return value.strip()


#: text that reads as a number once unquoted (the loader's floats and ints)
_NUMBER_TEXT = re.compile(r"^[-+]?(?:\.[0-9]+|[0-9][0-9_]*(?:\.[0-9_]*)?)(?:[eE][-+]?[0-9]+)?$")


def _number(value: Any, source: str, part: str | None, fld: str, where: str = "") -> float:
    """A finite real number from YAML (bools and strings refused)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        hint = ""
        if isinstance(value, str) and _NUMBER_TEXT.match(value.strip()):
            hint = " (a number in quotes is text: write it without the quotes)"
        raise BlueprintError(source, part, fld, f"must be a number, got {describe(value)}{hint}{where}")
    x = float(value)
    if not math.isfinite(x):
        raise BlueprintError(source, part, fld, f"must be finite, got {x}{where}")
    return x


def _vector(value: Any, n: int, source: str, part: str | None, fld: str, where: str) -> tuple[float, ...]:
    """A list of ``n`` finite numbers from YAML."""
    if not isinstance(value, list) or len(value) != n:
        raise BlueprintError(
            source, part, fld, f"must be a list of {n} numbers, got {describe(value)}{where}"
        )
    return tuple(_number(v, source, part, fld, where) for v in value)


def _name(value: Any, source: str, part: str | None, fld: str, what: str, where: str) -> str:
    """An id or type name: a string (or integer) of allowed characters."""
    if isinstance(value, bool) or not isinstance(value, (str, int)):
        raise BlueprintError(source, part, fld, f"{what} must be a string, got {describe(value)}{where}")
    text = str(value)
    if len(text) > NAME_MAX_CHARS:
        raise BlueprintError(
            source, part, fld, f"{what} {describe(text)} is longer than {NAME_MAX_CHARS} characters{where}"
        )
    if not NAME_PATTERN.match(text):
        raise BlueprintError(
            source, part, fld,
            f"{what} {describe(text)} may only contain ASCII letters and digits (a-z, A-Z, 0-9) and _ . : / + - "
            f"(and must not start with a symbol){where}",
        )
    return text

