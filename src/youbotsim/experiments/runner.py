"""Experiments: declarative configs -> seeded trial specs -> records -> tables.

An experiment is a small YAML file in ``experiments/`` (format below). :func:`load_experiment`
validates it (errors are :class:`~youbotsim.errors.ConfigError` naming the file and the
field); :func:`trial_specs` expands it into :class:`TrialSpec`\\ s, one per trial, each with its
own seed; :func:`run_trials` runs the specs that have no record yet and writes each trial's raw
record, as it finishes, atomically to ``DIR/records/<experiment>/<trial>.json``. Tables and
plots (:mod:`youbotsim.experiments.reports`) are derived from those files only, so they can be rebuilt
without rerunning a trial.

Config format (``kind: trials``, the default)::

    name: table1                      # = the file's stem
    title: "Table I: ..."             # free text
    paper: table1_square              # key in experiments/paper_results.yaml
    blueprint: ../blueprints/square.yaml   # relative to the config file
    team: {assembly: 1, delivery: 1}
    calibration: calibration.yaml     # optional: file with `set:` pairs applied to every trial
    set: {}                           # optional: more `--set` pairs (win over calibration)
    seed: 100                         # trial i of group k gets seed + 1000 k + i
    max_time: 1800                    # optional: simulated time limit per trial [s]
    groups:                           # one or more groups of trials
      - {name: trial, trials: 10}
      - {name: outage, trials: 3, supply: ["red_cube:out_after_first_placed,return+180"],
         fail: ["youbot1@120"], set: {...}}

``kind: aggregate`` (``of: [table1, ...]``) runs nothing of its own: it is derived from the
other experiments' records (the handoffs of Section X). ``kind: activity_chart`` (``of:
table1``, ``trial: 3``) draws the activity of one trial of another experiment (Fig. 6).

The runner (:func:`run_trials`): each trial runs in its own forked worker process, at most
``jobs`` at a time (default: all cores), with a tqdm progress bar. A trial that raises, or
whose worker process dies (a segfault, an out-of-memory kill), becomes a recorded failure
(``"crashed": true``) and the experiment carries on; a physics blow-up is already a recorded
failure of the trial itself. A record is reused when it exists and was made from the same
spec; a run that was interrupted, started again, does only the missing trials. With
``executor="ray"`` the same specs run as Ray tasks (``ray.init(address=...)``) and the records
land in the same place (the driver writes them).
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import multiprocessing as mp
import os
import signal
import time
import traceback
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import yaml

from youbotsim import assets
from youbotsim.errors import ConfigError

log = logging.getLogger(__name__)

#: the repository root (blueprints and experiments live under it)
REPO = assets.blueprints_dir().parent
#: the folder of the experiment configs
EXPERIMENTS_DIR = REPO / "experiments"
#: the reproductions ``youbotsim reproduce`` knows, in the order ``all`` runs them
REPRODUCTIONS = ("table1", "table2", "table3", "handoffs", "fig6")
#: schema of a record of a trial that crashed (no trial record exists for it)
CRASH_SCHEMA = "youbotsim.crash/1"
#: schema of a record of one handoff scenario trial
HANDOFF_SCHEMA = "youbotsim.handoff/1"

KINDS = ("trials", "aggregate", "activity_chart")
#: seeds of group k start at seed + GROUP_SEED_STRIDE * k
GROUP_SEED_STRIDE = 1000
TrialFn = Callable[["TrialSpec"], Mapping[str, Any]]


# ============================================================================ config
@dataclass(frozen=True)
class Group:
    """A group of trials of one experiment with the same settings.

    Attributes:
        name: the group's name (part of each trial's id).
        trials: number of trials.
        supply: ``--supply`` values (:func:`youbotsim.trial.runner.parse_supply`).
        fail: ``--fail`` values ``ROBOT@SECONDS``.
        overrides: ``--set`` pairs for this group only.
    """

    name: str
    trials: int
    supply: tuple[str, ...] = ()
    fail: tuple[str, ...] = ()
    overrides: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True)
class Experiment:
    """A validated experiment config (see the module doc).

    Attributes:
        name: the experiment's name (the config file's stem).
        file: the config file.
        kind: ``trials``, ``aggregate`` or ``activity_chart``.
        title: heading of its table.
        paper: key of the paper's figures in ``paper_results.yaml`` (or None).
        blueprint: the blueprint, relative to :data:`REPO` when inside it.
        n_assembly, n_delivery: the team.
        seed: seed of the first trial; trial i gets ``seed + i``.
        overrides: ``--set`` pairs of every trial (the calibration's first).
        calibration: the calibration file (or None).
        groups: the groups of trials.
        max_time: simulated time limit per trial [s] (None: the trial's default).
        of: the experiments an aggregate or chart is derived from.
        trial: index of the charted trial (``activity_chart``).
    """

    name: str
    file: str
    kind: str = "trials"
    title: str = ""
    paper: str | None = None
    blueprint: str = ""
    n_assembly: int = 1
    n_delivery: int = 1
    seed: int = 0
    overrides: tuple[tuple[str, str], ...] = ()
    calibration: str | None = None
    groups: tuple[Group, ...] = ()
    max_time: float | None = None
    of: tuple[str, ...] = ()
    trial: int = 0

    def total_trials(self) -> int:
        return sum(g.trials for g in self.groups)


def _read_yaml(path: Path) -> dict[str, Any]:
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ConfigError(str(path), None, f"cannot read: {exc.strerror or exc}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(str(path), None, f"is not valid YAML: {str(exc).splitlines()[0]}") from None
    if not isinstance(data, dict):
        raise ConfigError(str(path), None, "must be a mapping of keys to values")
    return data


def _int(src: str, key: str, v: Any, lo: int) -> int:
    if not isinstance(v, int) or isinstance(v, bool) or v < lo:
        raise ConfigError(src, key, f"must be an integer >= {lo}, got {v!r}")
    return v


def _str_list(src: str, key: str, v: Any) -> tuple[str, ...]:
    if v is None:
        return ()
    if isinstance(v, str):
        v = [v]
    if not isinstance(v, list) or not all(isinstance(x, str) and x.strip() for x in v):
        raise ConfigError(src, key, f"must be a list of strings, got {v!r}")
    return tuple(x.strip() for x in v)


def _set_pairs(src: str, key: str, v: Any) -> tuple[tuple[str, str], ...]:
    if v is None:
        return ()
    if not isinstance(v, dict):
        raise ConfigError(src, key, f"must be a mapping name: value, got {v!r}")
    out = []
    for k, val in v.items():
        if not isinstance(k, str) or not k.strip() or isinstance(val, (dict, list)) or val is None:
            raise ConfigError(src, f"{key}.{k}", f"must be a name with a number or string value, got {val!r}")
        out.append((k.strip(), str(val).lower() if isinstance(val, bool) else str(val)))
    return tuple(out)


def _rel(path: Path) -> str:
    """``path`` relative to the repository when it is inside it (records stay portable)."""
    p = path.resolve()
    try:
        return p.relative_to(REPO).as_posix()
    except ValueError:
        return str(p)


def resolve_path(path: str) -> Path:
    """A path from a spec or config: relative ones are relative to :data:`REPO`."""
    p = Path(path)
    return p if p.is_absolute() else REPO / p


_TOP_KEYS = {
    "trials": {"name", "title", "paper", "blueprint", "team", "calibration", "set", "seed", "max_time", "groups", "kind"},
    "aggregate": {"name", "title", "paper", "kind", "of"},
    "activity_chart": {"name", "title", "paper", "kind", "of", "trial"},
}


def load_experiment(path: str | os.PathLike[str], *, validate_parameters: bool = True) -> Experiment:
    """Load and validate one experiment config.

    Args:
        path: the YAML file.
        validate_parameters: also check every ``set`` pair, supply and failure against the
            skill parameters and the blueprint (imports the trial machinery, no MuJoCo).

    Raises:
        ConfigError: naming the file and the field at fault.
    """
    p = Path(path)
    src = str(p)
    data = _read_yaml(p)
    kind = data.get("kind", "trials")
    if kind not in KINDS:
        raise ConfigError(src, "kind", f"must be one of {', '.join(KINDS)}, got {kind!r}")
    unknown = sorted(set(data) - _TOP_KEYS[kind])
    if unknown:
        raise ConfigError(src, unknown[0], f"unknown key for kind {kind!r}; known: {', '.join(sorted(_TOP_KEYS[kind]))}")
    name = data.get("name", p.stem)
    if not isinstance(name, str) or name != p.stem:
        raise ConfigError(src, "name", f"must equal the file's stem {p.stem!r}, got {name!r}")
    title = data.get("title", name)
    if not isinstance(title, str):
        raise ConfigError(src, "title", f"must be a string, got {title!r}")
    paper = data.get("paper")
    if paper is not None and not isinstance(paper, str):
        raise ConfigError(src, "paper", f"must be a key of paper_results.yaml, got {paper!r}")
    if kind != "trials":
        of = _str_list(src, "of", data.get("of"))
        if not of:
            raise ConfigError(src, "of", "must name at least one experiment")
        trial = 0
        if kind == "activity_chart":
            if len(of) != 1:
                raise ConfigError(src, "of", f"must name exactly one experiment, got {list(of)}")
            trial = _int(src, "trial", data.get("trial", 0), 0)
        return Experiment(name=name, file=src, kind=kind, title=title, paper=paper, of=of, trial=trial)

    bp = data.get("blueprint")
    if not isinstance(bp, str) or not bp:
        raise ConfigError(src, "blueprint", "must be the path of a blueprint file")
    bp_path = (p.parent / bp).resolve()
    if not bp_path.is_file():
        raise ConfigError(src, "blueprint", f"no such file: {bp_path}")
    team = data.get("team", {})
    if not isinstance(team, dict) or set(team) - {"assembly", "delivery"}:
        raise ConfigError(src, "team", f"must be {{assembly: N, delivery: M}}, got {team!r}")
    n_a = _int(src, "team.assembly", team.get("assembly", 1), 1)
    n_d = _int(src, "team.delivery", team.get("delivery", 1), 1)
    seed = _int(src, "seed", data.get("seed", 0), 0)
    max_time = data.get("max_time")
    if max_time is not None and not (isinstance(max_time, (int, float)) and not isinstance(max_time, bool)
                                     and math.isfinite(max_time) and max_time > 0):
        raise ConfigError(src, "max_time", f"must be a positive number of seconds, got {max_time!r}")
    overrides: tuple[tuple[str, str], ...] = ()
    calibration = data.get("calibration")
    if calibration is not None:
        if not isinstance(calibration, str):
            raise ConfigError(src, "calibration", f"must be the path of a calibration file, got {calibration!r}")
        cal_path = (p.parent / calibration).resolve()
        overrides = load_calibration(cal_path)
        calibration = _rel(cal_path)
    overrides = overrides + _set_pairs(src, "set", data.get("set"))
    groups_raw = data.get("groups", [{"name": "trial", "trials": 1}])
    if not isinstance(groups_raw, list) or not groups_raw:
        raise ConfigError(src, "groups", "must be a non-empty list of groups")
    groups = []
    seen = set()
    for i, g in enumerate(groups_raw):
        key = f"groups[{i}]"
        if not isinstance(g, dict):
            raise ConfigError(src, key, f"must be a mapping, got {g!r}")
        bad = sorted(set(g) - {"name", "trials", "supply", "fail", "set"})
        if bad:
            raise ConfigError(src, f"{key}.{bad[0]}", "unknown key; known: name, trials, supply, fail, set")
        gname = g.get("name")
        if not isinstance(gname, str) or not gname.isidentifier() or gname in seen:
            raise ConfigError(src, f"{key}.name", f"must be a unique identifier, got {gname!r}")
        seen.add(gname)
        groups.append(Group(
            name=gname,
            trials=_int(src, f"{key}.trials", g.get("trials", 1), 1),
            supply=_str_list(src, f"{key}.supply", g.get("supply")),
            fail=_str_list(src, f"{key}.fail", g.get("fail")),
            overrides=_set_pairs(src, f"{key}.set", g.get("set")),
        ))
    exp = Experiment(name=name, file=src, kind=kind, title=title, paper=paper, blueprint=_rel(bp_path),
                     n_assembly=n_a, n_delivery=n_d, seed=seed, overrides=overrides, calibration=calibration,
                     groups=tuple(groups), max_time=None if max_time is None else float(max_time))
    if validate_parameters:
        for spec in trial_specs(exp, max_per_group=1):
            try:
                spec.trial_config()
            except ConfigError as exc:
                raise ConfigError(src, exc.key, f"({exc.source}) {exc.message}") from None
    return exp


def load_calibration(path: str | os.PathLike[str]) -> tuple[tuple[str, str], ...]:
    """The ``set:`` pairs of a calibration file (the parameters fitted on Table I).

    Raises:
        ConfigError: naming the file and the field.
    """
    p = Path(path)
    data = _read_yaml(p)
    bad = sorted(set(data) - {"set", "fitted_on", "notes"})
    if bad:
        raise ConfigError(str(p), bad[0], "unknown key; known: set, fitted_on, notes")
    return _set_pairs(str(p), "set", data.get("set"))


def experiment_path(name: str, folder: str | os.PathLike[str] | None = None) -> Path:
    """The config file of experiment ``name``.

    Raises:
        ConfigError: no such experiment.
    """
    d = Path(folder) if folder is not None else EXPERIMENTS_DIR
    p = d / f"{name}.yaml"
    if not p.is_file():
        known = sorted(q.stem for q in d.glob("*.yaml") if q.stem not in ("paper_results", "calibration", "sweeps"))
        raise ConfigError("experiment", name, f"no config {p}; known: {', '.join(known)}")
    return p


def load_paper_results(path: str | os.PathLike[str] | None = None) -> dict[str, Any]:
    """The paper's figures (``experiments/paper_results.yaml``)."""
    return _read_yaml(Path(path) if path is not None else EXPERIMENTS_DIR / "paper_results.yaml")


# ============================================================================ specs
@dataclass(frozen=True)
class TrialSpec:
    """Everything that defines one trial of an experiment (what its record is made from).

    Attributes:
        experiment: the experiment (the record's folder).
        trial: the trial's id (the record's file stem), e.g. ``trial-03``.
        kind: ``team`` (:func:`youbotsim.trial.runner.run_trial`) or ``handoff`` (one handoff
            scenario, :func:`youbotsim.skills.scenario.run_handoff`).
        blueprint: the blueprint (relative to :data:`REPO` when inside it).
        n_assembly, n_delivery: the team.
        seed: the trial's seed.
        supply: ``--supply`` values.
        fail: ``--fail`` values.
        overrides: ``--set`` pairs, in order (later ones win).
        group: the group the trial belongs to; index: its index in the group.
        max_time: simulated time limit [s] (None: the default).
        tags: free values carried into the record (e.g. a sweep's coordinates).
    """

    experiment: str
    trial: str
    kind: str = "team"
    blueprint: str = ""
    n_assembly: int = 1
    n_delivery: int = 1
    seed: int = 0
    supply: tuple[str, ...] = ()
    fail: tuple[str, ...] = ()
    overrides: tuple[tuple[str, str], ...] = ()
    group: str = ""
    index: int = 0
    max_time: float | None = None
    tags: tuple[tuple[str, Any], ...] = ()

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["supply"] = list(self.supply)
        d["fail"] = list(self.fail)
        d["overrides"] = [list(p) for p in self.overrides]
        d["tags"] = {k: v for k, v in self.tags}
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "TrialSpec":
        return cls(
            experiment=d["experiment"], trial=d["trial"], kind=d.get("kind", "team"), blueprint=d.get("blueprint", ""),
            n_assembly=int(d.get("n_assembly", 1)), n_delivery=int(d.get("n_delivery", 1)), seed=int(d.get("seed", 0)),
            supply=tuple(d.get("supply", ())), fail=tuple(d.get("fail", ())),
            overrides=tuple((str(k), str(v)) for k, v in d.get("overrides", ())),
            group=d.get("group", ""), index=int(d.get("index", 0)), max_time=d.get("max_time"),
            tags=tuple(sorted(dict(d.get("tags", {})).items())),
        )

    def tag(self, key: str, default: Any = None) -> Any:
        return dict(self.tags).get(key, default)

    def trial_config(self) -> Any:
        """The :class:`~youbotsim.trial.runner.TrialConfig` of a ``team`` spec (validated).

        Raises:
            ConfigError: a bad supply, failure or ``--set`` value.
        """
        from youbotsim.blueprint import load_blueprint
        from youbotsim.trial.runner import TrialConfig, parse_failure, parse_supply, resolve_parameters

        if self.kind == "handoff":
            handoff_parameters(self.overrides)
            return None
        bp_path = resolve_path(self.blueprint)
        blueprint = load_blueprint(bp_path)
        names = tuple(f"youbot{i}" for i in range(self.n_assembly + self.n_delivery))
        supply = tuple(r for text in self.supply for r in parse_supply(text, blueprint))
        failures = tuple(parse_failure(text, names) for text in self.fail)
        kwargs = {} if self.max_time is None else {"max_time": float(self.max_time)}
        cfg = TrialConfig(str(bp_path), self.n_assembly, self.n_delivery, self.seed, supply, failures,
                          tuple(self.overrides), **kwargs)
        resolve_parameters(cfg)
        return cfg


def trial_specs(exp: Experiment, trials: int | None = None, *, max_per_group: int | None = None) -> list[TrialSpec]:
    """The trial specs of a ``trials`` experiment.

    Args:
        exp: the experiment.
        trials: run this many trials in every group instead of the config's number.
        max_per_group: at most this many per group (validation).

    Seeds: trial i of group k gets ``exp.seed + 1000 k + i``, so ``--trials 2`` runs the
    first two trials of each group with the same seeds as the full run and reuses their records.
    """
    if exp.kind != "trials":
        raise ConfigError(exp.file, "kind", f"experiment {exp.name!r} has no trials of its own (kind {exp.kind!r})")
    if trials is not None and trials < 1:
        raise ConfigError("--trials", None, f"must be >= 1, got {trials}")
    specs = []
    for k, g in enumerate(exp.groups):
        n = g.trials if trials is None else trials
        if max_per_group is not None:
            n = min(n, max_per_group)
        for i in range(n):
            specs.append(TrialSpec(
                experiment=exp.name, trial=f"{g.name}-{i:02d}", kind="team", blueprint=exp.blueprint,
                n_assembly=exp.n_assembly, n_delivery=exp.n_delivery, seed=exp.seed + GROUP_SEED_STRIDE * k + i,
                supply=g.supply, fail=g.fail, overrides=exp.overrides + g.overrides, group=g.name, index=i,
                max_time=exp.max_time,
            ))
    return specs


# ============================================================================ records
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


def load_records(records_dir: str | os.PathLike[str], experiment: str,
                 specs: Sequence[TrialSpec] | None = None) -> list[dict[str, Any]]:
    """The records of ``experiment`` (each with its ``spec``), sorted by group and index.

    Args:
        specs: if given, only the records of these specs, made from the same spec.
    """
    folder = Path(records_dir) / experiment
    out = []
    if specs is not None:
        for s in specs:
            rec = read_record(record_path(records_dir, s))
            if rec is not None and rec.get("spec") == json_roundtrip(s.to_dict()):
                out.append(rec)
    elif folder.is_dir():
        for f in sorted(folder.glob("*.json")):
            rec = read_record(f)
            if rec is not None and isinstance(rec.get("spec"), dict):
                out.append(rec)
    out.sort(key=lambda r: (r["spec"].get("group", ""), r["spec"].get("index", 0), r["spec"].get("trial", "")))
    return out


def json_roundtrip(data: Any) -> Any:
    """``data`` as it reads back from a record file (tuples -> lists, NaN -> None)."""
    from youbotsim.trial.record import to_jsonable

    return json.loads(json.dumps(to_jsonable(data)))


def is_done(records_dir: str | os.PathLike[str], spec: TrialSpec) -> bool:
    """A record exists for ``spec`` and was made from the same spec."""
    rec = read_record(record_path(records_dir, spec))
    return rec is not None and rec.get("spec") == json_roundtrip(spec.to_dict())


# ============================================================================ trial functions
def run_spec(spec: TrialSpec) -> dict[str, Any]:
    """Run one spec on the physics and return its record (the default trial function)."""
    if spec.kind == "handoff":
        return run_handoff_spec(spec)
    from youbotsim.trial.runner import run_trial

    return dict(run_trial(spec.trial_config(), None))


def handoff_parameters(overrides: Sequence[tuple[str, str]]) -> tuple[Any, Any, Any]:
    """``(giver's skill params, world config, receiver's skill params)`` of an isolated
    handoff from ``--set`` pairs: the giver is a delivery robot, the receiver an assembly
    robot, so ``delivery.X`` / ``assembly.X`` (e.g. the calibration's) apply to each.

    Raises:
        ConfigError: an unknown name or a bad value (the message names the key).
    """
    from youbotsim.skills.params import apply_overrides
    from youbotsim.trial.runner import ROLE_PREFIXES, TrialConfig, role_params

    plain = {k: v for k, v in overrides if not k.startswith(ROLE_PREFIXES)}
    params, world_config = apply_overrides(plain)
    roles = role_params(TrialConfig("handoff", overrides=tuple(overrides)), params)
    return roles.get("delivery", params), world_config, roles.get("assembly", params)


def run_handoff_spec(spec: TrialSpec) -> dict[str, Any]:
    """One handoff scenario trial (:func:`~youbotsim.skills.scenario.run_handoff`) as a record."""
    from youbotsim.skills.scenario import run_handoff

    params, world_config, receiver = handoff_parameters(spec.overrides)
    res = run_handoff(spec.seed, params, world_config, receiver_params=receiver)
    return {
        "schema": HANDOFF_SCHEMA,
        "seed": spec.seed,
        "success": bool(res.success),
        "failure": res.reason,
        "runtime_s": res.sim_time,
        "handoff_duration_s": res.handoff_duration,
        "pose_error_m": res.pose_error,
        "yaw_error_rad": res.yaw_error,
        "offers": res.offers,
        "attempts": res.attempts,
        "retargets": res.retargets,
        "giver_reason": res.giver_reason,
        "receiver_reason": res.receiver_reason,
        "handoffs": {"attempts": 1, "successes": int(bool(res.success)), "list": []},
        "wall": {"wall_time_s": res.wall_time},
    }


def _execute(spec: TrialSpec, trial_fn: TrialFn) -> dict[str, Any]:
    """Run ``trial_fn(spec)``; an exception becomes a crash record. Adds ``spec``."""
    from youbotsim.trial.record import to_jsonable

    t0 = time.perf_counter()
    try:
        rec = to_jsonable(dict(trial_fn(spec)))
    except Exception as exc:  # noqa: BLE001 - a crash of one trial must not end the experiment
        rec = crash_record(spec, f"{type(exc).__name__}: {exc}", traceback.format_exc(), time.perf_counter() - t0)
    rec["spec"] = json_roundtrip(spec.to_dict())
    return rec


def _child(spec: TrialSpec, trial_fn: TrialFn, conn: Any) -> None:
    """Worker process body: run one trial, send its record, exit."""
    try:
        rec = _execute(spec, trial_fn)
        conn.send(rec)
    except KeyboardInterrupt:
        pass
    finally:
        conn.close()


# ============================================================================ runner
@dataclass
class RunSummary:
    """What :func:`run_trials` did.

    Attributes:
        ran: trial ids run now; skipped: trial ids whose record was reused;
        crashed: trial ids that crashed; failed: trial ids that ended as failures (crashes too);
        wall_time: wall-clock time of the run [s].
    """

    ran: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    crashed: list[str] = field(default_factory=list)
    failed: list[str] = field(default_factory=list)
    wall_time: float = 0.0


def code_version() -> dict[str, Any]:
    """The git commit of :data:`REPO` and whether the working tree differs from it (records
    carry it as ``provenance``: they are keyed by spec, not by code)."""
    import subprocess

    def git(*args: str) -> str | None:
        try:
            r = subprocess.run(["git", "-C", str(REPO), *args], capture_output=True, text=True, timeout=10)
        except (OSError, subprocess.SubprocessError):
            return None
        return r.stdout.strip() if r.returncode == 0 else None

    commit = git("rev-parse", "--short", "HEAD")
    status = git("status", "--porcelain", "--untracked-files=no", "--", "src", "models", "blueprints")
    return {"commit": commit, "modified": None if status is None else bool(status)}


def default_jobs() -> int:
    """All cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def run_trials(
    specs: Sequence[TrialSpec],
    records_dir: str | os.PathLike[str],
    *,
    jobs: int | None = None,
    trial_fn: TrialFn | None = None,
    executor: str = "local",
    ray_address: str | None = None,
    progress: bool = True,
    desc: str = "trials",
    force: bool = False,
) -> RunSummary:
    """Run the specs that have no record yet; write each record as it finishes.

    Args:
        specs: the trials (ids must be unique per experiment).
        records_dir: records go to ``records_dir/<experiment>/<trial>.json``.
        jobs: worker processes (default: all cores); ignored by Ray.
        trial_fn: spec -> record (default :func:`run_spec`, the physics); must be picklable
            (a module-level function).
        executor: ``local`` (a pool of forked processes) or ``ray``.
        ray_address: passed to ``ray.init(address=...)`` (None: start a local Ray).
        progress: show a tqdm progress bar (on stderr).
        desc: the bar's label.
        force: run every spec again, even those with a record.

    Raises:
        ConfigError: bad arguments, duplicate trial ids, Ray not installed.
    """
    t0 = time.perf_counter()
    fn = trial_fn or run_spec
    if jobs is not None and (not isinstance(jobs, int) or jobs < 1):
        raise ConfigError("--jobs", None, f"must be an integer >= 1, got {jobs!r}")
    if executor not in ("local", "ray"):
        raise ConfigError("--executor", None, f"must be local or ray, got {executor!r}")
    ids = [(s.experiment, s.trial) for s in specs]
    if len(set(ids)) != len(ids):
        dup = next(i for i in ids if ids.count(i) > 1)
        raise ConfigError("experiment", dup[0], f"trial id {dup[1]!r} appears twice")
    summary = RunSummary()
    todo = []
    for s in specs:
        if not force and is_done(records_dir, s):
            summary.skipped.append(f"{s.experiment}/{s.trial}")
        else:
            todo.append(s)
    if todo:
        from tqdm import tqdm

        tqdm.monitor_interval = 0  # no monitor thread: the workers are forked
        bar = tqdm(total=len(todo), desc=desc, unit="trial", disable=not progress, dynamic_ncols=True)
        try:
            provenance = code_version()

            def done(spec: TrialSpec, rec: dict[str, Any]) -> None:
                rec.setdefault("provenance", provenance)
                write_json_atomic(record_path(records_dir, spec), rec)
                tid = f"{spec.experiment}/{spec.trial}"
                summary.ran.append(tid)
                if rec.get("crashed"):
                    summary.crashed.append(tid)
                    log.warning("trial %s crashed: %s", tid, rec.get("failure"))
                if not rec.get("success"):
                    summary.failed.append(tid)
                bar.update(1)
                bar.set_postfix_str(f"failed {len(summary.failed)}")

            if executor == "ray":
                _run_ray(todo, fn, done, ray_address)
            else:
                _run_local(todo, fn, done, jobs or default_jobs())
        finally:
            bar.close()
    summary.wall_time = time.perf_counter() - t0
    return summary


def _run_local(todo: Sequence[TrialSpec], fn: TrialFn, done: Callable[[TrialSpec, dict[str, Any]], None],
               jobs: int) -> None:
    """One forked process per trial, at most ``jobs`` at once."""
    from multiprocessing.connection import wait

    ctx = mp.get_context("fork")
    # the largest teams first (longest trials): a shorter tail when the pool drains
    pending = deque(sorted(todo, key=lambda s: -(s.n_assembly + s.n_delivery)))
    running: dict[Any, tuple[Any, TrialSpec, float]] = {}
    try:
        while pending or running:
            while pending and len(running) < jobs:
                spec = pending.popleft()
                r, w = ctx.Pipe(duplex=False)
                proc = ctx.Process(target=_child, args=(spec, fn, w), name=f"trial {spec.trial}", daemon=True)
                proc.start()
                w.close()
                running[r] = (proc, spec, time.perf_counter())
            for conn in wait(list(running)):
                proc, spec, t_start = running.pop(conn)
                try:
                    rec = conn.recv()
                except (EOFError, OSError):
                    rec = None
                conn.close()
                proc.join()
                if rec is None:
                    code = proc.exitcode
                    if code in (0, -signal.SIGINT, -signal.SIGTERM):
                        # interrupted (Ctrl-C reaches the workers too): no record, so a rerun does it
                        log.warning("trial %s/%s was interrupted; not recorded", spec.experiment, spec.trial)
                        continue
                    how = f"signal {-code}" if code is not None and code < 0 else f"exit code {code}"
                    rec = crash_record(spec, f"the worker process died ({how})", None, time.perf_counter() - t_start)
                    rec["spec"] = json_roundtrip(spec.to_dict())
                done(spec, rec)
    finally:
        for conn, (proc, _, _) in running.items():
            if proc.is_alive():
                proc.terminate()
            proc.join(timeout=5)
            conn.close()


def _ray_task(spec_dict: dict[str, Any], fn: TrialFn) -> dict[str, Any]:
    """A Ray task: one trial (exceptions become crash records, as in a local worker)."""
    return _execute(TrialSpec.from_dict(spec_dict), fn)


def _run_ray(todo: Sequence[TrialSpec], fn: TrialFn, done: Callable[[TrialSpec, dict[str, Any]], None],
             address: str | None) -> None:
    """The specs as Ray tasks; the driver writes the records as the tasks finish.

    Workers must see the same repository path (blueprints are resolved from it).
    """
    try:
        import ray
    except ImportError:
        raise ConfigError("--executor", "ray", "Ray is not installed (pip install 'ray[default]')") from None
    if not ray.is_initialized():
        ray.init(address=address, include_dashboard=False, log_to_driver=False)
    task = ray.remote(num_cpus=1)(_ray_task)
    futures = {task.remote(s.to_dict(), fn): s for s in todo}
    while futures:
        ready, _ = ray.wait(list(futures), num_returns=1)
        for ref in ready:
            spec = futures.pop(ref)
            try:
                rec = ray.get(ref)
            except Exception as exc:  # noqa: BLE001 - a lost worker is a crash of that trial
                rec = crash_record(spec, f"Ray task failed: {type(exc).__name__}: {exc}")
                rec["spec"] = json_roundtrip(spec.to_dict())
            done(spec, rec)


# ============================================================================ helpers for tables
def robots_by_role(record: Mapping[str, Any], role: str) -> list[dict[str, Any]]:
    """The record's robots of ``role`` in name order (``youbot0`` first)."""
    rs = [r for r in record.get("robots", []) if r.get("role") == role]
    return sorted(rs, key=lambda r: (len(r["name"]), r["name"]))


def completed(record: Mapping[str, Any]) -> bool:
    """Every part was placed (the runtime is then the time of the last placement)."""
    parts = record.get("parts") or []
    return bool(parts) and all(p.get("placed_at") is not None for p in parts)


def specs_for(names: Iterable[str], trials: int | None = None,
              folder: str | os.PathLike[str] | None = None) -> list[TrialSpec]:
    """The specs of the named experiments (aggregates and charts expand to their sources)."""
    out: list[TrialSpec] = []
    seen: set[tuple[str, str]] = set()

    def add(specs: Iterable[TrialSpec]) -> None:
        for s in specs:
            if (s.experiment, s.trial) not in seen:
                seen.add((s.experiment, s.trial))
                out.append(s)

    for name in names:
        exp = load_experiment(experiment_path(name, folder))
        if exp.kind == "trials":
            add(trial_specs(exp, trials))
        elif exp.kind == "aggregate":
            add(specs_for(exp.of, trials, folder))
        else:
            src = load_experiment(experiment_path(exp.of[0], folder))
            specs = trial_specs(src)
            if exp.trial >= len(specs):
                raise ConfigError(exp.file, "trial", f"{exp.of[0]} has only {len(specs)} trials, got index {exp.trial}")
            add([specs[exp.trial]])
    return out
