"""The record of one trial (``DIR/record.json``): its schema, an atomic JSON write, and the
typed :class:`TrialRecord`.

A record is plain JSON (a dict). Top-level keys (:data:`REQUIRED_KEYS`):

- ``schema``: :data:`SCHEMA` (bumped when a key changes meaning).
- ``blueprint``: name, file, number of parts and ``sha256``, the structure's digest
  (:meth:`~youbotsim.blueprint.Blueprint.digest`); ``seed``; ``team``: the numbers of assembly
  and delivery robots; ``parameters``: every setting of the trial (skill, world, agent and
  trial parameters, per-role skill parameters under ``role_skills``, the ``--set`` overrides,
  the supply schedule, the failures).
- ``runtime_s``: simulated seconds from deployment to the end of the trial (the last placement
  when it completes, else when it stopped).
- ``success``: every part placed and the structure standing; ``failure``: why not, or null.
- ``robots``: per robot ``name``, ``role``, ``utilization`` (share of ``runtime_s`` busy with a
  task rather than waiting, [0, 1]), ``busy_s``, ``failed_at`` (s, or null), ``deliveries``.
- ``activity_log``: robot -> list of intervals ``{t0, t1, kind, detail, ok, reason, wait_s,
  phases}`` (``phases``: the skill's steps as ``[label, t0, t1, status]``).
- ``handoffs``: ``attempts``, ``successes`` (ground truth: the part ended in the receiver's
  fingers) and ``list`` of attempts with both robots' own reports.
- ``parts``: per blueprint part ``id``, ``type``, ``placed_at`` (s or null), ``placed_by``,
  ``body`` (the physical part), ``position_error_m`` and ``angle_error_rad`` against its
  blueprint pose at the end (ground truth), ``standing`` (within tolerance at the end).
- ``structure_standing``; ``supply_log`` (supply changes as applied); ``failures`` (robots
  killed); ``collisions`` (robot-robot contacts); ``messages`` (network counters).
- ``wall``: wall-clock figures (time, real-time factor). They differ from run to run, so
  :func:`comparable` drops them: the rest is bit-identical for a seed.
- ``provenance``: ``mujoco``, the MuJoCo version the trial ran on (another version can move
  the numbers); an experiment's records add the code's ``commit`` and ``modified``
  (:mod:`youbotsim.experiments.provenance`). Not required: older records lack it.

Floats are written with ``repr`` precision; NaN and infinities are written as null.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from youbotsim.errors import ConfigError

SCHEMA = "youbotsim.trial/1"

#: keys every record has
REQUIRED_KEYS = (
    "schema", "blueprint", "seed", "team", "parameters", "runtime_s", "success", "failure",
    "robots", "activity_log", "handoffs", "parts", "structure_standing", "wall",
)

#: keys with wall-clock values, left out of comparisons
VOLATILE_KEYS = ("wall",)


def to_jsonable(value: Any) -> Any:
    """``value`` as JSON-ready data: dataclass-free dicts/lists, Python scalars, NaN -> None."""
    if isinstance(value, Mapping):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return [to_jsonable(v) for v in value.tolist()]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        f = float(value)
        return f if math.isfinite(f) else None
    if value is None or isinstance(value, str):
        return value
    raise ConfigError("record", type(value).__name__, f"cannot be written as JSON: {value!r}")


def check_record(record: Mapping[str, Any]) -> None:
    """Raise :class:`~youbotsim.errors.ConfigError` if a required key is missing."""
    missing = [k for k in REQUIRED_KEYS if k not in record]
    if missing:
        raise ConfigError("record", None, f"missing keys: {', '.join(missing)}")
    if record["schema"] != SCHEMA:
        raise ConfigError("record", "schema", f"expected {SCHEMA!r}, got {record['schema']!r}")


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically: a temporary file in the same folder, fsync, then
    :func:`os.replace`, so a reader never sees a half-written file. Creates the folder; the
    file is readable by all (0644). Returns the path."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=out.name + ".", suffix=".tmp", dir=out.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)  # mkstemp makes it private; records and tables are for everyone
        os.replace(tmp, out)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(exc, OSError) and exc.errno is not None:  # name the file asked for, not the temporary
            raise OSError(exc.errno, exc.strerror, str(out)) from exc
        raise
    return out


def write_text_atomic(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically (:func:`write_bytes_atomic`)."""
    return write_bytes_atomic(path, text.encode("utf-8"))


