"""The global planner: 8-connected A* on the cost map with other robots as inflated disks,
then cost-aware line-of-sight simplification into a few waypoints.

The heuristic adds the unavoidable cost of the goal's zone and is weighted (1.5 by default:
paths cost at most 1.5x the optimum) so a plan takes a few ms. A start inside an obstacle may
escape it; a goal inside one is an error.
"""

from __future__ import annotations

import heapq
from array import array
import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from youbotsim.errors import PlanningError
from youbotsim.motion.navigation.costmap import CostMap, Obstacle

FloatArray = NDArray[np.float64]

_SQRT2 = math.sqrt(2.0)


@dataclass(frozen=True)
class PlannerParams:
    """Parameters of the global planner.

    Attributes:
        robot_margin: extra clearance kept from other robots' disks [m], on top of both radii.
        clearance_ring: width of a soft-cost ring around each other robot's lethal disk [m].
        clearance_cost: extra cost per metre inside that ring.
        escape_cost: cost per metre of lethal cells when the start lies inside an obstacle, so
            the robot can leave it by the shortest way.
        max_expansions: cap on A* expansions (a planning error beyond it).
        heuristic_weight: weight of the A* heuristic; above 1 trades optimality (the path
            costs at most that factor more) for far fewer expansions.
        window_margin: A* first searches the bounding box of start and goal grown by this
            [m], and the whole map only if that finds no path.
    """

    robot_margin: float = 0.05
    clearance_ring: float = 0.25
    clearance_cost: float = 5.0
    escape_cost: float = 200.0
    max_expansions: int = 400_000
    window_margin: float = 1.5
    heuristic_weight: float = 1.5


@dataclass(frozen=True)
class Path:
    """A planned path of the robot centre.

    Attributes:
        waypoints: simplified waypoints (x, y) [m], from the start to the exact goal.
        cells: the raw 8-connected grid path (cell indices), start to goal.
        cost: accumulated path cost (metres weighted by cell cost).
        expansions: A* nodes expanded.
    """

    waypoints: tuple[tuple[float, float], ...]
    cells: tuple[tuple[int, int], ...]
    cost: float
    expansions: int

    @property
    def length(self) -> float:
        """Length of the simplified path [m]."""
        w = np.asarray(self.waypoints)
        return float(np.sum(np.linalg.norm(np.diff(w, axis=0), axis=1))) if len(w) > 1 else 0.0


def dynamic_costs(
    cost_map: CostMap, obstacles: Sequence[Obstacle], params: PlannerParams = PlannerParams()
) -> tuple[FloatArray, NDArray[np.bool_]]:
    """The cost and lethal grids with other robots added as inflated disks.

    Each disk is computed on the cells of its bounding box only (grown by a cell): the cells
    outside lie farther than its ring, so the grids are those of the whole-map computation,
    cell for cell.
    """
    cost = cost_map.cost.copy()
    lethal = cost_map.lethal.copy()
    for obs in obstacles:
        r_lethal = obs.radius + cost_map.robot_radius + params.robot_margin
        r_ring = r_lethal + params.clearance_ring
        box = cost_map.box_cells(obs.center, r_ring)
        if box is None:
            continue
        bi, bj = box
        d = np.hypot(cost_map.cx[bi, bj] - obs.center[0], cost_map.cy[bi, bj] - obs.center[1])
        lethal[bi, bj] |= d <= r_lethal
        ring = (d > r_lethal) & (d <= r_ring)
        cost[bi, bj][ring] += params.clearance_cost
    return cost, lethal


