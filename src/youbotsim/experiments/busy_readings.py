"""Other readings of "busy" than the one the tables use, from a trial record alone (issue #12
point 4: what the paper's utilizations could have counted).

The tables count a robot busy while one of its activities runs, less the waiting steps inside
it (:data:`youbotsim.executor.records.WAIT_PHASES`); a delivery robot holding a part with no
activity running is idle. This module splits each robot's runtime of a finished record into

- ``busy``: what the tables count (the record's ``busy_s``);
- ``waits``: the waiting steps inside activities (``wait_s`` of the activity log);
- ``at_cell``: idle with a part in hand after its travel to an assembly robot's cell ended and
  before the next activity (the handoff) started: the delivery robot at the cell, part in
  hand, waiting for the receiver (the paper's giver broadcasts the part's location on arrival,
  Section VI-C);
- ``holding``: idle with a part in hand anywhere else (a fetched part with no slot yet);
- ``empty``: idle with nothing in hand;

and ``tail``, the idle time after the robot's last activity ended (a part of ``empty`` or
``holding``, not a field of the sum): a reading that stops a robot's log at its last task
(:meth:`RobotTime.share_to_last_task`) leaves it out of the denominator.

so that a reading "busy plus some of these" can be checked on every table at once (Table I
must not be broken by a reading that mends Tables II and III). Nothing here changes a record
or the tables' figures.
"""

from __future__ import annotations

import math

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

__all__ = ["PAPER_GROUPS", "READINGS", "TO_LAST_TASK", "RobotTime", "robot_times", "side_run_table", "utilization"]


@dataclass(frozen=True)
class RobotTime:
    """How one robot spent a trial's runtime [s] (the fields add up to ``runtime``)."""

    robot: str
    role: str
    runtime: float
    busy: float
    waits: float
    at_cell: float
    holding: float
    empty: float
    tail: float = 0.0

    def share_to_last_task(self) -> float:
        """The tables' busy share [%] of the runtime less the idle ``tail`` after the last activity."""
        span = self.runtime - self.tail
        return 100.0 * self.busy / span if span > 0 else 0.0

    def share(self, *parts: str) -> float:
        """The share [%] of the runtime in ``busy`` plus the named other fields."""
        s = self.busy + sum(getattr(self, p) for p in parts)
        return 100.0 * s / self.runtime if self.runtime > 0 else 0.0


#: readings of "busy": name -> the fields added to the tables' ``busy``
READINGS: dict[str, tuple[str, ...]] = {
    "as counted": (),
    "+ waits in activities": ("waits",),
    "+ at the cell, part in hand": ("at_cell",),
    "+ at the cell + waits": ("at_cell", "waits"),
    "+ any holding": ("at_cell", "holding"),
}


def _idle_kind(delivery: bool, holding: bool, prev_kind: str) -> str:
    """Where a robot's idle stretch goes: a delivery robot holding a part after travelling to
    an assembly robot waits ``at_cell``, one holding it elsewhere is ``holding``, the rest
    ``empty``."""
    if delivery and holding:
        return "at_cell" if prev_kind in ("travel:assembly", "travel:aside") else "holding"
    return "empty"


def _holds_after(kind: str, ok: bool | None, holding: bool) -> bool:
    """Whether a delivery robot holds a part after an activity of ``kind`` ended with ``ok``."""
    if kind == "fetch":
        return bool(ok) or holding
    if kind in ("handoff:give", "return"):
        return holding and not ok
    return holding


