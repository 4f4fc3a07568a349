"""The site plan: where the build area, the part cache and the robots are, derived from the
blueprint and the robot model, and the placement base poses from reachability.

- :mod:`~youbotsim.site.footprint`: the parts' footprints, the structures of a site.
- :mod:`~youbotsim.site.reach`: placement candidates and the reachability check.
- :mod:`~youbotsim.site.sweep`: a placement's motions against the placed parts in 3D.
- :mod:`~youbotsim.site.plan`: :func:`~youbotsim.site.plan.plan_site`, the site plan.

Layer: above ``skills`` (it plans with the skills' arm plans and handoff geometry), below
``executor`` and ``trial``.
"""

from youbotsim.site.reach import (
    PART_CLEARANCE,
    PLACE_APPROACH,
    Candidate,
    Problem,
    ReachRobot,
    SiteGeometry,
    blocking_parts,
    check_reach,
    held_grasps,
    placement_candidates,
    sweep_blockers,
)

__all__ = [
    "PART_CLEARANCE", "PLACE_APPROACH", "Candidate", "Problem", "ReachRobot", "SiteGeometry",
    "blocking_parts", "check_reach", "held_grasps", "placement_candidates", "sweep_blockers",
]
