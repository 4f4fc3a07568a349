"""The constraint graphs G_p and G_r as graphs: cycle search and a deterministic placement order.

Edge direction as in :mod:`youbotsim.blueprint.model`: ``(u, v)`` means *u before v*.
"""

from __future__ import annotations

import heapq
from typing import Iterable, Sequence

from youbotsim.blueprint.model import Blueprint


def find_cycle(nodes: Sequence[str], edges: Iterable[tuple[str, str]]) -> list[str] | None:
    """A directed cycle of the graph, or None if it is acyclic.

    Args:
        nodes: node ids; the search starts from them in this order (deterministic result).
        edges: (u, v) pairs, u -> v. Edges naming unknown nodes are ignored.

    Returns:
        ``[a, b, ..., a]`` (first node repeated at the end) with every consecutive pair an
        edge, or None. Iterative, so deep graphs do not hit the recursion limit.
    """
    succ: dict[str, list[str]] = {n: [] for n in nodes}
    for u, v in edges:
        if u in succ and v in succ:
            succ[u].append(v)
    state = dict.fromkeys(succ, 0)  # 0 new, 1 on the stack, 2 done
    for root in nodes:
        if state[root]:
            continue
        path = [root]
        iters = [iter(succ[root])]
        state[root] = 1
        while iters:
            nxt = next(iters[-1], None)
            if nxt is None:
                state[path.pop()] = 2
                iters.pop()
            elif state[nxt] == 1:
                return path[path.index(nxt):] + [nxt]
            elif state[nxt] == 0:
                state[nxt] = 1
                path.append(nxt)
                iters.append(iter(succ[nxt]))
    return None


def topological_order(blueprint: Blueprint, graph: str = "both") -> tuple[str, ...]:
    """A placement order that respects the chosen graph(s).

    Args:
        blueprint: a validated blueprint.
        graph: ``"p"`` (G_p), ``"r"`` (G_r) or ``"both"`` (G_p ∪ G_r).

    Returns:
        All part ids; among the parts available at each step the earliest in file order comes
        first (Kahn's algorithm with a heap), so the result is deterministic.

    Raises:
        ValueError: unknown ``graph`` or the graph has a cycle.
    """
    if graph not in ("p", "r", "both"):
        raise ValueError(f"graph must be 'p', 'r' or 'both', got {graph!r}")
    index = {p.id: i for i, p in enumerate(blueprint.parts)}
    succ: list[list[int]] = [[] for _ in blueprint.parts]
    indeg = [0] * len(blueprint.parts)
    for p in blueprint.parts:
        preds = set()
        if graph in ("p", "both"):
            preds.update(p.depends_on)
        if graph in ("r", "both"):
            preds.update(p.reach_first)
        for u in preds:
            succ[index[u]].append(index[p.id])
            indeg[index[p.id]] += 1
    heap = [i for i, d in enumerate(indeg) if d == 0]
    heapq.heapify(heap)
    order: list[str] = []
    while heap:
        i = heapq.heappop(heap)
        order.append(blueprint.parts[i].id)
        for j in succ[i]:
            indeg[j] -= 1
            if indeg[j] == 0:
                heapq.heappush(heap, j)
    if len(order) != len(blueprint.parts):
        raise ValueError(f"blueprint {blueprint.name!r}: the graph has a cycle")
    return tuple(order)
