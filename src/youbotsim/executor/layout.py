"""Where the team works: the assembly robots' homes and handoff cells, the delivery robots'
waiting poses (:class:`TeamLayout`), taken from the site plan (:func:`~youbotsim.site.plan.plan_site`:
each assembly robot's home near its cell's centroid, clear of the placement stations, facing
outward, its handoff cell in front of it so the delivery robots hand parts over outside the
build area, and one waiting pose per delivery robot behind the cell's giver station).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

from youbotsim.blueprint import Blueprint
from youbotsim.motion.planar import Pose2, wrap_angle
from youbotsim.site.plan import WAIT_BACK, SitePlan, plan_site
from youbotsim.site.reach import ReachRobot
from youbotsim.skills.base import RobotContext
from youbotsim.skills.handoff import HandoffCell, cell_facing

#: a base pose in the world frame: x [m], y [m], yaw [rad]
BasePose = Pose2

__all__ = ["WAIT_BACK", "BasePose", "TeamLayout", "layout_of", "plan_layout"]


@dataclass(frozen=True)
class TeamLayout:
    """Where the team works (fixed at deployment; every robot is told the same layout).

    Attributes:
        homes: assembly robot -> home base pose (x [m], y [m], yaw [rad]) = the receiver
            station of its cell.
        cells: assembly robot -> its handoff cell.
        waits: (delivery robot, assembly robot) -> the delivery robot's waiting pose there.
    """

    homes: Mapping[str, BasePose]
    cells: Mapping[str, HandoffCell]
    waits: Mapping[tuple[str, str], BasePose]

    def turned_cells(self, receiver: str, ctx: RobotContext) -> list[HandoffCell]:
        """``receiver``'s cell and the same cell turned by +90 and -90 deg about the
        receiver's home, in that order (``ctx``: any robot's context, for the geometry)."""
        cell = self.cells[receiver]
        home = self.homes[receiver]
        heading = wrap_angle(cell.axis_yaw + math.pi)  # the receiver's heading at its home
        return [cell] + [cell_facing(home[:2], heading + d, ctx) for d in (0.5 * math.pi, -0.5 * math.pi)]


def layout_of(site: SitePlan) -> TeamLayout:
    """The team layout of a site plan."""
    homes = {a: (float(h[0]), float(h[1]), wrap_angle(float(h[2]))) for a, h in site.homes.items()}
    return TeamLayout(homes=homes, cells=dict(site.cells), waits=dict(site.waits))


def plan_layout(team: Any, blueprint: Blueprint, ctx: RobotContext,
                cache_center: Sequence[float] | None = None) -> TeamLayout:
    """The layout the site plan gives ``team`` (an :class:`~youbotsim.team.agents.Team`) for
    ``blueprint``, with ``ctx``'s arm and parameters and the cache at ``cache_center`` (x, y)
    [m] (default: where the plan puts it)."""
    base = ReachRobot.default(ctx.params)
    robot = ReachRobot(ctx.ik, ctx.params, base.base_half, base.radius)
    return layout_of(plan_site(blueprint, team.assembly, team.delivery, robot, cache_center=cache_center))