def simplify_path(
    cost_map: CostMap,
    points: Sequence[Sequence[float]],
    cost: FloatArray,
    lethal: NDArray[np.bool_],
) -> list[FloatArray]:
    """Shortcut a dense path into few waypoints without making it costlier.

    From each kept point, jump to the farthest later point whose straight segment crosses no
    lethal cell (other than those of its own end points) and costs no more than the stretch
    of path it replaces (so a path that kept out of a zone is not shortcut through it, and one
    whose goal is in a zone still enters it late).
    """
    if isinstance(points, np.ndarray) and points.ndim == 2:
        dense = points[:, :2].astype(float)
    else:
        dense = np.array([np.asarray(p, dtype=float)[:2] for p in points])
    if len(dense) <= 2:
        return list(dense)
    # Path cost so far at every dense point (the A* edge model: length x mean cell cost).
    ci = np.clip(np.floor((dense[:, 0] - cost_map.x_min) / cost_map.resolution).astype(int),
                 0, cost_map.nx - 1)
    cj = np.clip(np.floor((dense[:, 1] - cost_map.y_min) / cost_map.resolution).astype(int),
                 0, cost_map.ny - 1)
    c = cost[ci, cj]
    steps = np.linalg.norm(np.diff(dense, axis=0), axis=1) * 0.5 * (c[:-1] + c[1:])
    cum_dense = np.concatenate([[0.0], np.cumsum(steps)])
    # Only direction changes can be waypoints: a turn, or else a step that does not go on
    # forwards (the dot product as ``@`` gives it, for the few collinear steps only).
    d = np.diff(dense, axis=0)
    turn = np.abs(d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]) > 1e-12
    keep = [0]
    for k in range(1, len(dense) - 1):
        if turn[k - 1] or float(d[k - 1] @ d[k]) <= 0.0:
            keep.append(k)
    keep.append(len(dense) - 1)
    pts = dense[keep]
    cells = (ci[keep], cj[keep])
    cum = cum_dense[keep]
    slack = 0.25 * cost_map.resolution
    out = [pts[0]]
    i = 0
    while i < len(pts) - 1:
        best = _farthest_shortcut(cost_map, pts, cells, cum, i, cost, lethal, slack)
        out.append(pts[best])
        i = best
    return out


def _farthest_shortcut(
    cost_map: CostMap,
    pts: FloatArray,
    cells: tuple[NDArray[np.intp], NDArray[np.intp]],
    cum: FloatArray,
    i: int,
    cost: FloatArray,
    lethal: NDArray[np.bool_],
    slack: float,
) -> int:
    """The farthest point ``j > i + 1`` of ``pts`` that :func:`simplify_path` may jump to
    from point ``i``, else ``i + 1``.

    The segments to all candidates are sampled at once, every quarter cell (a segment of
    length ``L`` at ``s = k / n``, ``k = 0..n``, ``n = ceil(L / (r / 4))``, its length by
    ``np.linalg.norm``), each sample with the operations the one-segment-at-a-time search
    did, so the same cells. The lethal test runs on all of them in one go; the cost test
    (cell cost integrated over the length: the trapezoid sum of the samples) from the
    farthest segment that passes it down to the first that is cheap enough.
    """
    first = i + 2
    if first >= len(pts):
        return i + 1
    r = cost_map.resolution
    a = pts[i]
    diff = pts[first:] - a
    lengths = [float(np.linalg.norm(v)) for v in diff]
    q = 0.25 * r
    ns = [max(1, int(math.ceil(length / q))) for length in lengths]
    counts = np.array(ns) + 1  # samples per segment
    seg = np.repeat(np.arange(len(ns)), counts)
    ends = np.cumsum(counts)
    starts = ends - counts
    s = (np.arange(int(ends[-1])) - starts[seg]) * np.array([1.0 / n for n in ns])[seg]
    si = ((a[0] - cost_map.x_min) / r + (diff[:, 0] / r)[seg] * s).astype(np.intp)
    sj = ((a[1] - cost_map.y_min) / r + (diff[:, 1] / r)[seg] * s).astype(np.intp)
    np.minimum(np.maximum(si, 0, out=si), cost_map.nx - 1, out=si)
    np.minimum(np.maximum(sj, 0, out=sj), cost_map.ny - 1, out=sj)
    bad = lethal[si, sj]
    if bad.any():
        ci, cj = cells
        at_ends = ((si == ci[i]) & (sj == cj[i])) | ((si == ci[first:][seg]) & (sj == cj[first:][seg]))
        blocked = np.logical_or.reduceat(bad & ~at_ends, starts).tolist()
    else:
        blocked = [False] * len(ns)
    c_all = cost[si, sj]
    for k in range(len(ns) - 1, -1, -1):
        if blocked[k]:
            continue
        c = c_all[starts[k]:ends[k]]
        seg_cost = float(0.5 * (c[:-1] + c[1:]).sum()) * lengths[k] / (c.size - 1)
        if seg_cost > (cum[first + k] - cum[i]) * (1 + 1e-6) + slack:
            continue
        return first + k
    return i + 1


