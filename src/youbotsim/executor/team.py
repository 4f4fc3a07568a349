"""The physics executor's names at their old address: :mod:`youbotsim.executor.layout`,
:mod:`~youbotsim.executor.cache`, :mod:`~youbotsim.executor.records`,
:mod:`~youbotsim.executor.actions` and :mod:`~youbotsim.executor.executor` re-exported."""

from youbotsim.executor.actions import (
    CACHE_BUSY_WAIT,
    PICK_BACK_OFF,
    PLACE_APPROACH,
    TOUCH_PHASES,
    CandidatePlacement,
)
from youbotsim.executor.cache import CACHE, CROWDED, CacheKeeper
from youbotsim.executor.executor import (
    AGENT_MESSAGES,
    COST_MAP_MARGIN,
    GIVE_UP_WAIT,
    PART_CLEARANCE,
    TeamExecutor,
)
from youbotsim.executor.layout import WAIT_BACK, BasePose, TeamLayout, layout_of
from youbotsim.executor.records import WAIT_PHASES, ActivityRecord, HandoffRecord, Placement

__all__ = [
    "AGENT_MESSAGES", "CACHE", "CACHE_BUSY_WAIT", "COST_MAP_MARGIN", "CROWDED", "GIVE_UP_WAIT",
    "PART_CLEARANCE", "PICK_BACK_OFF", "PLACE_APPROACH", "TOUCH_PHASES", "WAIT_BACK", "WAIT_PHASES",
    "ActivityRecord", "BasePose", "CacheKeeper", "CandidatePlacement", "HandoffRecord", "Placement",
    "TeamExecutor", "TeamLayout", "layout_of",
]
