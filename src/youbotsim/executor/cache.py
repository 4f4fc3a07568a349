"""The physical part cache's slots (:class:`CacheKeeper`), the
:class:`~youbotsim.team.cache.SlotBook` of the cache's network endpoint.

The paper's cache is a consistent, known source location restocked by hand. Its endpoint
(:class:`~youbotsim.team.cache.CacheEndpoint`, at :data:`CACHE` on the world's network)
counts the parts it may give out per type (the supply n(λ)) and talks to the robots only in
messages; this keeper is what it knows of its slots: which still hold a part (and which part,
also one put back), and which are held for which robot (it hands each delivery robot a slot
away from the slots other robots are heading to and from where the robots stand, as the
asking robot saw them).
"""

from __future__ import annotations

import math
from typing import Sequence

from youbotsim.physics.scene import CacheSlot, TeamScene
from youbotsim.team.protocol import CACHE

#: a cache slot is not handed out while another robot stands or heads within this of its
#: station [m] (two robot disks plus a margin), if any other slot is free ...
CROWDED = 1.0
#: ... and never while another robot stands within two robot radii plus this of it: the
#: navigator's goal would lie in that robot's disk (its lethal margin, 0.05 m, plus 0.05 m)
BLOCKED_MARGIN = 0.1


class CacheKeeper:
    """The slots of the part cache (see the module doc).

    Args:
        scene: the team scene (its slots).
        one_at_a_time: hand out a slot only while no other robot holds one, so the robots
            take turns at the cache as at one source location (a side-run option, issue #12
            point 4; default off: every free slot away from the others may be handed out).
    """

    def __init__(self, scene: TeamScene, one_at_a_time: bool = False) -> None:
        self.one_at_a_time = bool(one_at_a_time)
        self.slots: dict[str, list[CacheSlot]] = {}
        for s in scene.cache.slots:
            self.slots.setdefault(s.type_name, []).append(s)
        self._by_name: dict[str, CacheSlot] = {s.part_name: s for s in scene.cache.slots}
        self.full: dict[str, bool] = {s.part_name: True for s in scene.cache.slots}
        self.reserved: dict[str, CacheSlot] = {}  # robot -> slot it is heading to
        self._contents: dict[str, str] = {}  # slot -> label of the part put back into it
        #: a station closer than this to another robot's centre lies in its disk [m]
        self.blocked_within = 2.0 * scene.robot_geometry.radius + BLOCKED_MARGIN

    def blocked(self, s: CacheSlot, others: Sequence[Sequence[float]]) -> bool:
        """A robot standing at one of ``others`` (x, y) [m] (another robot, at the asking
        robot's latest fix of it) would overlap a robot at ``s``'s station: a goal there
        cannot be reached until it leaves."""
        return any(math.hypot(s.station[0] - o[0], s.station[1] - o[1]) < self.blocked_within for o in others)

    def remaining(self, part_type: str) -> int:
        """Parts of ``part_type`` still physically in the cache."""
        return sum(1 for s in self.slots.get(part_type, ()) if self.full[s.part_name])

    def slot(self, name: str) -> CacheSlot:
        """The slot called ``name``."""
        return self._by_name[name]

    def holders(self) -> list[str]:
        """The robots a slot is held for."""
        return list(self.reserved)

    def reserve(
        self,
        robot: str,
        part_type: str,
        near: Sequence[float] | None,
        others: Sequence[Sequence[float]] = (),
    ) -> CacheSlot | None:
        """Choose (and hold for ``robot``) a full slot of ``part_type``: away from slots other
        robots are heading to and from where the other robots stand (``others``: their (x, y)
        as the asking robot saw them [m]), the nearest to ``near`` (x, y) [m] among those.
        ``None`` if every full slot is held for another robot or has a robot standing at its
        station (:meth:`blocked`): the robot asks again later (the slot held for it is kept
        only while nobody stands there)."""
        # away from the others if possible; else at least not where one stands (a robot that
        # failed there would block the station for good)
        return self._hold(robot, part_type, near, others, full=True, radii=(CROWDED, 0.9))

    def release(self, robot: str) -> None:
        """``robot`` no longer holds a reserved slot."""
        self.reserved.pop(robot, None)

    def picked(self, slot: CacheSlot) -> None:
        """The part of ``slot`` left the cache (the pick got it out)."""
        self.full[slot.part_name] = False
        self._contents.pop(slot.part_name, None)

    def contents(self, slot: CacheSlot) -> str:
        """The label of the part lying in ``slot`` (its own, or the one put back into it)."""
        return self._contents.get(slot.part_name, slot.part_name)

    def reserve_free(
        self,
        robot: str,
        part_type: str,
        near: Sequence[float] | None,
        others: Sequence[Sequence[float]] = (),
    ) -> CacheSlot | None:
        """Choose (and hold for ``robot``) an empty slot of ``part_type`` to put a part back
        into, as :meth:`reserve` chooses a full one; ``None`` if every slot is full, held or
        blocked by a robot standing at its station."""
        return self._hold(robot, part_type, near, others, full=False, radii=(CROWDED,))

    def _hold(self, robot: str, part_type: str, near: Sequence[float] | None, others: Sequence[Sequence[float]],
              full: bool, radii: Sequence[float]) -> CacheSlot | None:
        """Hold for ``robot`` a slot of ``part_type`` that is ``full`` (or empty), not held
        for another robot and not :meth:`blocked`: the one held for it already if it still
        qualifies, else the nearest to ``near`` among the first non-empty pool of those
        farther than each of ``radii`` [m] in turn from the others' slots and positions (all
        of them if none is)."""
        if self.one_at_a_time and any(r != robot for r in self.reserved):
            self.reserved.pop(robot, None)
            return None
        mine = self.reserved.get(robot)
        if (mine is not None and mine.type_name == part_type and self.full[mine.part_name] == full
                and not self.blocked(mine, others)):
            return mine
        taken = {s.part_name for r, s in self.reserved.items() if r != robot}
        free = [s for s in self.slots.get(part_type, ()) if self.full[s.part_name] == full
                and s.part_name not in taken and not self.blocked(s, others)]
        if not free:
            self.reserved.pop(robot, None)
            return None
        busy = [s.station for r, s in self.reserved.items() if r != robot] + [tuple(o) for o in others]

        def clear(s: CacheSlot, r: float) -> bool:
            return all(math.hypot(s.station[0] - o[0], s.station[1] - o[1]) >= r for o in busy)

        pool = next((p for p in ([s for s in free if clear(s, r)] for r in radii) if p), free)
        ref = near if near is not None else pool[0].station
        best = min(pool, key=lambda s: (math.hypot(s.station[0] - ref[0], s.station[1] - ref[1]), s.index))
        self.reserved[robot] = best
        return best

    def returned(self, slot: CacheSlot, label: str) -> None:
        """A robot put the part ``label`` down in ``slot``."""
        self.full[slot.part_name] = True
        if label and label != slot.part_name:
            self._contents[slot.part_name] = label


__all__ = ["BLOCKED_MARGIN", "CACHE", "CROWDED", "CacheKeeper"]