def _heuristic(
    cost_map: CostMap,
    goal: tuple[int, int],
    goal_xy: Sequence[float],
    step_cost: FloatArray,
    passable: NDArray[np.bool_],
    window: tuple[slice, slice],
) -> FloatArray:
    """Admissible A* heuristic for every cell: octile distance at the cheapest cell cost, plus
    the part of each goal zone's extra cost that any path must pay.

    A path ending at a goal inside zone z runs inside z for at least
    ``min(|n - goal|, d_z)``, with ``d_z`` the goal's distance to the zone's border, paying
    ``cost_z`` extra per metre there. Without this term the high cost of a goal zone makes
    plain A* flood most of the map.
    """
    res = cost_map.resolution
    wi, wj = window
    sub_ok = passable[wi, wj]
    min_cost = float(np.min(step_cost[wi, wj][sub_ok])) if np.any(sub_ok) else 1.0
    # rows and columns broadcast: the values of the whole-window grids, cell for cell
    dx = np.abs(np.arange(wi.start, wi.stop) - goal[0])[:, None]
    dy = np.abs(np.arange(wj.start, wj.stop) - goal[1])[None, :]
    h = res * min_cost * (np.maximum(dx, dy) + (_SQRT2 - 1.0) * np.minimum(dx, dy))
    euclid = None
    for zone in cost_map.zones:
        c, s = math.cos(zone.yaw), math.sin(zone.yaw)
        ddx, ddy = goal_xy[0] - zone.center[0], goal_xy[1] - zone.center[1]
        u, v = c * ddx + s * ddy, -s * ddx + c * ddy
        d_border = min(zone.half_extents[0] - abs(u), zone.half_extents[1] - abs(v))
        if d_border <= 0.0:
            continue
        if euclid is None:  # cx varies along i only, cy along j only
            euclid = np.hypot(cost_map.cx[wi, wj.start:wj.start + 1] - goal_xy[0],
                              cost_map.cy[wi.start:wi.start + 1, wj] - goal_xy[1])
        # one cell of slack for the discretisation of the border
        h += zone.cost * np.maximum(np.minimum(euclid, d_border) - res, 0.0)
    return h


