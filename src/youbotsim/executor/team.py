"""The physics executor's names at their old address: :mod:`youbotsim.executor.layout`,
:mod:`~youbotsim.executor.cache`, :mod:`~youbotsim.executor.records`,
:mod:`~youbotsim.executor.actions` and :mod:`~youbotsim.executor.executor` re-exported."""

from youbotsim.executor.actions import (
    CACHE_BUSY_WAIT,
    PICK_BACK_OFF,
    PLACE_APPROACH,
    TOUCH_PHASES,
)
from youbotsim.executor.cache import CACHE, CROWDED, CacheKeeper
from youbotsim.executor.executor import (
    AGENT_MESSAGES,
    COST_MAP_MARGIN,
    PART_CLEARANCE,
    TeamExecutor,
)
from youbotsim.executor.layout import (
    HOME_RADIUS,
    SIDE_SPACING,
    SIDES,
    WAIT_BACK,
    WAIT_CLEAR,
    WAIT_LATERAL,
    BasePose,
    TeamLayout,
    plan_layout,
)
from youbotsim.executor.records import WAIT_PHASES, ActivityRecord, HandoffRecord, Placement

__all__ = [
    "AGENT_MESSAGES", "CACHE", "CACHE_BUSY_WAIT", "COST_MAP_MARGIN", "CROWDED", "HOME_RADIUS",
    "PART_CLEARANCE", "PICK_BACK_OFF", "PLACE_APPROACH", "SIDES", "SIDE_SPACING", "TOUCH_PHASES",
    "WAIT_BACK", "WAIT_CLEAR", "WAIT_LATERAL", "WAIT_PHASES", "ActivityRecord", "BasePose",
    "CacheKeeper", "HandoffRecord", "Placement", "TeamExecutor", "TeamLayout", "plan_layout",
]