def robot_times(record: Mapping[str, Any]) -> list[RobotTime]:
    """Split every robot's runtime of ``record`` (a ``youbotsim run`` record); clipped at the
    runtime, as the tables' busy time is."""
    end = float(record["runtime_s"])
    roles = {r["name"]: r for r in record["robots"]}
    out: list[RobotTime] = []
    for name, acts in record["activity_log"].items():
        info = roles[name]
        delivery = info["role"] == "delivery"
        waits = 0.0
        holding = False
        prev_end, prev_kind = 0.0, ""
        idle = {"at_cell": 0.0, "holding": 0.0, "empty": 0.0}
        for a in sorted(acts, key=lambda a: a["t0"]):
            t0 = min(float(a["t0"]), end)
            t1 = min(float(a["t1"]) if a["t1"] is not None else end, end)
            idle[_idle_kind(delivery, holding, prev_kind)] += max(0.0, t0 - prev_end)
            waits += min(float(a.get("wait_s", 0.0)), max(0.0, t1 - t0))
            if delivery:
                holding = _holds_after(a["kind"], a.get("ok"), holding)
            prev_end, prev_kind = max(prev_end, t1), a["kind"]
        tail = max(0.0, end - prev_end)
        idle[_idle_kind(delivery, holding, prev_kind)] += tail
        at_cell, holding_s, empty = idle["at_cell"], idle["holding"], idle["empty"]
        out.append(RobotTime(name, info["role"], end, float(info["busy_s"]), waits, at_cell, holding_s, empty, tail))
    return out


#: the reading that stops each robot's log at the end of its last activity
TO_LAST_TASK = "busy until its last task"


def utilization(records: Sequence[Mapping[str, Any]], role: str, parts: Sequence[str] | str = ()) -> list[float]:
    """Per robot and trial, the share [%] of ``role``'s robots under the reading ``busy`` +
    ``parts`` (or :data:`TO_LAST_TASK`), over the records that completed."""
    vals: list[float] = []
    for rec in records:
        if not rec.get("success"):
            continue
        for t in robot_times(rec):
            if t.role == role:
                vals.append(t.share_to_last_task() if parts == TO_LAST_TASK else t.share(*parts))
    return vals


#: paper_results.yaml key and group names of each table: ours -> the paper's
PAPER_GROUPS: dict[str, tuple[str, dict[str, str]]] = {
    "table1": ("table1_square", {"trial": "trials"}),
    "table2": ("table2_tower", {"trial": "trials"}),
    "table3": ("table3_stairs", {"control": "control", "outage": "experiment"}),
}


def _paper_figures(trials: Sequence[Mapping[str, Any]]) -> dict[str, float]:
    from youbotsim.experiments.stats import parse_mss

    def pooled(key: str) -> list[float]:
        out: list[float] = []
        for t in trials:
            v = t[key]
            out.extend(v if isinstance(v, list) else [v])
        return out

    rt = [parse_mss(t["runtime"]) for t in trials]
    a, d = pooled("assembly_util"), pooled("delivery_util")
    return {"runtime": sum(rt) / len(rt), "assembly": sum(a) / len(a), "delivery": sum(d) / len(d)}


def side_run_table(table: str, groups: Mapping[str, Sequence[Mapping[str, Any]]],
                   paper: Mapping[str, Any], readings: Sequence[str] = (*READINGS, TO_LAST_TASK)) -> str:
    """A markdown table of a side run: per group, the runtime and every reading of both roles'
    utilizations, the paper's beside ours (means over the completed trials, runtime ± its 95 %
    half-width).

    Args:
        table: ``table1``, ``table2`` or ``table3`` (which of the paper's figures to compare).
        groups: group name -> its records.
        paper: the loaded ``paper_results.yaml``.
        readings: keys of :data:`READINGS` (or :data:`TO_LAST_TASK`) to list.
    """
    from youbotsim.experiments.stats import summarize

    key, names = PAPER_GROUPS[table]
    lines = ["| group | n | runtime [s] | paper [s] | vs paper | role | paper % | "
             + " | ".join(readings) + " |",
             "|---" * (7 + len(readings)) + "|"]
    for g, recs in groups.items():
        done = [r for r in recs if r.get("success")]
        figs = _paper_figures(paper[key][names.get(g, g)])
        rt = summarize([r["runtime_s"] for r in done])
        for role in ("assembly", "delivery"):
            cells = [f"{summarize(utilization(done, role, READINGS.get(k, k))).mean:.1f}" for k in readings]
            head = (f"| {g} | {len(done)}/{len(recs)} | {rt.mean:.1f}{f' ± {rt.half_width:.1f}' if math.isfinite(rt.half_width) else ''} | "
                    f"{figs['runtime']:.1f} | {100 * (rt.mean / figs['runtime'] - 1):+.1f} % |"
                    if role == "assembly" else "| | | | | |")
            lines.append(f"{head} {role} | {figs[role]:.1f} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