def _astar(
    cost_map: CostMap,
    step_cost: FloatArray,
    passable: NDArray[np.bool_],
    start: tuple[int, int],
    goal: tuple[int, int],
    goal_xy: Sequence[float],
    window: tuple[slice, slice],
    max_expansions: int,
    weight: float = 1.0,
) -> tuple[list[tuple[int, int]] | None, float, int]:
    """8-connected A* inside ``window``; returns (cells start..goal or None, cost, expansions).

    Raises:
        PlanningError: more than ``max_expansions`` expansions.
    """
    wi, wj = window
    i0, j0 = wi.start, wj.start
    nx, ny = wi.stop - wi.start, wj.stop - wj.start
    res = cost_map.resolution
    h = weight * _heuristic(cost_map, goal, goal_xy, step_cost, passable, window)
    # Flat lists over the window padded by a ring of blocked cells (no bounds checks). A cell's
    # state: 0 open, 1 closed, 2 blocked, 3 blocked and closed (a start inside an obstacle);
    # below 2: passable. Cell (i, j) of the window is index (i + 1) * w + j + 1, in the same
    # order as (i, j), and the heap holds (f, g, cell) tuples, so the order of expansion (and
    # so the path) depends only on the costs, not on the order of the pushes.
    # Typed arrays (8 bytes a cost, 1 a state) rather than lists of floats (32 bytes a cell):
    # a window over a site 190 m across has 15 million cells.
    w = ny + 2
    pad = np.zeros((nx + 2, w))
    pad[1:-1, 1:-1] = step_cost[wi, wj]
    sc = array("d", pad.tobytes())
    pad[1:-1, 1:-1] = h
    del h
    hl = array("d", pad.tobytes())
    del pad
    blocked = np.full((nx + 2, w), 2, dtype=np.int8)
    blocked[1:-1, 1:-1] = np.where(passable[wi, wj], 0, 2)
    st = bytearray(blocked.tobytes())
    del blocked
    s_idx = (start[0] - i0 + 1) * w + (start[1] - j0 + 1)
    g_idx = (goal[0] - i0 + 1) * w + (goal[1] - j0 + 1)
    n = (nx + 2) * w
    g_cost = array("d", [math.inf]) * n
    g_cost[s_idx] = 0.0
    parent = array("i", [-1]) * n
    k_o = 1.0 * res * 0.5  # step * res * 0.5 of an orthogonal move (the edge model below)
    k_d = _SQRT2 * res * 0.5  # and of a diagonal one
    pop, push = heapq.heappop, heapq.heappush
    heap = [(hl[s_idx], 0.0, s_idx)]
    expansions = 0
    while heap:
        _, g, idx = pop(heap)
        if st[idx] & 1:
            continue
        st[idx] += 1
        if idx == g_idx:
            break
        expansions += 1
        if expansions > max_expansions:
            raise PlanningError(f"path planning gave up after {expansions} expansions")
        sci = sc[idx]
        # Each neighbour written out: a candidate list and one loop over it cost 18 % more CPU
        # over the tower's 167 plans (bench_planner.py, 401 against 475 ms). The moves:
        # orthogonal moves to passable cells, diagonals only past two passable orthogonal
        # cells; an open cell gets a cheaper cost and parent.
        up, down = idx - w, idx + w
        ok_w = st[idx - 1] < 2
        ok_e = st[idx + 1] < 2
        s = st[up]
        if s < 2:
            if s == 0:
                ng = g + k_o * (sci + sc[up])
                if ng < g_cost[up]:
                    g_cost[up] = ng
                    parent[up] = idx
                    push(heap, (ng + hl[up], ng, up))
            if ok_w:
                m = up - 1
                if st[m] == 0:
                    ng = g + k_d * (sci + sc[m])
                    if ng < g_cost[m]:
                        g_cost[m] = ng
                        parent[m] = idx
                        push(heap, (ng + hl[m], ng, m))
            if ok_e:
                m = up + 1
                if st[m] == 0:
                    ng = g + k_d * (sci + sc[m])
                    if ng < g_cost[m]:
                        g_cost[m] = ng
                        parent[m] = idx
                        push(heap, (ng + hl[m], ng, m))
        s = st[down]
        if s < 2:
            if s == 0:
                ng = g + k_o * (sci + sc[down])
                if ng < g_cost[down]:
                    g_cost[down] = ng
                    parent[down] = idx
                    push(heap, (ng + hl[down], ng, down))
            if ok_w:
                m = down - 1
                if st[m] == 0:
                    ng = g + k_d * (sci + sc[m])
                    if ng < g_cost[m]:
                        g_cost[m] = ng
                        parent[m] = idx
                        push(heap, (ng + hl[m], ng, m))
            if ok_e:
                m = down + 1
                if st[m] == 0:
                    ng = g + k_d * (sci + sc[m])
                    if ng < g_cost[m]:
                        g_cost[m] = ng
                        parent[m] = idx
                        push(heap, (ng + hl[m], ng, m))
        if ok_w:
            m = idx - 1
            if st[m] == 0:
                ng = g + k_o * (sci + sc[m])
                if ng < g_cost[m]:
                    g_cost[m] = ng
                    parent[m] = idx
                    push(heap, (ng + hl[m], ng, m))
        if ok_e:
            m = idx + 1
            if st[m] == 0:
                ng = g + k_o * (sci + sc[m])
                if ng < g_cost[m]:
                    g_cost[m] = ng
                    parent[m] = idx
                    push(heap, (ng + hl[m], ng, m))
    if not st[g_idx] & 1:
        return None, math.inf, expansions
    chain = []
    idx = g_idx
    while idx != -1:
        a, b = divmod(idx, w)
        chain.append((a - 1 + i0, b - 1 + j0))
        idx = parent[idx]
    chain.reverse()
    return chain, g_cost[g_idx], expansions


