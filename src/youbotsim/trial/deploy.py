"""Deployment of a trial: the reachability check and the site plan, before any physics.

A blueprint with a part no assembly robot can place is refused here
(:func:`check_deployable`: a :class:`~youbotsim.errors.BlueprintError` naming the file, the part
and the field, exit 2 on the command line), never left to stall. The site plan
(:func:`~youbotsim.site.plan.plan_site`) then gives the scene its build areas, cache centre and
start poses (:func:`scene_config`) and the executor its homes, cells and waiting poses.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

from youbotsim.blueprint import Blueprint, check_physical
from youbotsim.errors import BlueprintError, YoubotsimError
from youbotsim.physics.team_config import TeamConfig
from youbotsim.site.fingers import finger_problems, side_problems
from youbotsim.site.plan import SitePlan, plan_site
from youbotsim.site.reach import ReachRobot, check_reach
from youbotsim.skills.params import SkillParams


def check_deployable(blueprint: Blueprint, source: str, robot: ReachRobot) -> None:
    """Raise for the first part the assembly robots cannot place.

    Raises:
        BlueprintError: field ``reach_first`` when the part's stations are all blocked by parts
            that may come first, or its fingers would strike a part that may come first
            (:mod:`youbotsim.site.fingers`); ``position`` when no station reaches it, it and
            a neighbour block each other's fingers in either order, or it stands beside a
            neighbour with no room to be lowered (:func:`~youbotsim.site.fingers.side_problems`).
    """
    problems = check_reach(blueprint, robot)
    if problems:
        p = problems[0]
        field = "reach_first" if "reach_first" in p.reason else "position"
        _refuse(source, p.part_id, field, p.reason, len(problems))
    fingers = finger_problems(blueprint, robot.params)
    if fingers:
        f = fingers[0]
        _refuse(source, f.part, "position" if f.mutual else "reach_first", f.reason, len({g.part for g in fingers}))
    sides = side_problems(blueprint)
    if sides:
        _refuse(source, sides[0].part, "position", sides[0].reason, len({s.part for s in sides}))


def _refuse(source: str, part: str, field: str, reason: str, n_parts: int) -> None:
    """The first of ``n_parts`` parts that cannot be placed, as one error."""
    more = f" ({n_parts - 1} more part(s) too)" if n_parts > 1 else ""
    raise BlueprintError(source, part, field, f"cannot be placed: {reason}{more}")


#: the outcome of :func:`checked` (None: deployable) by its arguments, at most
#: :data:`_CHECKED_MAX` of them: the trial pool checks each blueprint of an experiment once
#: before it forks the trials, which then find the outcome here instead of checking again
_CHECKED: dict[tuple[Any, ...], YoubotsimError | None] = {}
_CHECKED_MAX = 64


def checked(blueprint: Blueprint, source: str, n_robots: int, assembly_params: SkillParams) -> None:
    """The checks :func:`deploy` makes before the site plan: the scene's and the gripper's
    (:func:`~youbotsim.blueprint.check_physical`) for ``n_robots`` robots, then
    :func:`check_deployable` for the youBot with ``assembly_params``. Both are pure functions
    of these arguments, so each outcome is computed once per process (and kept by the
    processes forked after it).

    Raises:
        BlueprintError, ConfigError: as those checks.
    """
    key = check_key(blueprint, source, n_robots, assembly_params)
    if key in _CHECKED:
        err = _CHECKED[key]
        if err is not None:
            raise err.with_traceback(None)
        return
    try:
        check_physical(blueprint, n_robots)
        check_deployable(blueprint, source, ReachRobot.default(assembly_params))
    except YoubotsimError as exc:
        _remember(key, exc)
        raise
    _remember(key, None)


def check_key(blueprint: Blueprint, source: str, n_robots: int, assembly_params: SkillParams) -> tuple[Any, ...]:
    """What the outcome of :func:`checked` depends on; the blueprint by its
    :meth:`~youbotsim.blueprint.Blueprint.digest` and the file named in its errors."""
    return blueprint.digest(), blueprint.source, source, int(n_robots), assembly_params


def _remember(key: tuple[Any, ...], outcome: YoubotsimError | None) -> None:
    if len(_CHECKED) >= _CHECKED_MAX:
        _CHECKED.pop(next(iter(_CHECKED)))
    _CHECKED[key] = outcome


def deploy(blueprint: Blueprint, source: str, assembly: Sequence[str], delivery: Sequence[str],
           assembly_params: SkillParams) -> SitePlan:
    """The checked site plan of a trial (see the module doc): first the checks of the scene and
    the gripper (:func:`~youbotsim.blueprint.check_physical`, which ``youbotsim run`` also makes
    before it starts), so that a trial made from Python refuses what the command refuses
    (:func:`checked`)."""
    checked(blueprint, source, len(assembly) + len(delivery), assembly_params)
    return plan_site(blueprint, assembly, delivery, ReachRobot.default(assembly_params))


#: drives across the site that may lie between two placements, one after the other, each at
#: most the site's diagonal: a delivery robot's trip to the cache and on to an assembly robot's
#: home (from the start row, or from that home), then the assembly robot's drive to the part's
#: station and back home (a placement counts once the robot is back); plus one diagonal more
#: for the detours of the paths around the structures and the cache
STALL_DRIVES = 5


def drive_allowance(site: SitePlan, speed: float) -> float:
    """How long the robots may drive between two placements on this site [s]: the watchdog
    waits this much beyond ``stall_timeout`` before it calls a trial stalled.

    A compact site (the tower's, about 10 m across its start rows) adds 100 s; a site whose structures
    stand 100 m apart, with the cache between them, adds what its drives really take instead of
    calling the robots on their way stalled.

    Args:
        site: the site plan (its :meth:`~youbotsim.site.plan.SitePlan.extent`).
        speed: the slowest robot's speed cap on the global path [m/s] (> 0).
    """
    (x0, y0), (x1, y1) = site.extent()
    return STALL_DRIVES * math.hypot(x1 - x0, y1 - y0) / speed


def split_roles(n_robots: int, assembly: int | None = None, delivery: int | None = None) -> tuple[int, int]:
    """(assembly, delivery) robots of a scene of ``n_robots`` when the roles are not given:
    half of them (rounded up) assembly robots, the rest delivery robots."""
    if assembly is None and delivery is None:
        assembly = max(1, (n_robots + 1) // 2)
        return assembly, n_robots - assembly
    a = assembly if assembly is not None else max(1, n_robots - int(delivery or 0))
    d = delivery if delivery is not None else max(0, n_robots - a)
    return int(a), int(d)


def planned_config(blueprint: Blueprint, source: str, n_assembly: int, n_delivery: int,
                   assembly_params: SkillParams | None = None) -> TeamConfig:
    """The team scene's configuration as ``run`` deploys it (:func:`deploy`, the robots named
    ``youbot0 ...``, assembly robots first), for a still or the viewer.

    Raises:
        BlueprintError: a part no assembly robot can place.
        ConfigError: no room on the site.
    """
    names = [f"youbot{i}" for i in range(n_assembly + n_delivery)]
    site = deploy(blueprint, source, names[:n_assembly], names[n_assembly:], assembly_params or SkillParams())
    return scene_config(site, names, None)


def scene_config(site: SitePlan, names: Sequence[str], grip_force: float | None) -> TeamConfig:
    """The team scene's configuration from the site plan (robots in ``names`` order)."""
    return TeamConfig(n_robots=len(names), grip_force=grip_force, cache_center=site.cache_center,
                      start_poses=tuple(site.start_poses[n] for n in names), build_areas=site.build_areas)
