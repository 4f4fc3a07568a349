"""Equal-mass partition of a blueprint's parts among the assembly robots.

Each assembly robot owns a *cell*: a spatially compact set of parts of (nearly) equal total
mass, and works from a *task location* in it (Algorithm 1, line 2). The mass of a part is its
assembly duration τ [s], i.e. the work it takes, so equal mass means equal work.

The partition is a recursive weighted bisection: the parts are sorted along the horizontal axis
(x or y) of largest extent, ties broken by the other coordinates and the id, and cut where the
running mass reaches k_1/k of the total, k_1 = ⌊k/2⌋ of the k robots going to the first half.
It is deterministic: every robot computes the same partition from the blueprint and the
roster, with no communication. Robots are matched to cells in sorted-name order.

Robot failure ([4] adapts partitions to failures): :meth:`Partition.without` hands the cell of
each dead robot to the survivors by splitting it, with the same bisection, into one sub-cell per
survivor and giving each sub-cell to the nearest survivor without one yet. The result depends
only on the base partition and the set of dead robots, so robots that have heard of the same
failures agree.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

from youbotsim.blueprint import Blueprint
from youbotsim.errors import ConfigError


@dataclass(frozen=True)
class Partition:
    """Cells and task locations.

    Attributes:
        cells: robot name -> part ids of its cell.
        task_locations: robot name -> (x, y) of the mass-weighted centroid of its cell in the
            build-area frame [m] (None for a robot whose cell is empty).
        blueprint: the structure partitioned.
        base: the failure-free partition this one was derived from (itself if none).
        dead: robots whose cells were handed over.
    """

    cells: Mapping[str, tuple[str, ...]]
    task_locations: Mapping[str, tuple[float, float] | None]
    blueprint: Blueprint
    base: "Partition | None" = None
    dead: frozenset[str] = frozenset()

    def cell_of(self) -> dict[str, str]:
        """Part id -> robot name."""
        return {pid: r for r, ps in self.cells.items() for pid in ps}

    def mass(self, robot: str) -> float:
        """Total mass (Σ τ [s]) of ``robot``'s cell."""
        bp = self.blueprint
        return math.fsum(bp.type_of(p).tau for p in self.cells[robot])

    def without(self, dead: Sequence[str] | frozenset[str]) -> "Partition":
        """The partition after the robots in ``dead`` failed (cumulative with :attr:`dead`)."""
        base = self.base or self
        gone = frozenset(dead) | self.dead
        cells = {r: list(ps) for r, ps in base.cells.items()}
        locs = dict(base.task_locations)
        for d in sorted(gone):
            alive = sorted(r for r in cells if r not in gone)
            if not alive:
                raise ConfigError("partition", d, "no assembly robot is left to take over its cell")
            orphan = cells.pop(d, [])
            locs.pop(d, None)
            if not orphan:
                continue
            subs = _bisect(self.blueprint, list(orphan), len(alive))
            free = list(alive)
            for sub in subs:
                if not sub:
                    continue
                c = _centroid(self.blueprint, sub)
                best = min(free, key=lambda r: (_dist(locs.get(r), c), r))
                free.remove(best)
                cells[best].extend(sub)
        return Partition(
            cells={r: tuple(ps) for r, ps in cells.items() if r not in gone},
            task_locations={r: locs.get(r) for r in cells if r not in gone},
            blueprint=self.blueprint,
            base=base,
            dead=gone,
        )


def _dist(a: tuple[float, float] | None, b: tuple[float, float] | None) -> float:
    """Planar distance [m]; infinite when either point is missing."""
    if a is None or b is None:
        return math.inf
    return math.hypot(a[0] - b[0], a[1] - b[1])


def _centroid(bp: Blueprint, ids: Sequence[str]) -> tuple[float, float] | None:
    """Mass-weighted (x, y) centroid of the parts ``ids`` [m] (None: no parts)."""
    if not ids:
        return None
    m = [bp.type_of(p).tau for p in ids]
    tot = math.fsum(m)
    x = math.fsum(w * bp.part(p).pose.position[0] for w, p in zip(m, ids)) / tot
    y = math.fsum(w * bp.part(p).pose.position[1] for w, p in zip(m, ids)) / tot
    return (x, y)


def _bisect(bp: Blueprint, ids: list[str], k: int) -> list[list[str]]:
    """Split ``ids`` into ``k`` compact groups of nearly equal mass (some may be empty)."""
    if k == 1:
        return [ids]
    if not ids:
        return [[] for _ in range(k)]
    xs = [bp.part(p).pose.position for p in ids]
    ext_x = max(p[0] for p in xs) - min(p[0] for p in xs)
    ext_y = max(p[1] for p in xs) - min(p[1] for p in xs)
    ax, other = (0, 1) if ext_x >= ext_y else (1, 0)
    order = sorted(
        ids,
        key=lambda p: (bp.part(p).pose.position[ax], bp.part(p).pose.position[other], bp.part(p).pose.position[2], p),
    )
    k1 = k // 2
    masses = [bp.type_of(p).tau for p in order]
    target = math.fsum(masses) * k1 / k
    run = 0.0
    cut = 0
    best = math.inf
    # Cut where |running mass - target| is smallest (first such position).
    for i in range(len(order) + 1):
        err = abs(run - target)
        if err < best - 1e-12:
            best, cut = err, i
        if i < len(order):
            run += masses[i]
    return _bisect(bp, order[:cut], k1) + _bisect(bp, order[cut:], k - k1)


def partition(blueprint: Blueprint, robots: Sequence[str]) -> Partition:
    """Equal-mass partition of ``blueprint`` among the assembly robots ``robots``.

    Args:
        blueprint: the structure.
        robots: assembly robot names (at least one, unique).

    Returns:
        The partition; robot ``sorted(robots)[i]`` gets the i-th cell of the bisection.
    """
    names = sorted(robots)
    if not names:
        raise ConfigError("partition", "robots", "needs at least one assembly robot")
    if len(set(names)) != len(names):
        raise ConfigError("partition", "robots", f"names are not unique: {names}")
    groups = _bisect(blueprint, list(blueprint.ids), len(names))
    cells = {r: tuple(g) for r, g in zip(names, groups)}
    locs = {r: _centroid(blueprint, g) for r, g in zip(names, groups)}
    return Partition(cells=cells, task_locations=locs, blueprint=blueprint)
