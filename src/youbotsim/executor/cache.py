"""The part cache's bookkeeping (:class:`CacheKeeper`).

The paper's cache is a consistent, known source location restocked by hand; the executor plays
it: it knows which slots still hold a part, hands each delivery robot a free slot (away from
slots other robots are heading to), counts the parts it may give out per type (the supply
n(λ)) and announces changes (:class:`~youbotsim.team.agents.SupplyChange`) and a periodic
:class:`~youbotsim.team.agents.SupplyStatus` from the network endpoint :data:`CACHE`.
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

from youbotsim.physics.scene import CacheSlot, TeamScene

CACHE = "cache"  #: network endpoint of the part cache

#: a cache slot is not handed out while another robot stands or heads within this of its
#: station [m] (two robot disks plus a margin)
CROWDED = 1.0


class CacheKeeper:
    """The part cache's bookkeeping (the executor plays the cache, see the module doc).

    Args:
        scene: the team scene (its slots).
        available: part type -> number of parts the cache may give out at the start.
    """

    def __init__(self, scene: TeamScene, available: Mapping[str, int]) -> None:
        self.slots: dict[str, list[CacheSlot]] = {}
        for s in scene.cache.slots:
            self.slots.setdefault(s.type_name, []).append(s)
        self.full: dict[str, bool] = {s.part_name: True for s in scene.cache.slots}
        self.available: dict[str, int] = {t: int(available.get(t, 0)) for t in self.slots}
        self.reserved: dict[str, CacheSlot] = {}  # robot -> slot it is heading to
        self._contents: dict[str, str] = {}  # slot -> label of the part put back into it

    def remaining(self, part_type: str) -> int:
        """Parts of ``part_type`` still physically in the cache."""
        return sum(1 for s in self.slots.get(part_type, ()) if self.full[s.part_name])

    def reserve(
        self,
        robot: str,
        part_type: str,
        near: Sequence[float] | None,
        others: Sequence[Sequence[float]] = (),
    ) -> CacheSlot | None:
        """Choose (and hold for ``robot``) a full slot of ``part_type``: away from slots other
        robots are heading to and from where the other robots stand (``others``: their (x, y)
        from their localization fixes [m]), the nearest to ``near`` (x, y) [m] among those."""
        mine = self.reserved.get(robot)
        if mine is not None and mine.type_name == part_type and self.full[mine.part_name]:
            return mine
        taken = {s.part_name for r, s in self.reserved.items() if r != robot}
        free = [s for s in self.slots.get(part_type, ()) if self.full[s.part_name] and s.part_name not in taken]
        if not free:
            self.reserved.pop(robot, None)
            return None
        busy = [s.station for r, s in self.reserved.items() if r != robot] + [tuple(o) for o in others]

        def crowded(s: CacheSlot, r: float = CROWDED) -> bool:
            return any(math.hypot(s.station[0] - o[0], s.station[1] - o[1]) < r for o in busy)

        # away from the others if possible; else at least not where one stands (a robot that
        # failed there would block the station for good)
        pool = [s for s in free if not crowded(s)] or [s for s in free if not crowded(s, 0.9)] or free
        ref = near if near is not None else pool[0].station
        best = min(pool, key=lambda s: (math.hypot(s.station[0] - ref[0], s.station[1] - ref[1]), s.index))
        self.reserved[robot] = best
        return best

    def release(self, robot: str) -> None:
        """``robot`` no longer holds a reserved slot."""
        self.reserved.pop(robot, None)

    def take(
        self,
        robot: str,
        part_type: str,
        near: Sequence[float] | None = None,
        others: Sequence[Sequence[float]] = (),
    ) -> CacheSlot | None:
        """Give out one part (n(λ) - 1): ``robot``'s reserved slot or another (chosen as by
        :meth:`reserve`); ``None`` if the type is out of stock."""
        if self.available.get(part_type, 0) <= 0:
            return None
        slot = self.reserve(robot, part_type, near, others)
        if slot is None:
            return None
        self.available[part_type] -= 1
        return slot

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
        into, as :meth:`reserve` chooses a full one; ``None`` if every slot is full or held."""
        mine = self.reserved.get(robot)
        if mine is not None and mine.type_name == part_type and not self.full[mine.part_name]:
            return mine
        taken = {s.part_name for r, s in self.reserved.items() if r != robot}
        free = [s for s in self.slots.get(part_type, ()) if not self.full[s.part_name] and s.part_name not in taken]
        if not free:
            self.reserved.pop(robot, None)
            return None
        busy = [s.station for r, s in self.reserved.items() if r != robot] + [tuple(o) for o in others]
        pool = [s for s in free if all(math.hypot(s.station[0] - o[0], s.station[1] - o[1]) >= CROWDED
                                       for o in busy)] or free
        ref = near if near is not None else pool[0].station
        best = min(pool, key=lambda s: (math.hypot(s.station[0] - ref[0], s.station[1] - ref[1]), s.index))
        self.reserved[robot] = best
        return best

    def returned(self, slot: CacheSlot, label: str) -> None:
        """A robot put the part ``label`` down in ``slot`` (n(λ) + 1: the caller counts it)."""
        self.full[slot.part_name] = True
        if label and label != slot.part_name:
            self._contents[slot.part_name] = label
