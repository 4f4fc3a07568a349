"""The blueprint data model: frozen dataclasses for poses, part types, parts and blueprints.

Coordinates are in the build-area frame, whose origin is the blueprint origin; the team scene
puts the build area at the world origin. Both constraint graphs use the same edge direction: an
edge ``(u, v)`` means *u must be placed before v*.

- G_p (physical dependencies, :attr:`Part.depends_on`, YAML key ``depends_on`` of part v): v
  cannot be stably placed until u has been (v rests on u, or needs it first).
- G_r (reachability constraints, :attr:`Part.reach_first`, YAML key ``reach_first`` of part v):
  once v is in place, a robot can no longer reach u's place, so u must be placed before v.
"""

from __future__ import annotations

import functools
import hashlib
import math
from dataclasses import dataclass, field
from typing import Iterator, Mapping, Sequence


@dataclass(frozen=True)
class Pose:
    """A rigid pose in the build-area frame.

    Attributes:
        position: centre of the part's collision box [m].
        quaternion: orientation (w, x, y, z), unit norm.
    """

    position: tuple[float, float, float]
    quaternion: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)

    @staticmethod
    def from_yaw(position: tuple[float, float, float], yaw: float) -> "Pose":
        """A pose rotated by ``yaw`` [rad] about the vertical axis."""
        h = 0.5 * yaw
        return Pose(tuple(float(c) for c in position), (math.cos(h), 0.0, 0.0, math.sin(h)))

    @functools.cached_property
    def yaw(self) -> float:
        """Rotation about the vertical axis [rad] (exact for yaw-only quaternions); computed
        once per pose (the controllers read a fix's yaw every control period)."""
        w, x, y, z = self.quaternion
        return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))

    def rotation_matrix(self) -> tuple[tuple[float, float, float], ...]:
        """R_build_part: columns are the part's x, y, z axes in the build-area frame."""
        return quat_to_matrix(self.quaternion)


@dataclass(frozen=True)
class PartType:
    """A kind of part.

    Attributes:
        name: unique type name, e.g. ``beam``.
        model: MJCF file of the part, relative to ``models/parts/`` (may not exist yet).
        size: full extents (x, y, z) of the part's collision box in its own frame [m].
        tau: assembly duration τ of one part of this type [s] (> 0).
        supply: initial number of parts of this type in the cache (>= 0).
        grip_width: width of the part between the finger pads when grasped [m]; the finger
            mounts are set for it.
        description: free text (optional).
    """

    name: str
    model: str
    size: tuple[float, float, float]
    tau: float
    supply: int
    grip_width: float
    description: str = ""


@dataclass(frozen=True)
class Part:
    """One assembly operation: a part of a type placed at a target pose.

    Attributes:
        id: unique id within the blueprint.
        type: name of its :class:`PartType`.
        pose: target pose of the part frame (the centre of its collision box).
        depends_on: G_p predecessors: parts that must be placed before this one because it
            rests on them or needs them first.
        reach_first: G_r predecessors: parts that must be placed before this one because this
            part, once placed, would block the robots' access to them.
    """

    id: str
    type: str
    pose: Pose
    depends_on: tuple[str, ...] = ()
    reach_first: tuple[str, ...] = ()


@dataclass(frozen=True)
class SiteSpec:
    """The blueprint's optional ``site:`` section: where the part cache goes (the rest of the
    site plan is derived, :mod:`youbotsim.site.plan`).

    Attributes:
        cache_center: (x, y) of the cache island's centre [m], or ``None`` to derive it.
        cache_side: ``south``, ``north``, ``east`` or ``west``: the side of the site the
            derived cache takes (``None``: the planner's choice); not with ``cache_center``.
    """

    cache_center: tuple[float, float] | None = None
    cache_side: str | None = None


@dataclass(frozen=True)
class Blueprint:
    """A validated target structure.

    Attributes:
        name: blueprint name.
        source: the file it was read from, or ``"<string>"``.
        part_types: types by name.
        parts: parts in file order.
        description: free text (optional).
        site: the ``site:`` section (optional).
    """

    name: str
    source: str
    part_types: Mapping[str, PartType]
    parts: tuple[Part, ...]
    description: str = ""
    site: SiteSpec | None = None
    _by_id: Mapping[str, Part] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_by_id", {p.id: p for p in self.parts})

    def __len__(self) -> int:
        return len(self.parts)

    def __iter__(self) -> Iterator[Part]:
        return iter(self.parts)

    def part(self, part_id: str) -> Part:
        """The part with id ``part_id`` (KeyError if absent)."""
        return self._by_id[part_id]

    def type_of(self, part_id: str) -> PartType:
        """The :class:`PartType` of part ``part_id``."""
        return self.part_types[self._by_id[part_id].type]

    @property
    def ids(self) -> tuple[str, ...]:
        """Part ids in file order."""
        return tuple(p.id for p in self.parts)

    def gp_edges(self) -> list[tuple[str, str]]:
        """E_p as (u, v) pairs: u before v."""
        return [(u, p.id) for p in self.parts for u in p.depends_on]

    def gr_edges(self) -> list[tuple[str, str]]:
        """E_r as (u, v) pairs: u before v."""
        return [(u, p.id) for p in self.parts for u in p.reach_first]

    def digest(self) -> str:
        """SHA-256 (hex) of what the structure is: its name, part types, parts and site
        section (their frozen dataclasses' repr, floats round-trip), not the file it came
        from, its description or its comments. A record keeps it, so an experiment can tell a
        record of an edited blueprint."""
        text = repr((self.name, sorted(self.part_types.items()), self.parts, self.site))
        return hashlib.sha256(text.encode()).hexdigest()

    def type_counts(self) -> dict[str, int]:
        """Number of parts of each type, in the order the types are declared."""
        counts = {name: 0 for name in self.part_types}
        for p in self.parts:
            counts[p.type] = counts.get(p.type, 0) + 1
        return counts


def quat_to_matrix(q: Sequence[float]) -> tuple[tuple[float, float, float], ...]:
    """The rotation matrix (rows) of a unit quaternion (w, x, y, z)."""
    w, x, y, z = q
    return (
        (1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
        (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
        (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)),
    )
