"""Tests of the trial record: JSON conversion, atomic write, comparison."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from youbotsim.errors import ConfigError
from youbotsim.trial.record import (
    REQUIRED_KEYS,
    SCHEMA,
    TrialRecord,
    comparable,
    load_record,
    to_jsonable,
    write_record,
    write_text_atomic,
)


def _record(**extra):
    rec = {k: None for k in REQUIRED_KEYS}
    rec.update(schema=SCHEMA, seed=1, runtime_s=1.5, success=True, wall={"wall_time_s": 3.0})
    rec.update(extra)
    return rec


def test_to_jsonable_handles_numpy_and_non_finite():
    out = to_jsonable({"a": np.float64(1.5), "b": (1, np.int64(2)), "c": math.nan, "d": np.array([1.0, math.inf])})
    assert out == {"a": 1.5, "b": [1, 2], "c": None, "d": [1.0, None]}
    with pytest.raises(ConfigError):
        to_jsonable({"x": object()})


def test_write_is_atomic_and_round_trips(tmp_path):
    path = tmp_path / "sub" / "record.json"
    write_record(path, _record(parts=[{"id": "p", "err": 0.1 + 0.2}]))
    assert [p.name for p in path.parent.iterdir()] == ["record.json"]  # no temporary left
    rec = load_record(path)
    assert rec["parts"][0]["err"] == 0.1 + 0.2  # full float precision
    json.loads(path.read_text())


def test_bad_records_are_refused(tmp_path):
    with pytest.raises(ConfigError, match="missing keys"):
        write_record(tmp_path / "r.json", {"schema": SCHEMA})
    (tmp_path / "bad.json").write_text("{")
    with pytest.raises(ConfigError):
        load_record(tmp_path / "bad.json")


def test_comparable_drops_wall_clock():
    a = _record(wall={"wall_time_s": 1.0})
    b = _record(wall={"wall_time_s": 2.0})
    assert comparable(a) == comparable(b)
    assert comparable(a) != comparable(_record(seed=2))


def _full_record(**extra):
    robot = {"name": "youbot0", "role": "assembly", "utilization": 0.5, "busy_s": 1.0, "failed_at": None,
             "deliveries": None, "placed": ["a"]}
    part = {"id": "a", "type": "beam", "placed_at": 1.0, "placed_by": "youbot0", "body": "beam_00/",
            "error_at_place_m": 0.001, "position_error_m": 0.002, "angle_error_rad": 0.01, "standing": True}
    return _record(blueprint={"name": "x", "file": "x.yaml", "parts": 1}, team={}, parameters={}, failure=None,
                   robots=[robot], activity_log={"youbot0": []},
                   handoffs={"attempts": 1, "successes": 1, "list": [{"giver": "youbot1"}]}, parts=[part],
                   structure_standing=True, **extra)


def test_typed_record_gives_back_the_same_dict(tmp_path):
    d = _full_record()
    rec = TrialRecord.from_dict(d)
    assert rec.to_dict() == d and list(rec.to_dict()) == list(d)
    assert rec.robots[0].placed == ("a",) and rec.parts[0].standing and rec.handoffs.successes == 1
    assert rec.placement_attempts is None and "placement_attempts" not in rec.to_dict()
    # keys this version does not know are kept
    newer = _full_record(future_key=[1, 2])
    assert TrialRecord.from_dict(newer).to_dict() == newer
    write_record(tmp_path / "r.json", d)
    assert TrialRecord.load(tmp_path / "r.json") == rec
    assert TrialRecord.from_json(rec.to_json()) == rec


def test_an_atomic_write_onto_a_folder_names_the_folder_not_the_temporary(tmp_path):
    target = tmp_path / "adir.yaml"
    target.mkdir()
    with pytest.raises(OSError) as info:
        write_text_atomic(target, "x")
    assert info.value.filename == str(target)
    assert list(target.iterdir()) == [] and sorted(p.name for p in tmp_path.iterdir()) == ["adir.yaml"]


def test_loading_a_file_that_is_not_a_trial_record_names_the_file(tmp_path):
    from youbotsim.errors import ConfigError
    from youbotsim.trial.record import TrialRecord

    path = tmp_path / "handoff-00.json"
    path.write_text('{"schema": "youbotsim.handoff/1", "success": true}')
    with pytest.raises(ConfigError) as exc:
        TrialRecord.load(path)
    assert str(exc.value).startswith(str(path)) and "missing keys" in str(exc.value)
