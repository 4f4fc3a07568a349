"""Experiment configs: the YAML files of ``experiments/``, loaded and validated.

An experiment is a small YAML file in ``experiments/`` (format below). :func:`load_experiment`
validates it (errors are :class:`~youbotsim.errors.ConfigError` naming the file and the
field); :func:`~youbotsim.experiments.specs.trial_specs` expands it into trial specs, one per
trial, each with its own seed; :func:`specs_for` does so for experiments named on the command
line.

Config format (``kind: trials``, the default)::

    name: table1                      # = the file's stem
    title: "Table I: ..."             # free text
    paper: table1_square              # key in experiments/paper_results.yaml
    blueprint: ../blueprints/square.yaml   # relative to the config file
    team: {assembly: 1, delivery: 1}
    calibration: calibration.yaml     # optional: the parameters fitted on Table I (below)
    set: {}                           # optional: more `--set` pairs (win over calibration)
    seed: 100                         # trial i of group k gets seed + 1000 k + i
    max_time: 1800                    # optional: simulated time limit per trial [s]
    report: outage_sweep              # optional: a control group against each other group
    groups:                           # one or more groups of trials
      - {name: trial, trials: 10}
      - {name: outage, trials: 3, supply: ["red_cube:out_after_first_placed,return+180"],
         fail: ["youbot1@120"], set: {...}}

A calibration file holds either one ``set:`` mapping, applied to every trial, or one
calibration per delivery protocol (``agent.delivery``), each fitted on Table I on its own::

    fitted_on: table1
    default: fetch_first              # the protocol used unless one is asked for
    protocols:
      fetch_first: {set: {...}}
      on_demand: {set: {...}}

An experiment then runs with the protocol named by its top-level ``set: {agent.delivery: P}``,
else the one asked for (``youbotsim reproduce --protocol P``), else the file's ``default``, and
with that protocol's ``set`` pairs, ``agent.delivery=P`` first (:func:`load_calibration`).

``kind: aggregate`` (``of: [table1, ...]``) runs nothing of its own: it is derived from the
other experiments' records (the handoffs of Section X). ``kind: activity_chart`` (``of:
table1``, ``trial: 3``) draws the activity of one trial of another experiment (Fig. 6).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

import yaml

from youbotsim.errors import ConfigError
from youbotsim.experiments.paths import EXPERIMENTS_DIR, repo_relative
from youbotsim.experiments.specs import TrialSpec, trial_specs

#: the reproductions ``youbotsim reproduce`` knows, in the order ``all`` runs them
REPRODUCTIONS = ("table1", "table2", "table3", "handoffs", "fig6")
KINDS = ("trials", "aggregate", "activity_chart")
#: values of a ``trials`` config's ``report`` key ("": by the groups' shape)
REPORTS = ("", "outage_sweep")
#: the ``--set`` name of the delivery protocol, the key of a per-protocol calibration
PROTOCOL_KEY = "agent.delivery"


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
        protocol: the delivery protocol (``agent.delivery``) the trials set, with its
            calibration where the file has one per protocol (None: not set, the agents' default).
        groups: the groups of trials.
        max_time: simulated time limit per trial [s] (None: the trial's default).
        of: the experiments an aggregate or chart is derived from.
        trial: index of the charted trial (``activity_chart``).
        report: how its table is derived (``trials``): ``""`` by its shape (two groups: Table
            III's control against outage, else a team table), ``outage_sweep``: a ``control``
            group against each other group (:mod:`youbotsim.experiments.outage`).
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
    protocol: str | None = None
    groups: tuple[Group, ...] = ()
    max_time: float | None = None
    of: tuple[str, ...] = ()
    trial: int = 0
    report: str = ""

    def total_trials(self) -> int:
        """The number of trials over all groups."""
        return sum(g.trials for g in self.groups)


def read_yaml(path: Path) -> dict[str, Any]:
    """The mapping in the YAML file ``path``.

    Raises:
        ConfigError: unreadable, not YAML, or not a mapping.
    """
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
    """``v`` checked to be an integer >= ``lo`` (``src``, ``key``: for the error)."""
    if not isinstance(v, int) or isinstance(v, bool) or v < lo:
        raise ConfigError(src, key, f"must be an integer >= {lo}, got {v!r}")
    return v


def _str_list(src: str, key: str, v: Any) -> tuple[str, ...]:
    """A string or a list of non-empty strings, stripped (None: empty)."""
    if v is None:
        return ()
    if isinstance(v, str):
        v = [v]
    if not isinstance(v, list) or not all(isinstance(x, str) and x.strip() for x in v):
        raise ConfigError(src, key, f"must be a list of strings, got {v!r}")
    return tuple(x.strip() for x in v)


def _set_pairs(src: str, key: str, v: Any) -> tuple[tuple[str, str], ...]:
    """A ``name: value`` mapping as ``--set`` pairs of strings (booleans as ``true``/``false``)."""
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


_TOP_KEYS = {
    "trials": {"name", "title", "paper", "blueprint", "team", "calibration", "set", "seed", "max_time", "groups", "kind",
               "report"},
    "aggregate": {"name", "title", "paper", "kind", "of"},
    "activity_chart": {"name", "title", "paper", "kind", "of", "trial"},
}


def load_experiment(path: str | os.PathLike[str], *, validate_parameters: bool = True,
                    protocol: str | None = None) -> Experiment:
    """Load and validate one experiment config.

    Args:
        path: the YAML file.
        validate_parameters: also check every ``set`` pair, supply and failure against the
            skill parameters and the blueprint (imports the trial machinery, no MuJoCo).
        protocol: the delivery protocol whose calibration to apply (None: the one the config
            sets, else the calibration file's ``default``).

    Raises:
        ConfigError: naming the file and the field at fault.
    """
    p = Path(path)
    src = str(p)
    data = read_yaml(p)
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
        return _derived_experiment(src, data, name, kind, title, paper)
    exp = _trials_experiment(p, data, name, title, paper, protocol)
    if validate_parameters:
        for spec in trial_specs(exp, max_per_group=1):
            try:
                spec.trial_config()
            except ConfigError as exc:
                raise ConfigError(src, exc.key, f"({exc.source}) {exc.message}") from None
    return exp


def _derived_experiment(src: str, data: dict[str, Any], name: str, kind: str, title: str,
                        paper: str | None) -> Experiment:
    """An ``aggregate`` or ``activity_chart`` experiment (``of`` and ``trial`` checked)."""
    of = _str_list(src, "of", data.get("of"))
    if not of:
        raise ConfigError(src, "of", "must name at least one experiment")
    trial = 0
    if kind == "activity_chart":
        if len(of) != 1:
            raise ConfigError(src, "of", f"must name exactly one experiment, got {list(of)}")
        trial = _int(src, "trial", data.get("trial", 0), 0)
    return Experiment(name=name, file=src, kind=kind, title=title, paper=paper, of=of, trial=trial)


def _trials_experiment(p: Path, data: dict[str, Any], name: str, title: str, paper: str | None,
                       protocol: str | None = None) -> Experiment:
    """A ``trials`` experiment: blueprint, team, seed, time limit, overrides and groups checked."""
    src = str(p)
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
    own = _set_pairs(src, "set", data.get("set"))
    asked = dict(own).get(PROTOCOL_KEY)
    if asked is not None:
        _check_protocol(src, asked, f"set.{PROTOCOL_KEY}")
        if protocol is not None and asked != protocol:
            raise ConfigError(src, f"set.{PROTOCOL_KEY}", f"is {asked!r}, but the protocol {protocol!r} was asked for")
    elif protocol is not None:
        _check_protocol("--protocol", protocol)
        asked = protocol
    groups = _groups(src, data.get("groups", [{"name": "trial", "trials": 1}]))
    calibration = data.get("calibration")
    if calibration is not None:
        if not isinstance(calibration, str):
            raise ConfigError(src, "calibration", f"must be the path of a calibration file, got {calibration!r}")
        cal_path = (p.parent / calibration).resolve()
        overrides = load_calibration(cal_path, asked)
        calibration = repo_relative(cal_path)
        if calibration_protocols(cal_path)[1]:
            for i, g in enumerate(groups):
                if PROTOCOL_KEY in dict(g.overrides):
                    raise ConfigError(src, f"groups[{i}].set.{PROTOCOL_KEY}",
                                      f"the calibration {calibration} is per protocol: set the protocol for the "
                                      "whole experiment (top-level set) so its calibration matches")
    elif asked is not None:
        overrides = ((PROTOCOL_KEY, asked),)
    overrides = overrides + tuple(kv for kv in own if kv[0] != PROTOCOL_KEY or PROTOCOL_KEY not in dict(overrides))
    used = dict(overrides).get(PROTOCOL_KEY)
    report = data.get("report", "")
    if report not in REPORTS:
        raise ConfigError(src, "report", f"must be one of {', '.join(repr(r) for r in REPORTS)}, got {report!r}")
    if report == "outage_sweep" and ("control" not in [g.name for g in groups] or len(groups) < 2):
        raise ConfigError(src, "groups", "an outage_sweep needs a group named 'control' and at least one other")
    return Experiment(name=name, file=src, kind="trials", title=title, paper=paper, blueprint=repo_relative(bp_path),
                      n_assembly=n_a, n_delivery=n_d, seed=seed, overrides=overrides, calibration=calibration,
                      protocol=used, groups=groups, max_time=None if max_time is None else float(max_time), report=report)


def _groups(src: str, groups_raw: Any) -> tuple[Group, ...]:
    """The ``groups:`` list of a config, checked."""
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
    return tuple(groups)


def load_calibration(path: str | os.PathLike[str], protocol: str | None = None) -> tuple[tuple[str, str], ...]:
    """The ``set:`` pairs of a calibration file (the parameters fitted on Table I).

    Args:
        path: the file (format: the module doc).
        protocol: for a file with one calibration per delivery protocol, the protocol's
            (None: the file's ``default``); the pairs then start with ``agent.delivery=P``.
            For a file with one ``set:``, ``agent.delivery=P`` is put first when given.

    Raises:
        ConfigError: naming the file and the field.
    """
    p = Path(path)
    return _calibration_pairs(str(p), read_yaml(p), protocol)


def _calibration_pairs(src: str, data: dict[str, Any], protocol: str | None) -> tuple[tuple[str, str], ...]:
    """:func:`load_calibration` of the file ``src`` read as ``data``."""
    bad = sorted(set(data) - {"set", "fitted_on", "notes", "default", "protocols"})
    if bad:
        raise ConfigError(src, bad[0], "unknown key; known: set, fitted_on, notes, default, protocols")
    if "protocols" not in data:
        if "default" in data:
            raise ConfigError(src, "default", "names a protocol of 'protocols:', which this file has not")
        pairs = _set_pairs(src, "set", data.get("set"))
        _check_pairs(src, "set", pairs)
        if protocol is None:
            return pairs
        _check_protocol("protocol", protocol)
        return ((PROTOCOL_KEY, protocol),) + tuple(kv for kv in pairs if kv[0] != PROTOCOL_KEY)
    if "set" in data:
        raise ConfigError(src, "set", "use either one 'set:' or one calibration per protocol ('protocols:'), not both")
    sections = data["protocols"]
    if not isinstance(sections, dict) or not sections:
        raise ConfigError(src, "protocols", f"must map delivery protocols to {{set: ...}}, got {sections!r}")
    fitted: dict[str, tuple[tuple[str, str], ...]] = {}
    for name, sec in sections.items():
        _check_protocol(src, name, f"protocols.{name}")
        if not isinstance(sec, dict):
            raise ConfigError(src, f"protocols.{name}", f"must be a mapping with 'set:', got {sec!r}")
        extra = sorted(set(sec) - {"set", "notes"})
        if extra:
            raise ConfigError(src, f"protocols.{name}.{extra[0]}", "unknown key; known: set, notes")
        pairs = _set_pairs(src, f"protocols.{name}.set", sec.get("set"))
        if PROTOCOL_KEY in dict(pairs):
            raise ConfigError(src, f"protocols.{name}.set.{PROTOCOL_KEY}", "is given by the section's name")
        _check_pairs(src, f"protocols.{name}.set", ((PROTOCOL_KEY, name),) + pairs)
        fitted[name] = pairs
    default = data.get("default")
    if default not in fitted:
        raise ConfigError(src, "default", f"must be one of the fitted protocols {', '.join(fitted)}, got {default!r}")
    chosen = default if protocol is None else protocol
    if chosen not in fitted:
        _check_protocol("protocol", chosen)
        raise ConfigError(src, f"protocols.{chosen}", f"no calibration fitted for this protocol; fitted: {', '.join(fitted)}")
    return ((PROTOCOL_KEY, chosen),) + fitted[chosen]


def _check_pairs(src: str, key: str, pairs: tuple[tuple[str, str], ...]) -> None:
    """The ``--set`` pairs of the calibration file ``src``'s ``key`` are parameters with good
    values: an error names this file and the field, not the experiment that applies them."""
    from youbotsim.trial.config import TrialConfig, resolve_parameters

    try:
        resolve_parameters(TrialConfig("", overrides=pairs), source=src)
    except ConfigError as exc:
        field = f"{key}.{exc.key}" if exc.key else key
        raise ConfigError(src, field, exc.message) from None


def calibration_protocols(path: str | os.PathLike[str]) -> tuple[str | None, tuple[str, ...]]:
    """(the default protocol, the fitted protocols) of a calibration file; (None, ()) for a
    file with one ``set:``.

    Raises:
        ConfigError: as :func:`load_calibration`.
    """
    data = read_yaml(Path(path))
    _calibration_pairs(str(Path(path)), data, None)  # checked as load_calibration checks it
    if "protocols" not in data:
        return None, ()
    return str(data["default"]), tuple(data["protocols"])


def _check_protocol(src: str, name: Any, key: str | None = None) -> None:
    """``name`` must be a delivery protocol (:data:`~youbotsim.team.agent.DELIVERY_MODES`)."""
    from youbotsim.team.agent import DELIVERY_MODES

    if name not in DELIVERY_MODES:
        raise ConfigError(src, key, f"must be a delivery protocol ({', '.join(DELIVERY_MODES)}), got {name!r}")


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
    return read_yaml(Path(path) if path is not None else EXPERIMENTS_DIR / "paper_results.yaml")


def specs_for(names: Iterable[str], trials: int | None = None,
              folder: str | os.PathLike[str] | None = None, protocol: str | None = None) -> list[TrialSpec]:
    """The specs of the named experiments (aggregates and charts expand to their sources),
    with ``protocol``'s calibration (None: each config's own, else the file's default)."""
    out: list[TrialSpec] = []
    seen: set[tuple[str, str]] = set()

    def add(specs: Iterable[TrialSpec]) -> None:
        for s in specs:
            if (s.experiment, s.trial) not in seen:
                seen.add((s.experiment, s.trial))
                out.append(s)

    for name in names:
        exp = load_experiment(experiment_path(name, folder), protocol=protocol)
        if exp.kind == "trials":
            add(trial_specs(exp, trials))
        elif exp.kind == "aggregate":
            add(specs_for(exp.of, trials, folder, protocol))
        else:
            src = load_experiment(experiment_path(exp.of[0], folder), protocol=protocol)
            specs = trial_specs(src)
            if exp.trial >= len(specs):
                raise ConfigError(exp.file, "trial", f"{exp.of[0]} has only {len(specs)} trials, got index {exp.trial}")
            add([specs[exp.trial]])
    return out


__all__ = [
    "Experiment",
    "Group",
    "KINDS",
    "PROTOCOL_KEY",
    "REPRODUCTIONS",
    "calibration_protocols",
    "experiment_path",
    "load_calibration",
    "load_experiment",
    "load_paper_results",
    "read_yaml",
    "specs_for",
]
