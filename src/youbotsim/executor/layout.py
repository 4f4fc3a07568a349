"""Where the team works: the assembly robots' homes and handoff cells, the delivery robots'
waiting poses (:func:`plan_layout`).

Up to three assembly robots work from the west, east and north sides of the build area
(:data:`SIDES`; the cache is south), matched to the directions of their cells' centroids; each
has a *home* :data:`HOME_RADIUS` from the origin, facing outward, and a handoff cell in front of
it (:func:`~youbotsim.skills.handoff.cell_facing`), so the delivery robots hand parts over
outside the build area, on the side away from the structure, and never drive through it. With
four or more, they share the west and east sides, :data:`SIDE_SPACING` apart (their homes may
then get in the way of each other's placement approaches). Each delivery robot has its own
waiting pose behind each cell's giver station, offset sideways, so a second delivery robot can
queue while the first hands over.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from youbotsim.blueprint import Blueprint
from youbotsim.motion.planar import Pose2, angle_distance, wrap_angle
from youbotsim.physics.scene import BUILD_AREA_HALF
from youbotsim.scheduling.partition import partition
from youbotsim.skills.base import RobotContext
from youbotsim.skills.handoff import HandoffCell, cell_facing
from youbotsim.team import agents as A

#: a base pose in the world frame: x [m], y [m], yaw [rad]
BasePose = Pose2

#: distance of an assembly robot's home (its base) from the build-area origin [m]: a robot
#: waiting at home must not block another's placement approach or its retreat after the
#: release (up to about 0.76 m out, e.g. the top layer's diagonal station plus
#: ``retreat_distance``) by the navigator's two radii plus margin (0.85 m)
HOME_RADIUS = 1.7

#: headings of the sides of the build area an assembly robot works from [rad], one robot per
#: side while they last: west, east, north (south is the cache's side)
SIDES = (math.pi, 0.0, 0.5 * math.pi)
#: lateral spacing of several assembly robots' homes on one side of the build area [m]
SIDE_SPACING = 1.0
#: delivery robots' waiting poses: this far behind the giver station [m] ...
WAIT_BACK = 0.75
#: ... and this far apart sideways [m]. The navigator keeps two robot radii plus its 0.05 m
#: margin (0.85 m) between robot centres, so waiting poses are about 0.95 m or more from the
#: giver station and from each other.
WAIT_LATERAL = 1.2
#: a waiting pose keeps at least this from its cell's giver station [m] (the navigator's two
#: radii plus its margin, 0.85 m, plus 0.1 m for fix noise)
WAIT_CLEAR = 0.95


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


def plan_layout(team: A.Team, blueprint: Blueprint, ctx: RobotContext, robot_radius: float) -> TeamLayout:
    """The team layout (see the module doc); deterministic in the team and the blueprint.

    Args:
        team: the roster.
        blueprint: the structure (its equal-mass partition places the robots).
        ctx: any robot's context (for the handoff geometry parameters and joint 1).
        robot_radius: plan-view radius of a robot [m].
    """
    part = partition(blueprint, team.assembly)
    locs = {a: part.task_locations.get(a) or (0.0, 0.0) for a in team.assembly}
    r_home = max(HOME_RADIUS, BUILD_AREA_HALF + robot_radius + 0.1)
    placement = _side_placement(team.assembly, locs)
    homes: dict[str, BasePose] = {}
    cells: dict[str, HandoffCell] = {}
    for a in team.assembly:
        heading, lat = placement[a]
        c, sn = math.cos(heading), math.sin(heading)
        xy = (r_home * c - lat * sn, r_home * sn + lat * c)
        cell = cell_facing(xy, heading, ctx)
        cells[a] = cell
        homes[a] = cell.receiver_station
    return TeamLayout(homes=homes, cells=cells, waits=_wait_poses(team.delivery, cells, placement))


def _side_placement(assembly: Sequence[str], locs: Mapping[str, tuple[float, float]]) -> dict[str, tuple[float, float]]:
    """Assembly robot -> (heading of its side [rad], lateral offset along the side [m]), from
    the centroids ``locs`` (x, y) [m] of the robots' cells."""
    placement: dict[str, tuple[float, float]] = {}
    n = len(assembly)
    if n <= len(SIDES):
        # one robot per side, matched to the directions of the cells' centroids
        def mismatch(a: str, heading: float) -> float:
            x, y = locs[a]
            if math.hypot(x, y) < 1e-6:
                return 0.0
            return angle_distance(math.atan2(y, x), heading)

        best = min(
            itertools.permutations(SIDES[:n]),
            key=lambda perm: (round(sum(mismatch(a, h) for a, h in zip(assembly, perm)), 9), perm),
        )
        return {a: (h, 0.0) for a, h in zip(assembly, best)}
    # several robots per side: west and east only, SIDE_SPACING apart along the side
    order = sorted(assembly, key=lambda a: (locs[a][0], locs[a][1], a))
    n_west = (n + 1) // 2
    for heading, robots in ((math.pi, order[:n_west]), (0.0, order[n_west:])):
        robots = sorted(robots, key=lambda a: (locs[a][1], locs[a][0], a))
        m = len(robots)
        for k, a in enumerate(robots):
            y = (k - 0.5 * (m - 1)) * SIDE_SPACING
            placement[a] = (heading, y if heading == 0.0 else -y)
    return placement


def _wait_poses(
    delivery: Sequence[str],
    cells: Mapping[str, HandoffCell],
    placement: Mapping[str, tuple[float, float]],
) -> dict[tuple[str, str], BasePose]:
    """(delivery robot, assembly robot) -> the delivery robot's waiting pose at that robot's
    cell: behind the giver station, spread sideways (see the module doc)."""
    waits: dict[tuple[str, str], BasePose] = {}
    n_del = len(delivery)
    for a, cell in cells.items():
        gx, gy, gyaw = cell.giver_station
        u = np.array([math.cos(gyaw), math.sin(gyaw)])  # giver -> receiver
        v = np.array([-u[1], u[0]])
        heading, lat = placement[a]
        w = np.array([-math.sin(heading), math.cos(heading)])  # along the side
        for j, d in enumerate(delivery):
            if n_del == 1 and abs(lat) < 1e-9:
                back, off = 0.0, 0.0
            elif abs(lat) < 1e-9:
                off = (j - 0.5 * (n_del - 1)) * WAIT_LATERAL
                # the middle one of an odd number queues straight behind the station: far
                # enough back to keep the navigator's clearance from a giver there
                back = max(WAIT_BACK, math.sqrt(max(0.0, WAIT_CLEAR ** 2 - off ** 2)))
            else:  # a cell off the side's centre line: queue outward, away from the other cells
                back = WAIT_BACK
                off = math.copysign(1.0, lat) * (0.5 + j) * WAIT_LATERAL * float(np.dot(v, w))
            p = np.array([gx, gy]) - back * u + off * v
            waits[(d, a)] = (float(p[0]), float(p[1]), float(gyaw))
    return waits
