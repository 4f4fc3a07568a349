"""The record of one trial (``DIR/record.json``): its schema and an atomic JSON write.

A record is plain JSON (a dict). Top-level keys (:data:`REQUIRED_KEYS`):

- ``schema``: :data:`SCHEMA` (bumped when a key changes meaning).
- ``blueprint``: name, file and number of parts; ``seed``; ``team``: the numbers of assembly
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

Floats are written with ``repr`` precision; NaN and infinities are written as null.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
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


def write_text_atomic(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` to ``path`` atomically: a temporary file in the same folder, fsync, then
    :func:`os.replace`, so a reader never sees a half-written file. Creates the folder; the
    file is readable by all (0644). Returns the path."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=out.name + ".", suffix=".tmp", dir=out.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)  # mkstemp makes it private; records and tables are for everyone
        os.replace(tmp, out)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return out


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
    except (OSError, json.JSONDecodeError) as exc:
        raise ConfigError(str(p), None, f"cannot read the record: {exc}") from None
    check_record(rec)
    return rec


def comparable(record: Mapping[str, Any]) -> dict[str, Any]:
    """The record without its wall-clock keys, as JSON data (for determinism checks)."""
    return to_jsonable({k: v for k, v in record.items() if k not in VOLATILE_KEYS})