def write_record(path: str | os.PathLike[str], record: Mapping[str, Any]) -> Path:
    """Write ``record`` as JSON to ``path`` atomically (:func:`write_text_atomic`), creating
    the folder. Returns the path."""
    check_record(record)
    text = json.dumps(to_jsonable(record), indent=1, sort_keys=False, allow_nan=False)
    return write_text_atomic(path, text + "\n")


def load_record(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a record written by :func:`write_record`."""
    p = Path(path)
    try:
        rec = json.loads(p.read_text(encoding="utf-8"))
    except UnicodeDecodeError as exc:
        raise ConfigError(str(p), None, f"is not a record: not UTF-8 text (invalid byte at offset {exc.start})") from None
    except (OSError, json.JSONDecodeError, RecursionError) as exc:
        raise ConfigError(str(p), None, f"cannot read the record: {' '.join(str(exc).split())}") from None
    if not isinstance(rec, dict):
        raise ConfigError(str(p), None, f"is not a record: a JSON {type(rec).__name__}, not an object")
    try:
        check_record(rec)
    except ConfigError as exc:  # the file named, not "record"
        raise ConfigError(str(p), exc.key, f"is not a trial record ({exc.message})") from None
    return rec


def comparable(record: Mapping[str, Any]) -> dict[str, Any]:
    """The record without its wall-clock keys, as JSON data (for determinism checks)."""
    return to_jsonable({k: v for k, v in record.items() if k not in VOLATILE_KEYS})


# ============================================================================ typed record
@dataclass(frozen=True)
class RobotRecord:
    """One robot's line of a record (``robots``).

    Attributes:
        name: ``youbot0`` ...
        role: ``assembly`` or ``delivery``.
        utilization: share of the runtime busy with a task rather than waiting [0, 1].
        busy_s: time busy with a task [s].
        failed_at: when it was stopped [s], or ``None``.
        deliveries: parts a delivery robot handed over (``None`` for assembly robots).
        placed: ids of the parts it placed.
    """

    name: str
    role: str
    utilization: float
    busy_s: float
    failed_at: float | None
    deliveries: int | None
    placed: tuple[str, ...]

    def to_dict(self) -> dict[str, Any]:
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        d["placed"] = list(self.placed)
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "RobotRecord":
        return cls(d["name"], d["role"], d["utilization"], d["busy_s"], d["failed_at"], d["deliveries"],
                   tuple(d["placed"]))


@dataclass(frozen=True)
class PartRecord:
    """One blueprint part's line of a record (``parts``).

    Attributes:
        id, type: the part and its type.
        placed_at: when it was placed [s], or ``None``.
        placed_by: the robot that placed it, or ``None``.
        body: the physical part (cache body) placed there, or ``None``.
        error_at_place_m: its position error right after the placement [m].
        position_error_m: its position error at the end (ground truth) [m] ...
        angle_error_rad: ... and its orientation error [rad].
        standing: within the trial's tolerances at the end.
    """

    id: str
    type: str
    placed_at: float | None
    placed_by: str | None
    body: str | None
    error_at_place_m: float | None
    position_error_m: float | None
    angle_error_rad: float | None
    standing: bool

    def to_dict(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "PartRecord":
        return cls(**{f.name: d[f.name] for f in fields(cls)})


@dataclass(frozen=True)
class HandoffSummary:
    """The handoffs of a trial (``handoffs``).

    Attributes:
        attempts: judged attempts.
        successes: attempts after which the part was in the receiver's fingers (ground truth).
        entries: every attempt with both robots' reports (``list`` in the JSON).
    """

    attempts: int
    successes: int
    entries: tuple[dict[str, Any], ...]

    def to_dict(self) -> dict[str, Any]:
        return {"attempts": self.attempts, "successes": self.successes, "list": list(self.entries)}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "HandoffSummary":
        return cls(d["attempts"], d["successes"], tuple(d["list"]))


#: record keys a :class:`TrialRecord` keeps as plain JSON data, in record order, after
#: ``handoffs`` / ``parts``; missing ones (older records) stay ``None`` and are not written
_OPTIONAL_KEYS = ("placement_attempts", "supply_log", "failures", "collisions", "messages")


@dataclass(frozen=True)
class TrialRecord:
    """The record of one trial, typed (the keys are documented in the module doc).

    :meth:`to_dict` gives the record dict (the same keys in the same order as
    :func:`~youbotsim.trial.runner.run_trial` returns), :meth:`to_json` its JSON text;
    :meth:`from_dict`, :meth:`from_json` and :meth:`load` read them back.
    """

    schema: str
    blueprint: dict[str, Any]
    seed: int
    team: dict[str, Any]
    parameters: dict[str, Any]
    runtime_s: float
    success: bool
    failure: str | None
    robots: tuple[RobotRecord, ...]
    activity_log: dict[str, list[dict[str, Any]]]
    handoffs: HandoffSummary
    parts: tuple[PartRecord, ...]
    structure_standing: bool
    wall: dict[str, Any]
    placement_attempts: list[dict[str, Any]] | None = None
    supply_log: list[dict[str, Any]] | None = None
    failures: list[dict[str, Any]] | None = None
    collisions: list[list[Any]] | None = None
    messages: dict[str, int] | None = None
    #: keys this version does not know, kept for writing back
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def utilization(self) -> dict[str, float]:
        """Robot name -> utilization [0, 1]."""
        return {r.name: r.utilization for r in self.robots}

    def to_dict(self) -> dict[str, Any]:
        """The record dict (keys in record order)."""
        d: dict[str, Any] = {
            "schema": self.schema, "blueprint": self.blueprint, "seed": self.seed, "team": self.team,
            "parameters": self.parameters, "runtime_s": self.runtime_s, "success": self.success,
            "failure": self.failure, "robots": [r.to_dict() for r in self.robots],
            "activity_log": self.activity_log, "handoffs": self.handoffs.to_dict(),
            "parts": [p.to_dict() for p in self.parts],
        }
        if self.placement_attempts is not None:
            d["placement_attempts"] = self.placement_attempts
        d["structure_standing"] = self.structure_standing
        for k in _OPTIONAL_KEYS[1:]:
            if getattr(self, k) is not None:
                d[k] = getattr(self, k)
        d["wall"] = self.wall
        d.update(self.extra)
        return d

    def to_json(self, indent: int | None = 1) -> str:
        """The record as JSON text (as :func:`write_record` writes it, without the newline)."""
        return json.dumps(to_jsonable(self.to_dict()), indent=indent, sort_keys=False, allow_nan=False)

    def comparable(self) -> dict[str, Any]:
        """The record without its wall-clock keys (:func:`comparable`)."""
        return comparable(self.to_dict())

    def write(self, path: str | os.PathLike[str]) -> Path:
        """Write the record to ``path`` atomically (:func:`write_record`); returns the path."""
        return write_record(path, self.to_dict())

    @classmethod
    def from_dict(cls, record: Mapping[str, Any]) -> "TrialRecord":
        """The typed record of a record dict.

        Raises:
            ConfigError: a required key is missing or the schema differs.
        """
        check_record(record)
        known = {f.name for f in fields(cls)} - {"extra"}
        return cls(
            schema=record["schema"], blueprint=record["blueprint"], seed=record["seed"], team=record["team"],
            parameters=record["parameters"], runtime_s=record["runtime_s"], success=record["success"],
            failure=record["failure"], robots=tuple(RobotRecord.from_dict(r) for r in record["robots"]),
            activity_log=record["activity_log"], handoffs=HandoffSummary.from_dict(record["handoffs"]),
            parts=tuple(PartRecord.from_dict(p) for p in record["parts"]),
            structure_standing=record["structure_standing"], wall=record["wall"],
            **{k: record.get(k) for k in _OPTIONAL_KEYS},
            extra={k: v for k, v in record.items() if k not in known},
        )

    @classmethod
    def from_json(cls, text: str) -> "TrialRecord":
        """The typed record of JSON text (:meth:`to_json`, ``record.json``)."""
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ConfigError("record", None, f"is not JSON: {exc}") from None
        if not isinstance(data, Mapping):
            raise ConfigError("record", None, "is not a JSON object")
        return cls.from_dict(data)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> "TrialRecord":
        """Read ``record.json`` (:func:`load_record`)."""
        return cls.from_dict(load_record(path))
