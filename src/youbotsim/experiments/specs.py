"""Trial specs: everything that defines one trial of an experiment, and their seeds."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Mapping

from youbotsim.errors import ConfigError
from youbotsim.experiments.handoff import handoff_parameters
from youbotsim.experiments.paths import resolve_path

if TYPE_CHECKING:
    from youbotsim.experiments.config import Experiment

#: seeds of group k start at seed + GROUP_SEED_STRIDE * k
GROUP_SEED_STRIDE = 1000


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
        """The spec as JSON-ready data (the ``spec`` of its record)."""
        d = dataclasses.asdict(self)
        d["supply"] = list(self.supply)
        d["fail"] = list(self.fail)
        d["overrides"] = [list(p) for p in self.overrides]
        d["tags"] = {k: v for k, v in self.tags}
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "TrialSpec":
        """The spec :meth:`to_dict` wrote."""
        return cls(
            experiment=d["experiment"], trial=d["trial"], kind=d.get("kind", "team"), blueprint=d.get("blueprint", ""),
            n_assembly=int(d.get("n_assembly", 1)), n_delivery=int(d.get("n_delivery", 1)), seed=int(d.get("seed", 0)),
            supply=tuple(d.get("supply", ())), fail=tuple(d.get("fail", ())),
            overrides=tuple((str(k), str(v)) for k, v in d.get("overrides", ())),
            group=d.get("group", ""), index=int(d.get("index", 0)), max_time=d.get("max_time"),
            tags=tuple(sorted(dict(d.get("tags", {})).items())),
        )

    def tag(self, key: str, default: Any = None) -> Any:
        """The value of tag ``key`` (``default`` if absent)."""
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


__all__ = ["GROUP_SEED_STRIDE", "TrialSpec", "trial_specs"]
