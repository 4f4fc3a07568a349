"""Trial records on disk: ``DIR/<experiment>/<trial>.json``, written atomically, read back
for resuming and for the tables."""

from __future__ import annotations

import json
import logging
import os
from pathlib import Path
from typing import Any, Mapping, Sequence

from youbotsim.experiments.paths import resolve_path
from youbotsim.experiments.specs import TrialSpec

log = logging.getLogger(__name__)

#: schema of a record of a trial that crashed (no trial record exists for it)
CRASH_SCHEMA = "youbotsim.crash/1"


def record_path(records_dir: str | os.PathLike[str], spec: TrialSpec) -> Path:
    """``records_dir/<experiment>/<trial>.json``."""
    return Path(records_dir) / spec.experiment / f"{spec.trial}.json"


def write_text_atomic(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` to ``path`` atomically (:func:`youbotsim.trial.record.write_text_atomic`)."""
    from youbotsim.trial.record import write_text_atomic as _write

    return _write(path, text)


def write_json_atomic(path: str | os.PathLike[str], data: Mapping[str, Any]) -> Path:
    """Write ``data`` as JSON atomically (:func:`write_text_atomic`)."""
    from youbotsim.trial.record import to_jsonable

    return write_text_atomic(path, json.dumps(to_jsonable(data), indent=1, allow_nan=False) + "\n")


def read_record(path: str | os.PathLike[str]) -> dict[str, Any] | None:
    """A record file, or None if it is missing or unreadable (then it is run again)."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def crash_record(spec: TrialSpec, reason: str, tb: str | None = None, wall_time: float = 0.0) -> dict[str, Any]:
    """The record of a trial that crashed: a failure with its reason (and traceback)."""
    return {
        "schema": CRASH_SCHEMA,
        "crashed": True,
        "success": False,
        "failure": f"crash: {reason}",
        "traceback": tb,
        "runtime_s": None,
        "seed": spec.seed,
        "robots": [],
        "activity_log": {},
        "handoffs": {"attempts": 0, "successes": 0, "list": []},
        "parts": [],
        "wall": {"wall_time_s": wall_time},
    }


def died(rec: Mapping[str, Any]) -> bool:
    """The record is of a trial whose worker process died or whose Ray task failed (a crash
    without a traceback: killed, out of memory), not one that raised an exception."""
    return bool(rec.get("crashed")) and rec.get("traceback") is None


def load_records(records_dir: str | os.PathLike[str], experiment: str,
                 specs: Sequence[TrialSpec] | None = None) -> list[dict[str, Any]]:
    """The records of ``experiment`` (each with its ``spec``), sorted by group and index.

    Args:
        specs: if given, only the records of these specs, made from the same spec.
    """
    folder = Path(records_dir) / experiment
    out = []
    skipped = []
    if specs is not None:
        for s in specs:
            path = record_path(records_dir, s)
            rec = read_record(path)
            if rec is not None and rec.get("spec") == json_roundtrip(s.to_dict()):
                out.append(rec)
            elif rec is None and path.exists():
                skipped.append(path.name)
    elif folder.is_dir():
        for f in sorted(folder.glob("*.json")):
            rec = read_record(f)
            if rec is not None and isinstance(rec.get("spec"), dict):
                out.append(rec)
            else:
                skipped.append(f.name)
    if skipped:  # a damaged file is left out of the tables, and said so (a run would redo it)
        shown = ", ".join(skipped[:5]) + (f" and {len(skipped) - 5} more" if len(skipped) > 5 else "")
        log.warning("%s: %d record file(s) are not readable records and are left out: %s", folder, len(skipped), shown)
    out.sort(key=lambda r: (r["spec"].get("group", ""), r["spec"].get("index", 0), r["spec"].get("trial", "")))
    return out


def json_roundtrip(data: Any) -> Any:
    """``data`` as it reads back from a record file (tuples -> lists, NaN -> None)."""
    from youbotsim.trial.record import to_jsonable

    return json.loads(json.dumps(to_jsonable(data)))


def is_done(records_dir: str | os.PathLike[str], spec: TrialSpec) -> bool:
    """A record exists for ``spec`` and :func:`record_matches` it."""
    return record_matches(read_record(record_path(records_dir, spec)), spec)


def record_matches(rec: Mapping[str, Any] | None, spec: TrialSpec, digests: dict[str, str | None] | None = None) -> bool:
    """``rec`` (a record read, or None) was made from ``spec`` and, if it names the digest of
    the structure it built, from the blueprint file as it is now (an edited blueprint is run
    again; one that no longer loads too, so that its trial reports why), and, if it was made
    with an ordering policy from a file, from that file as it is now. The record of a trial
    whose worker died (:func:`died`) is never reused: its trial runs again. A trial that raised
    an exception is reused as a crash (it would raise again; ``--force`` reruns it). ``digests``: the
    blueprints' digests by path already computed (filled in), so that many specs of one
    blueprint load it once."""
    if rec is None or rec.get("spec") != json_roundtrip(spec.to_dict()):
        return False
    if died(rec):  # its worker was killed (or the Ray task lost): an interruption, not a result
        return False
    params = rec.get("parameters") if isinstance(rec.get("parameters"), dict) else {}
    if params.get("priority_sha256") is not None:  # made with an ordering policy from a file
        from youbotsim.scheduling.ordering import priority_source_now

        agent = params.get("agent") if isinstance(params.get("agent"), dict) else {}
        if priority_source_now(str(agent.get("priority"))) != params["priority_sha256"]:
            return False  # the policy's file was edited (or is gone) since
    made_from = (rec.get("blueprint") or {}).get("sha256") if isinstance(rec.get("blueprint"), dict) else None
    if made_from is None or spec.kind != "team":
        return True
    path = str(resolve_path(spec.blueprint))
    known = {} if digests is None else digests
    if path not in known:
        known[path] = _digest_now(path)
    return known[path] == made_from


def _digest_now(path: str) -> str | None:
    """The digest of the blueprint at ``path`` as the file is now (None: it does not load)."""
    from youbotsim.blueprint import load_blueprint
    from youbotsim.errors import YoubotsimError

    try:
        return load_blueprint(path).digest()
    except YoubotsimError:
        return None


def robots_by_role(record: Mapping[str, Any], role: str) -> list[dict[str, Any]]:
    """The record's robots of ``role`` in name order (``youbot0`` first)."""
    rs = [r for r in record.get("robots", []) if r.get("role") == role]
    return sorted(rs, key=lambda r: (len(r["name"]), r["name"]))


def completed(record: Mapping[str, Any]) -> bool:
    """Every part was placed (the runtime is then the time of the last placement)."""
    parts = record.get("parts") or []
    return bool(parts) and all(p.get("placed_at") is not None for p in parts)


__all__ = [
    "CRASH_SCHEMA",
    "completed",
    "crash_record",
    "is_done",
    "json_roundtrip",
    "load_records",
    "read_record",
    "record_matches",
    "record_path",
    "robots_by_role",
    "write_json_atomic",
    "write_text_atomic",
]
