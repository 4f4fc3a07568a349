"""The site plan: where the build area, the part cache and the robots are, derived from the
blueprint and the robot model, and the placement base poses from reachability.

- :mod:`~youbotsim.site.footprint`: the parts' footprints, the structures of a site.
- :mod:`~youbotsim.site.reach`: placement candidates and the reachability check.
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
)

__all__ = [
    "PART_CLEARANCE", "PLACE_APPROACH", "Candidate", "Problem", "ReachRobot", "SiteGeometry",
    "blocking_parts", "check_reach", "held_grasps", "placement_candidates",
]
