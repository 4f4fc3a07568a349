"""What is scheduled to happen during a trial: supply changes and robot failures.

Supply changes are :class:`~youbotsim.scheduling.supply.SupplyEvent` objects (``--supply
TYPE:EVENT[,EVENT...]``, :func:`~youbotsim.scheduling.supply.parse_supply`). A
:class:`Failure` (``--fail ROBOT@SECONDS``) stops a robot dead at a time: its body freezes
where it is, its radio goes silent and its agent stops; the others detect it from missing
heartbeats.

:class:`SupplySchedule` and :class:`FailureSchedule` fire them on the trial's clock.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Iterable, Sequence

from youbotsim.blueprint import Blueprint
from youbotsim.errors import BlueprintError, ConfigError
from youbotsim.limits import SIM_TIME_MAX
from youbotsim.scheduling.supply import SupplyEvent, SupplyTrigger, parse_supply

__all__ = ["Failure", "FailureSchedule", "SupplyEvent", "SupplySchedule", "check_schedule", "check_supply",
           "parse_failure", "parse_supply"]

#: slack of the clock comparisons [s]
_EPS = 1e-9


@dataclass(frozen=True)
class Failure:
    """Robot ``robot`` stops dead at ``time`` [s].

    Attributes:
        robot: the robot's name (``youbot2``).
        time: when it stops [s] (>= 0).
    """

    robot: str
    time: float

    def __post_init__(self) -> None:
        if not isinstance(self.robot, str) or not self.robot:
            raise ConfigError("Failure", "robot", f"must be a robot name such as 'youbot2', got {self.robot!r}")
        t = self.time
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not (math.isfinite(t) and 0.0 <= t <= SIM_TIME_MAX):
            raise ConfigError("Failure", "time", f"must be a number of seconds from 0 to {SIM_TIME_MAX:g} (a trial's "
                                                 f"longest simulated time), got {t!r}")

    def describe(self) -> str:
        """The failure in the command-line form, ``youbot2@150``."""
        return f"{self.robot}@{self.time:g}"


def parse_failure(text: str, robot_names: Sequence[str] | None = None) -> Failure:
    """Parse ``ROBOT@SECONDS`` (``ROBOT``: a name like ``youbot2`` or an index).

    Raises:
        ConfigError: bad syntax or an unknown robot.
    """
    name, sep, when = text.partition("@")
    name = name.strip()
    try:
        t = float(when)
    except ValueError:
        t = math.nan
    if not sep or not name or not (math.isfinite(t) and 0.0 <= t <= SIM_TIME_MAX):
        raise ConfigError("--fail", text, f"expected ROBOT@SECONDS with SECONDS from 0 to {SIM_TIME_MAX:g} (a trial's "
                                          "longest simulated time), e.g. youbot3@120")
    if name.isdigit():
        name = f"youbot{int(name)}"
    if robot_names is not None and name not in robot_names:
        raise ConfigError("--fail", name, f"is not a robot of the team ({', '.join(robot_names)})")
    return Failure(name, t)


def check_schedule(blueprint: Blueprint, robot_names: Sequence[str], supply: Iterable[SupplyEvent],
                   failures: Iterable[Failure]) -> None:
    """Check the supply changes' part types against the blueprint and the failures' robots
    against the team.

    Raises:
        ConfigError: an unknown part type or robot (named).
    """
    for ev in supply:
        if ev.part_type not in blueprint.part_types:
            raise ConfigError("supply", ev.part_type,
                              f"is not a part type of the blueprint ({', '.join(blueprint.part_types)})")
    seen: dict[str, float] = {}
    for f in failures:
        if f.robot not in robot_names:
            raise ConfigError("failures", f.robot, f"is not a robot of the team ({', '.join(robot_names)})")
        if f.robot in seen:
            raise ConfigError("failures", f.robot, f"is stopped twice (at {seen[f.robot]:g} s and {f.time:g} s): "
                                                   "a stopped robot stays stopped; give one time")
        seen[f.robot] = f.time


def check_supply(blueprint: Blueprint, source: str, supply: Iterable[SupplyEvent], max_time: float,
                 n_delivery: int = 1) -> None:
    """Refuse a supply that cannot give out the structure's parts, before anything runs.

    The cache holds the blueprint's ``supply`` of each type, real parts: a type with fewer
    than the structure needs cannot be built. A supply change cannot conjure parts either,
    so its schedule is refused where it makes the rest unobtainable: a type out from time 0
    for good, out after its first placement for good while more parts of it are needed than
    the delivery robots can already hold, a return that restores nothing (the type is not
    out by then), or a return only at or after the trial's time limit.

    Raises:
        BlueprintError: a type whose supply is short (field ``supply``).
        ConfigError: a supply change that makes the structure unbuildable (named).
    """
    events = list(supply)
    counts = blueprint.type_counts()
    for t, n in counts.items():
        pt = blueprint.part_types[t]
        if n and pt.supply < n:
            short = [p.id for p in blueprint.parts if p.type == t][pt.supply]
            raise BlueprintError(source, t, "supply",
                                 f"{pt.supply} is less than the {n} parts of this type the structure needs "
                                 f"(from {short} on, none can be supplied)", kind="part type")
    for t, n in counts.items():
        evs = [e for e in events if e.part_type == t]
        if not evs or not n:
            continue
        in_time = [e for e in evs if e.restocks and (e.trigger is SupplyTrigger.FIRST_PLACED or e.time < max_time)]
        outs_at = sorted(e.time for e in evs if e.trigger is SupplyTrigger.AT_TIME and not e.restocks)
        back_at = sorted(e.time for e in in_time if e.trigger is SupplyTrigger.AT_TIME)
        back_after_out = any(e.trigger is SupplyTrigger.AFTER_OUT for e in in_time)
        first_out = any(e.trigger is SupplyTrigger.FIRST_PLACED and not e.restocks for e in evs)
        late = [e for e in evs if e.restocks and e.trigger is not SupplyTrigger.FIRST_PLACED and e.time >= max_time]
        if late and not in_time:
            raise ConfigError("supply", late[0].describe(),
                              f"comes at or after the trial's time limit ({max_time:g} s): the type stays out")
        limited_at = [e.time for e in evs if e.trigger is SupplyTrigger.AT_TIME and e.count is not None]
        for e in evs:  # a return at a time when the type cannot have run out (or been capped) yet
            if (e.trigger is SupplyTrigger.AT_TIME and e.count is None and not first_out
                    and not any(o < e.time for o in limited_at)):
                raise ConfigError("supply", e.describe(), f"restores nothing: {t} has not run out by then "
                                  "(a return must come after an out or a limit)")
        if back_after_out:
            continue
        if outs_at and outs_at[0] <= 0.0 and not back_at:
            raise ConfigError("supply", f"{t}:out@{outs_at[0]:g}",
                              f"runs {t} out from the start for good: none of its {n} parts can be supplied")
        capped = [e for e in evs if e.trigger is SupplyTrigger.AT_TIME and e.time <= 0.0 and e.count]
        if capped and capped[-1].count is not None and capped[-1].count < n and not any(
                e.time > 0.0 and (e.count is None or e.count >= n) for e in in_time
                if e.trigger is SupplyTrigger.AT_TIME):
            raise ConfigError("supply", capped[-1].describe(),
                              f"gives out {capped[-1].count} of the {n} {t} parts from the start, and never more")
        if first_out and not back_at and n > 1 + int(n_delivery):
            raise ConfigError("supply", f"{t}:out_after_first_placed",
                              f"runs {t} out for good after its first placement, with {n} parts of it to "
                              "place: add a return (e.g. return+180)")


class SupplySchedule:
    """The supply changes still to come, fired on the trial's clock.

    Args:
        events: the trial's supply changes, in the order given.
        blueprint: the structure (to tell which part types have been placed).
    """

    def __init__(self, events: Iterable[SupplyEvent], blueprint: Blueprint) -> None:
        self.pending: list[SupplyEvent] = list(events)
        self.blueprint = blueprint
        #: the changes as applied: ``{"t", "rule", "available"}``
        self.log: list[dict[str, Any]] = []
        #: part type -> when it last ran out [s]
        self.out_since: dict[str, float] = {}

    def _due(self, ev: SupplyEvent, now: float, placements: Any) -> bool:
        if ev.trigger is SupplyTrigger.AT_TIME:
            return now + _EPS >= ev.time
        if ev.trigger is SupplyTrigger.FIRST_PLACED:
            return any(self.blueprint.part(p).type == ev.part_type for p in placements)
        return ev.part_type in self.out_since and now + _EPS >= self.out_since[ev.part_type] + ev.time

    def fire(self, now: float, ex: Any) -> None:
        """Apply every change due at ``now`` [s] to the executor's cache, in order (a change
        that runs a type out may make a later ``AFTER_OUT`` change due at once)."""
        for ev in list(self.pending):
            if self._due(ev, now, ex.placements):
                self.pending.remove(ev)
                count = ex.cache.remaining(ev.part_type) if ev.count is None else ev.count
                ex.set_available(ev.part_type, count)
                if count == 0:
                    self.out_since[ev.part_type] = now
                self.log.append({"t": now, "rule": ev.describe(), "available": ex.cache.available[ev.part_type]})

    def restock_pending(self) -> bool:
        """Whether a change still to come will make parts available (the watchdog waits)."""
        return any(
            ev.restocks and (ev.trigger is SupplyTrigger.AT_TIME
                             or (ev.trigger is SupplyTrigger.AFTER_OUT and ev.part_type in self.out_since))
            for ev in self.pending
        )


class FailureSchedule:
    """The failures still to come, fired on the trial's clock (earliest first)."""

    def __init__(self, failures: Iterable[Failure]) -> None:
        self.pending: list[Failure] = sorted(failures, key=lambda f: (f.time, f.robot))
        #: robot -> when it was stopped [s]
        self.failed_at: dict[str, float] = {}

    def fire(self, now: float, ex: Any) -> None:
        """Stop every robot whose failure is due at ``now`` [s]."""
        while self.pending and self.pending[0].time <= now + _EPS:
            f = self.pending.pop(0)
            ex.kill(f.robot)
            self.failed_at[f.robot] = now
