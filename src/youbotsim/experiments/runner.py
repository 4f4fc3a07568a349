"""Experiments: declarative configs -> seeded trial specs -> records -> tables, in one namespace.

The code lives in :mod:`~youbotsim.experiments.config` (the YAML configs, loaded and
validated), :mod:`~youbotsim.experiments.specs` (one spec per trial, its seed),
:mod:`~youbotsim.experiments.pool` (running specs in worker processes or on Ray, resuming),
:mod:`~youbotsim.experiments.records` (the records on disk, written atomically),
:mod:`~youbotsim.experiments.handoff` (records of the isolated handoff scenario),
:mod:`~youbotsim.experiments.provenance` (the code version a record carries) and
:mod:`~youbotsim.experiments.paths`. Tables and plots (:mod:`youbotsim.experiments.reports`) are
derived from the record files only, so they can be rebuilt without rerunning a trial.
"""

from __future__ import annotations

from youbotsim.experiments.config import (
    KINDS,
    PROTOCOL_KEY,
    REPRODUCTIONS,
    Experiment,
    Group,
    calibration_protocols,
    experiment_path,
    load_calibration,
    load_experiment,
    load_paper_results,
    read_yaml,
    specs_for,
)
from youbotsim.experiments.handoff import HANDOFF_SCHEMA, handoff_parameters, run_handoff_spec
from youbotsim.experiments.paths import EXPERIMENTS_DIR, REPO, repo_relative, resolve_path
from youbotsim.experiments.pool import RunSummary, TrialFn, default_jobs, run_spec, run_trials
from youbotsim.experiments.provenance import code_version
from youbotsim.experiments.records import (
    CRASH_SCHEMA,
    completed,
    crash_record,
    is_done,
    json_roundtrip,
    load_records,
    read_record,
    record_path,
    robots_by_role,
    write_json_atomic,
    write_text_atomic,
)
from youbotsim.experiments.specs import GROUP_SEED_STRIDE, TrialSpec, trial_specs

#: the former private names, kept for callers that still use them
_read_yaml = read_yaml
_rel = repo_relative

__all__ = [
    "CRASH_SCHEMA",
    "EXPERIMENTS_DIR",
    "Experiment",
    "GROUP_SEED_STRIDE",
    "Group",
    "HANDOFF_SCHEMA",
    "KINDS",
    "PROTOCOL_KEY",
    "REPO",
    "REPRODUCTIONS",
    "RunSummary",
    "TrialFn",
    "TrialSpec",
    "calibration_protocols",
    "code_version",
    "completed",
    "crash_record",
    "default_jobs",
    "experiment_path",
    "handoff_parameters",
    "is_done",
    "json_roundtrip",
    "load_calibration",
    "load_experiment",
    "load_paper_results",
    "load_records",
    "read_record",
    "read_yaml",
    "record_path",
    "repo_relative",
    "resolve_path",
    "robots_by_role",
    "run_handoff_spec",
    "run_spec",
    "run_trials",
    "specs_for",
    "trial_specs",
    "write_json_atomic",
    "write_text_atomic",
]