def plan_path(
    cost_map: CostMap,
    start_xy: Sequence[float],
    goal_xy: Sequence[float],
    obstacles: Sequence[Obstacle] = (),
    params: PlannerParams = PlannerParams(),
) -> Path:
    """Plan a path of the robot centre from ``start_xy`` to ``goal_xy`` [m].

    8-connected A* (octile heuristic, no corner cutting past lethal cells) on the static cost
    map plus the other robots, then :func:`simplify_path`. Zones only cost: a goal inside the
    cache or the build area is reached, entering the zone by its cheapest side.

    Raises:
        PlanningError: the start or goal is off the map, the goal lies inside an obstacle, or
            no path exists.
    """
    cost, lethal = dynamic_costs(cost_map, obstacles, params)
    start = cost_map.cell_of(start_xy)
    goal = cost_map.cell_of(goal_xy)
    if lethal[goal]:
        blockers = [o.name for o in obstacles
                    if math.hypot(goal_xy[0] - o.center[0], goal_xy[1] - o.center[1])
                    <= o.radius + cost_map.robot_radius + params.robot_margin]
        what = f" (blocked by {', '.join(blockers)})" if blockers else ""
        raise PlanningError(
            f"navigation goal ({goal_xy[0]:.3f}, {goal_xy[1]:.3f}) m lies in an obstacle{what}"
        )
    if lethal[start]:
        # Let the robot leave the obstacle it is in: lethal cells become expensive, not walls.
        step_cost = np.where(lethal, params.escape_cost + cost, cost)
        passable = np.ones_like(lethal)
    else:
        step_cost = cost
        passable = ~lethal
    # Search a window around start and goal first (paths rarely stray far), then the map.
    margin = int(math.ceil(params.window_margin / cost_map.resolution))
    nx, ny = cost_map.shape
    windows = [(slice(max(min(start[0], goal[0]) - margin, 0),
                      min(max(start[0], goal[0]) + margin + 1, nx)),
                slice(max(min(start[1], goal[1]) - margin, 0),
                      min(max(start[1], goal[1]) + margin + 1, ny)))]
    if windows[0] != (slice(0, nx), slice(0, ny)):
        windows.append((slice(0, nx), slice(0, ny)))
    found = None
    expansions = 0
    for window in windows:
        found, g_goal, n_exp = _astar(cost_map, step_cost, passable, start, goal, goal_xy,
                                      window, params.max_expansions - expansions,
                                      params.heuristic_weight)
        expansions += n_exp
        if found is not None:
            break
    if found is None:
        raise PlanningError(
            f"no path from ({start_xy[0]:.3f}, {start_xy[1]:.3f}) to "
            f"({goal_xy[0]:.3f}, {goal_xy[1]:.3f}) m"
        )
    chain = found
    # the exact start and goal, and the centres of the cells between
    pts = np.empty((max(len(chain), 2), 2))
    pts[0] = np.asarray(start_xy, dtype=float)[:2]
    inner = np.array(chain[1:-1], dtype=np.intp).reshape(-1, 2)
    pts[1:-1, 0] = cost_map.cx[inner[:, 0], inner[:, 1]]
    pts[1:-1, 1] = cost_map.cy[inner[:, 0], inner[:, 1]]
    pts[-1] = np.asarray(goal_xy, dtype=float)[:2]
    lethal_for_los = lethal if not lethal[start] else np.zeros_like(lethal)
    simple = simplify_path(cost_map, pts, step_cost, lethal_for_los)
    return Path(
        waypoints=tuple((float(p[0]), float(p[1])) for p in simple),
        cells=tuple((int(a), int(b)) for a, b in chain),
        cost=float(g_goal),
        expansions=expansions,
    )


def truncate_polyline(
    waypoints: Sequence[Sequence[float]], length: float
) -> list[FloatArray]:
    """The first ``length`` [m] of a polyline."""
    w = [np.asarray(p, dtype=float)[:2] for p in waypoints]
    out = [w[0]]
    left = float(length)
    for a, b in zip(w[:-1], w[1:]):
        d = float(np.linalg.norm(b - a))
        if d >= left:
            out.append(a + (b - a) * (left / d if d > 0 else 0.0))
            return out
        out.append(b)
        left -= d
    return out


def path_blocked(
    cost_map: CostMap,
    waypoints: Sequence[Sequence[float]],
    obstacles: Sequence[Obstacle],
    params: PlannerParams = PlannerParams(),
) -> Obstacle | None:
    """The first obstacle whose inflated disk the polyline ``waypoints`` enters.

    The disk is shrunk by one grid cell (the planner's own discretisation). A path that starts
    inside a disk counts as blocked by it only if it goes deeper than where it starts (leaving
    an obstacle one is too close to is always allowed).
    """
    w = [np.asarray(p, dtype=float)[:2] for p in waypoints]
    if len(w) == 1:
        w = w * 2
    for obs in obstacles:
        c = np.asarray(obs.center, dtype=float)
        r = obs.radius + cost_map.robot_radius + params.robot_margin - cost_map.resolution
        d_start = float(np.linalg.norm(w[0] - c))
        limit = min(r, d_start - cost_map.resolution)
        for a, b in zip(w[:-1], w[1:]):
            ab = b - a
            denom = float(ab @ ab)
            s = 0.0 if denom == 0.0 else min(max(float((c - a) @ ab) / denom, 0.0), 1.0)
            if np.linalg.norm(a + s * ab - c) < limit:
                return obs
    return None
