"""What the executor records for the metrics: activity intervals, handoff attempts, placements.

Utilization. A robot is busy while an activity runs, except while a receiver waits for the
giver's first offer (the giver is still on its way): that is waiting, as the paper counts it
(:data:`WAIT_PHASES`, :func:`waiting_time`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Sequence

if TYPE_CHECKING:
    from youbotsim.skills.base import Skill

#: one step of a skill chain: (label, t0 [s], t1 [s], status)
PhaseEntry = tuple[str, float, float, str]

#: skill-chain steps that are waiting for another robot, not work
WAIT_PHASES = ("wait_offer", "wait_station", "wait_cache")


@dataclass
class ActivityRecord:
    """One activity interval of one robot (for the activity log)."""

    robot: str
    t0: float
    t1: float | None
    kind: str
    detail: str
    ok: bool | None = None
    reason: str | None = None
    wait: float = 0.0  #: seconds of the interval spent waiting for another robot
    phases: list[PhaseEntry] = field(default_factory=list)


@dataclass
class HandoffRecord:
    """One handoff attempt: both sides' beliefs and the ground truth."""

    giver: str
    receiver: str
    part: str
    t0: float
    t1: float | None = None
    giver_ok: bool | None = None
    giver_reason: str | None = None
    receiver_ok: bool | None = None
    receiver_reason: str | None = None
    success: bool | None = None  #: ground truth at the receiver's end
    truth_reason: str | None = None
    attempts: int = 0
    retargets: int = 0
    #: the part was handed over on the floor (a cube, too small for two grippers), not in the air
    on_floor: bool | None = None


@dataclass
class Placement:
    """A part the team believes it placed."""

    part: str
    robot: str
    body: str
    t: float
    error_at_place: tuple[float, float]


def phase_log_of(skill: Skill | None) -> list[PhaseEntry]:
    """The (label, t0, t1, status) steps a skill ran so far."""
    return skill.phase_log() if skill is not None else []


def waiting_time(log: Sequence[PhaseEntry]) -> float:
    """Seconds of a skill chain's log spent waiting for another robot [s]."""
    return sum(t1 - t0 for (label, t0, t1, _) in log if label in WAIT_PHASES)
