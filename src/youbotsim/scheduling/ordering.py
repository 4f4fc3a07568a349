"""The physical-ordering scheduler core of Schoen & Rus, Sections II-III.

One :class:`OrderingState` is the scheduler state of one robot: the two constraint graphs
G_p = (V, E_p) and G_r = (V, E_r) of a :class:`~youbotsim.blueprint.Blueprint`, which parts are
placed, the part supply n(λ), the scores of eq. (2) and the demanding mass per assembly cell and
per part type. It is updated incrementally: a placement costs O(out-degree of the placed part),
independent of the size of the blueprint.

Edge direction (as in :mod:`youbotsim.blueprint`): ``(u, v)`` means *u before v*.

Placeability
    A part v is *placeable* when it is not placed, every predecessor of v in the current E_p and
    in E_r is placed, and ξ_s(v) = (n(λ_v) = 0) (eq. 1) is false. A part is *ready*
    (:meth:`OrderingState.is_ready`) when every predecessor in the blueprint's full E_p ∪ E_r is
    placed, whatever the supply: that is the physical-safety test for a part already in a
    robot's gripper when its type ran out.

Part supply (Section III-A, Algorithms 2 and 3)
    With ``supply_aware=True``, a message n(λ) = 0 moves every edge (v_i, v_j) of E_p with
    λ_{v_j} = λ from E_p into E_p^λ (Algorithm 2); n(λ) > 0 puts E_p^λ back into E_p
    (Algorithm 3). E_r is never touched. A repeated n(λ) = 0 for an already extinguished type is
    idempotent (a literal second run of Algorithm 2 would reset E_p^λ to ∅ and lose the edges).
    With ``supply_aware=False`` (the paper's "original" algorithm) the graphs are never changed,
    so the predecessors of extinguished parts keep their weight. In both modes ξ_s holds: parts
    that physically do not exist are never placeable and carry no demanding mass.

Score, eq. (2):  score(f(·), X) = Σ_{x∈X} (2^{f(x)/τ_x})^{-c_x}
    The paper leaves f, X and c_x loosely defined; this module uses:

    - X: for the priority of one part v, X = {v}; for the demanding mass of assembly robot i and
      type λ, X = the placeable parts of type λ in cell i (so the demanding mass is the summed
      priority of the work robot i could do now with a part of type λ). An extinguished type
      has no placeable parts, hence zero demanding mass.
    - f(x): how many other parts completing x affects, counted in the *current* graph
      E_p ∪ E_r (distinct parts; an edge in both graphs counts once). ``priority="direct"``
      (default): the direct successors of x; ``priority="descendants"``: all descendants of x.
      Counting E_r successors puts the hardest-to-reach area first (a part that many others
      would block is interior); counting E_p successors puts the parts that free the most work
      first (parallelism). Under Algorithm 2 the predecessors of an extinguished part lose its
      edge, so their f, hence their weight, drops.
    - τ_x: the assembly duration of x's type [s].
    - c_x = -τ_ref, with τ_ref the mean τ over all parts of the blueprint [s]. The sign makes a
      larger f/τ a larger score; the magnitude makes the exponent f·τ_ref/τ_x dimensionless, so
      the ranking does not depend on the unit of τ, and for equal τ the score is 2^f.

    Hence the score of a part is ``2 ** (f(x) * τ_ref / τ_x)``, and the Section III-B example
    comes out right: a task worth twice another (f_A = 2 f_B) that takes three times as long
    (τ_A = 3 τ_B) has the exponent (2/3)·f_B·τ_ref/τ_B < f_B·τ_ref/τ_B and is done after it.
    The exponent is capped at :data:`MAX_EXPONENT` so that huge blueprints with
    ``priority="descendants"`` stay within float range (parts above the cap tie).
"""

from __future__ import annotations

import heapq
import math
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable, Literal, Mapping, Sequence

from youbotsim.blueprint import Blueprint
from youbotsim.errors import ConfigError

Priority = Literal["direct", "descendants"]
#: the built-in definitions of f in eq. (2); others come from :func:`register_priority`
PRIORITIES: tuple[str, ...] = ("direct", "descendants")
MAX_EXPONENT = 1000.0  #: cap of f·τ_ref/τ in eq. (2); 2**1000 * 10**4 parts < float max


@dataclass(frozen=True)
class GraphView:
    """What an ordering policy of your own sees (:func:`register_priority`): the structure and
    its constraint graphs as the robot's scheduler has them now.

    Attributes:
        blueprint: the structure (parts, types with their τ, poses).
        gp_edges: the current E_p as (u, v) part ids, u before v (Algorithm 2 takes the edges
            into the parts of an extinguished type out while it is out).
        gr_edges: E_r, (u, v) likewise; never changed.
        extinguished: the types whose E_p in-edges are out now.
    """

    blueprint: Blueprint
    gp_edges: tuple[tuple[str, str], ...]
    gr_edges: tuple[tuple[str, str], ...]
    extinguished: frozenset[str]


#: a definition of f: every part id of the view's blueprint -> a finite number >= 0
PriorityFn = Callable[[GraphView], Mapping[str, float]]
_CUSTOM: dict[str, PriorityFn] = {}
#: the source each ``FILE.py:FUNCTION`` / ``MODULE:FUNCTION`` policy was loaded from: its sha256
_SOURCE_SHA256: dict[str, str] = {}


def _source_path(name: str) -> Path | None:
    """The file a ``FILE.py:FUNCTION`` or ``MODULE:FUNCTION`` policy comes from, as it is found
    now (None: a built-in or registered name, or a module without a file)."""
    if not isinstance(name, str) or ":" not in name:
        return None
    where = name.rpartition(":")[0]
    if where.endswith(".py"):
        return Path(where)
    import importlib.util

    try:
        spec = importlib.util.find_spec(where)
    except (ImportError, ValueError):
        return None
    origin = getattr(spec, "origin", None)
    return Path(origin) if origin and origin.endswith(".py") else None


def priority_source_now(name: str) -> str | None:
    """sha256 of the source file of the policy ``name`` as the file is now (None: no such file,
    or a built-in or registered policy): what resume compares with the record's."""
    import hashlib

    path = _source_path(name)
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest() if path is not None else None
    except OSError:
        return None


def priority_source(name: str) -> str | None:
    """sha256 of the source file the policy ``name`` was loaded from in this process (None: a
    built-in or registered policy): records keep it, so that resume runs a trial again after
    the file is edited."""
    return _SOURCE_SHA256.get(name)


def register_priority(name: str, fn: PriorityFn) -> None:
    """Make ``fn`` the definition of f in eq. (2) called ``name`` (``agent.priority=name``).

    ``fn(view)`` gets a :class:`GraphView` and returns f(x) for every part x: a finite number
    >= 0, larger = placed sooner among the parts placeable at the same time (the score is
    2^(f·τ_ref/τ_x)). It is called when the scheduler is made and again whenever the graphs
    change (a supply change under the supply-aware algorithm), not per placement. An ordering
    policy only ranks the parts that are placeable: it cannot break G_p, G_r or the supply.
    The command line names one as ``FILE.py:FUNCTION`` or ``MODULE:FUNCTION`` instead (loaded
    by :func:`resolve_priority`).

    Raises:
        ConfigError: a built-in name, a name that is not a word, or ``fn`` not callable.
    """
    if name in PRIORITIES:
        raise ConfigError("priority", name, "is a built-in definition of f; give yours another name")
    if not isinstance(name, str) or not name.strip() or any(c.isspace() for c in name):
        raise ConfigError("priority", str(name), "must be a name without spaces")
    if not callable(fn):
        raise ConfigError("priority", name, f"must be given a function, got {type(fn).__name__}")
    _CUSTOM[name] = fn


def resolve_priority(name: str) -> str:
    """``name`` if it is a built-in or registered definition of f; a ``FILE.py:FUNCTION`` or
    ``MODULE:FUNCTION`` is loaded and registered under that text first.

    Raises:
        ConfigError: an unknown name, or one that does not load (naming why).
    """
    if name in PRIORITIES or name in _CUSTOM:
        return name
    if not isinstance(name, str) or ":" not in name:
        known = ", ".join((*PRIORITIES, *sorted(_CUSTOM)))
        raise ConfigError("priority", str(name), f"must be one of {known}, or FILE.py:FUNCTION / MODULE:FUNCTION "
                                                 "(a policy of your own)")
    where, _, attr = name.rpartition(":")
    try:
        if where.endswith(".py"):
            import importlib.util

            path = Path(where)
            if not path.is_file():
                raise ConfigError("priority", name, f"{where}: no such file")
            spec = importlib.util.spec_from_file_location(f"youbotsim_priority_{path.stem}", path)
            assert spec is not None and spec.loader is not None
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)
        else:
            import importlib

            module = importlib.import_module(where)
        fn = getattr(module, attr)
    except ConfigError:
        raise
    except Exception as exc:  # noqa: BLE001 - the user's code: any failure is one line
        raise ConfigError("priority", name, f"does not load ({type(exc).__name__}: {exc})") from None
    if not callable(fn):
        raise ConfigError("priority", name, f"{attr} is not a function")
    _CUSTOM[name] = fn
    digest = priority_source_now(name)  # the file just loaded (a module's: the one it was found in)
    if digest is not None:
        _SOURCE_SHA256[name] = digest
    return name


class OrderingState:
    """Scheduler state of one robot over a blueprint.

    Args:
        blueprint: the structure.
        supply_aware: run Algorithms 2 and 3 on supply changes (False = the original
            algorithm, which only applies ξ_s).
        priority: definition of f in eq. (2): ``"direct"`` or ``"descendants"``.
        available: initial availability per type (n(λ) > 0); default from the blueprint's
            initial supply counts.
        cell_of: the assembly cell (robot name) of each part; parts without a cell count in
            no demanding mass. Can be changed later with :meth:`set_cells`.
    """

    def __init__(
        self,
        blueprint: Blueprint,
        *,
        supply_aware: bool = True,
        priority: str = "direct",
        available: Mapping[str, bool] | None = None,
        cell_of: Mapping[str, str] | None = None,
    ) -> None:
        resolve_priority(priority)
        self.blueprint = blueprint
        self.supply_aware = supply_aware
        self.priority = priority
        ids = blueprint.ids
        self.ids: tuple[str, ...] = ids
        self._index: dict[str, int] = {pid: i for i, pid in enumerate(ids)}
        n = len(ids)
        self._type: list[str] = [p.type for p in blueprint.parts]
        self._tau: list[float] = [blueprint.part_types[t].tau for t in self._type]
        self.tau_ref: float = math.fsum(self._tau) / n if n else 1.0
        idx = self._index
        # Full (blueprint) graphs, as index lists. Duplicate edges are ignored.
        self._pred_p0: list[list[int]] = [sorted({idx[u] for u in p.depends_on}) for p in blueprint.parts]
        self._pred_r: list[list[int]] = [sorted({idx[u] for u in p.reach_first}) for p in blueprint.parts]
        self._succ_p0: list[list[int]] = [[] for _ in range(n)]
        self._succ_r: list[list[int]] = [[] for _ in range(n)]
        for v in range(n):
            for u in self._pred_p0[v]:
                self._succ_p0[u].append(v)
            for u in self._pred_r[v]:
                self._succ_r[u].append(v)
        # Current E_p: an edge (u, v) of the blueprint's E_p is current unless v's type is in
        # _removed (its edges then live in E_p^λ).
        self._removed: set[str] = set()  # types whose in-edges are in E_p^λ
        self._parts_of_type: dict[str, list[int]] = defaultdict(list)
        for v, t in enumerate(self._type):
            self._parts_of_type[t].append(v)
        self.placed: list[bool] = [False] * n
        self.n_placed = 0
        # Unplaced-predecessor counters: current E_p, E_r, and the full E_p ∪ E_r.
        self._cnt_p: list[int] = [len(x) for x in self._pred_p0]
        self._cnt_r: list[int] = [len(x) for x in self._pred_r]
        self._cnt_all: list[int] = [len(set(a) | set(b)) for a, b in zip(self._pred_p0, self._pred_r)]
        self._pred_all: list[list[int]] = [sorted(set(a) | set(b)) for a, b in zip(self._pred_p0, self._pred_r)]
        self._succ_all: list[list[int]] = [sorted(set(a) | set(b)) for a, b in zip(self._succ_p0, self._succ_r)]
        if available is None:
            available = {name: pt.supply > 0 for name, pt in blueprint.part_types.items()}
        self._available: dict[str, bool] = {name: bool(available.get(name, False)) for name in blueprint.part_types}
        # Cells and demanding mass (no part has a cell until set_cells).
        self._cell: list[str | None] = [None] * n
        self._placeable: dict[tuple[str, str], set[int]] = defaultdict(set)
        self._heap: dict[tuple[str, str], list[tuple[float, int, int]]] = defaultdict(list)
        self._dm_cache: dict[tuple[str, str], float] = {}
        # Scores.
        self._exp: list[float] = [0.0] * n
        self._score: list[float] = [1.0] * n
        self._version: list[int] = [0] * n
        self._recompute_all_f()
        if cell_of is not None:
            self.set_cells(cell_of)
        # E_p^λ of Algorithm 2, kept explicitly for inspection.
        self.ep_lambda: dict[str, list[tuple[str, str]]] = {}
        for t, ok in self._available.items():
            if not ok:
                self.set_available(t, False, force=True)

    # ------------------------------------------------------------------ graphs
    def _edge_current(self, v: int) -> bool:
        """Whether the E_p edges into v are in the current E_p."""
        return self._type[v] not in self._removed

    def current_gp_edges(self) -> list[tuple[str, str]]:
        """The current E_p as (u, v) id pairs (u before v)."""
        ids = self.ids
        return [(ids[u], ids[v]) for v in range(len(ids)) if self._edge_current(v) for u in self._pred_p0[v]]

    def gr_edges(self) -> list[tuple[str, str]]:
        """E_r as (u, v) id pairs; never modified."""
        ids = self.ids
        return [(ids[u], ids[v]) for v in range(len(ids)) for u in self._pred_r[v]]

    def _current_succ(self, u: int) -> list[int]:
        """Distinct successors of u in the current E_p ∪ E_r."""
        if not self._removed:
            return self._succ_all[u]
        r = set(self._succ_r[u])
        r.update(v for v in self._succ_p0[u] if self._edge_current(v))
        return sorted(r)

    def _recompute_all_f(self) -> None:
        """f, hence the score, of every part from the current graphs."""
        n = len(self.ids)
        if self.priority == "direct":
            f: Sequence[float] = [len(self._current_succ(u)) for u in range(n)]
        elif self.priority == "descendants":
            f = self._descendant_counts()
        else:
            f = self._custom_f()
        for v in range(n):
            self._set_exponent(v, f[v] * self.tau_ref / self._tau[v])

    def _custom_f(self) -> list[float]:
        """f of every part from the registered policy :attr:`priority` (checked)."""
        view = GraphView(self.blueprint, tuple(self.current_gp_edges()), tuple(self.gr_edges()),
                         frozenset(self._removed))
        where = f"agent.priority {self.priority!r}"
        try:
            out = _CUSTOM[self.priority](view)
            values = dict(out)
        except ConfigError:
            raise
        except Exception as exc:  # noqa: BLE001 - the user's code: any failure is one line
            raise ConfigError(where, None, f"failed ({type(exc).__name__}: {exc})") from None
        extra = sorted(set(values) - set(self._index), key=str)
        if extra:
            raise ConfigError(where, str(extra[0]), "is not a part of the blueprint")
        f = []
        for pid in self.ids:
            if pid not in values:
                raise ConfigError(where, pid, "no f for this part (return one for every part)")
            try:
                x = float(values[pid])
            except (TypeError, ValueError):
                x = math.nan
            if not (math.isfinite(x) and x >= 0.0):
                raise ConfigError(where, pid, f"f must be a finite number >= 0, got {values[pid]!r}")
            f.append(x)
        return f

    def _descendant_counts(self) -> list[int]:
        """Number of descendants of each part in the current E_p ∪ E_r (bitset DP)."""
        n = len(self.ids)
        succ = [self._current_succ(u) for u in range(n)]
        indeg = [0] * n
        for u in range(n):
            for v in succ[u]:
                indeg[v] += 1
        order = [u for u in range(n) if indeg[u] == 0]
        i = 0
        while i < len(order):
            u = order[i]
            i += 1
            for v in succ[u]:
                indeg[v] -= 1
                if indeg[v] == 0:
                    order.append(v)
        desc = [0] * n
        for u in reversed(order):
            d = 0
            for v in succ[u]:
                d |= desc[v] | (1 << v)
            desc[u] = d
        return [d.bit_count() for d in desc]

    def _set_exponent(self, v: int, e: float) -> None:
        """Set v's exponent of eq. (2) (capped) and its score; re-queue v in its cell's heap."""
        e = min(e, MAX_EXPONENT)
        if e == self._exp[v] and self._version[v] > 0:
            return
        self._exp[v] = e
        self._score[v] = 2.0**e
        self._version[v] += 1
        cell = self._cell[v]
        if cell is not None and self.is_placeable_index(v):
            key = (cell, self._type[v])
            heapq.heappush(self._heap[key], (-e, v, self._version[v]))
            self._dm_cache.pop(key, None)

    # ------------------------------------------------------------------ queries
    def index(self, part_id: str) -> int:
        """The part's position in the blueprint order."""
        return self._index[part_id]

    def is_placed(self, part_id: str) -> bool:
        """The part was placed, as far as this robot knows."""
        return self.placed[self._index[part_id]]

    def available(self, part_type: str) -> bool:
        """n(λ) > 0, as far as this robot knows."""
        return self._available[part_type]

    def xi_s(self, part_id: str) -> bool:
        """ξ_s(v) of eq. (1): the supply of v's type is extinguished."""
        return not self._available[self._type[self._index[part_id]]]

    def is_placeable_index(self, v: int) -> bool:
        """:meth:`is_placeable` of the part at index ``v``."""
        return (
            not self.placed[v]
            and self._cnt_r[v] == 0
            and (self._cnt_p[v] == 0 if self._edge_current(v) else True)
            and self._available[self._type[v]]
        )

    def is_placeable(self, part_id: str) -> bool:
        """Not placed, all current E_p and all E_r predecessors placed, and ξ_s false."""
        return self.is_placeable_index(self._index[part_id])

    def is_ready(self, part_id: str) -> bool:
        """Not placed and every predecessor in the full E_p ∪ E_r placed (supply ignored)."""
        v = self._index[part_id]
        return not self.placed[v] and self._cnt_all[v] == 0

    def placeable(self) -> list[str]:
        """All placeable parts, in blueprint order (O(n): for tests and logging)."""
        return [self.ids[v] for v in range(len(self.ids)) if self.is_placeable_index(v)]

    def score(self, part_id: str) -> float:
        """Eq. (2) with X = {v}: 2^(f(v)·τ_ref/τ_v)."""
        return self._score[self._index[part_id]]

    def exponent(self, part_id: str) -> float:
        """f(v)·τ_ref/τ_v, the base-2 logarithm of :meth:`score`."""
        return self._exp[self._index[part_id]]

    def f(self, part_id: str) -> float:
        """f(v): affected parts under the chosen priority, in the current graph (a whole
        number for the built-in ones)."""
        v = self._index[part_id]
        x = self._exp[v] * self._tau[v] / self.tau_ref
        return round(x) if self.priority in PRIORITIES else x

    # ------------------------------------------------------------------ cells
    def set_cells(self, cell_of: Mapping[str, str]) -> None:
        """Assign parts to assembly cells (robot names); unlisted parts belong to no cell."""
        self._cell = [cell_of.get(pid) for pid in self.ids]
        self._placeable.clear()
        self._heap.clear()
        self._dm_cache.clear()
        for v in range(len(self.ids)):
            self._add_if_placeable(v)

    def cell(self, part_id: str) -> str | None:
        """The robot whose cell holds the part (None: no cell)."""
        return self._cell[self._index[part_id]]

    def cell_parts(self, cell: str) -> list[str]:
        """The parts of ``cell``, in blueprint order."""
        return [self.ids[v] for v, c in enumerate(self._cell) if c == cell]

    def _add_if_placeable(self, v: int) -> None:
        c = self._cell[v]
        if c is None or not self.is_placeable_index(v):
            return
        key = (c, self._type[v])
        s = self._placeable[key]
        if v not in s:
            s.add(v)
            heapq.heappush(self._heap[key], (-self._exp[v], v, self._version[v]))
            self._dm_cache.pop(key, None)

    def _discard(self, v: int) -> None:
        c = self._cell[v]
        if c is None:
            return
        key = (c, self._type[v])
        s = self._placeable.get(key)
        if s is not None and v in s:
            s.discard(v)
            self._dm_cache.pop(key, None)

    def placeable_in(self, cell: str, part_type: str) -> list[str]:
        """Placeable parts of ``part_type`` in ``cell``, best score first (ties: blueprint order)."""
        vs = sorted(self._placeable.get((cell, part_type), ()), key=lambda v: (-self._exp[v], v))
        return [self.ids[v] for v in vs]

    def best_in(self, cell: str, part_type: str, exclude: Iterable[str] = ()) -> str | None:
        """The placeable part of ``part_type`` in ``cell`` with the highest score, or None."""
        key = (cell, part_type)
        heap = self._heap.get(key)
        s = self._placeable.get(key)
        if not heap or not s:
            return None
        excl = {self._index[p] for p in exclude}
        # Pop stale entries; then scan the (few) top entries for an unexcluded one.
        while heap and (heap[0][1] not in s or heap[0][2] != self._version[heap[0][1]]):
            heapq.heappop(heap)
        if not excl:
            return self.ids[heap[0][1]] if heap else None
        cands = [v for v in s if v not in excl]
        return self.ids[min(cands, key=lambda v: (-self._exp[v], v))] if cands else None

    def demanding_mass(self, cell: str, part_type: str) -> float:
        """Eq. (2) with X = placeable parts of ``part_type`` in ``cell``."""
        key = (cell, part_type)
        dm = self._dm_cache.get(key)
        if dm is None:
            dm = math.fsum(self._score[v] for v in self._placeable.get(key, ()))
            self._dm_cache[key] = dm
        return dm

    def demanding_masses(self, cell: str) -> dict[str, float]:
        """Demanding mass of ``cell`` per part type (every type of the blueprint)."""
        return {t: self.demanding_mass(cell, t) for t in self.blueprint.part_types}

    def cell_demanding_mass(self, cell: str) -> float:
        """Total demanding mass of ``cell`` over all types."""
        return math.fsum(self.demanding_masses(cell).values())

    def available_work(self, cell: str) -> float:
        """Σ τ [s] of the placeable parts of ``cell``: the work it could do now (for logging)."""
        return math.fsum(
            self._tau[v] for (c, _), vs in self._placeable.items() if c == cell for v in vs
        )

    def ready_in(self, cell: str, part_type: str) -> list[str]:
        """Ready parts (see :meth:`is_ready`) of ``part_type`` in ``cell``, best score first."""
        vs = [
            v
            for v in self._parts_of_type.get(part_type, ())
            if self._cell[v] == cell and not self.placed[v] and self._cnt_all[v] == 0
        ]
        vs.sort(key=lambda v: (-self._exp[v], v))
        return [self.ids[v] for v in vs]

    def next_up(self, cell: str, part_type: str, in_placement: Iterable[str]) -> list[str]:
        """Parts of ``part_type`` in ``cell`` that are not ready yet but will be once the
        parts ``in_placement`` (being placed right now, by any robot) are placed: unplaced,
        not themselves in placement, type in stock, and every predecessor in the full
        E_p ∪ E_r placed or in placement, at least one of them in placement. Best score first."""
        going = {self._index[p] for p in in_placement if p in self._index}
        if not going or not self._available.get(part_type, False):
            return []
        vs = [
            v
            for v in self._parts_of_type.get(part_type, ())
            if self._cell[v] == cell and not self.placed[v] and v not in going and self._cnt_all[v] > 0
            and all(self.placed[u] or u in going for u in self._pred_all[v])
        ]
        vs.sort(key=lambda v: (-self._exp[v], v))
        return [self.ids[v] for v in vs]

    # ------------------------------------------------------------------ updates
    def place(self, part_id: str) -> list[str]:
        """Record that ``part_id`` was placed; returns the parts that became placeable.

        Cost O(out-degree of the part). Placing a part that is already placed is a no-op
        (messages may arrive twice). Placing a part that is not ready is allowed (the world
        decides what happened) but is the caller's error to avoid.
        """
        v = self._index[part_id]
        if self.placed[v]:
            return []
        self._discard(v)
        self.placed[v] = True
        self.n_placed += 1
        newly: list[str] = []
        for w in self._succ_p0[v]:
            self._cnt_p[w] -= 1
        for w in self._succ_r[v]:
            self._cnt_r[w] -= 1
        for w in self._succ_all[v]:
            self._cnt_all[w] -= 1
            if self.is_placeable_index(w):
                self._add_if_placeable(w)
                newly.append(self.ids[w])
        # f of unplaced parts is unchanged: an unplaced part has no placed successor, and every
        # unplaced ancestor of v would be a predecessor path through placed parts (impossible).
        return newly

    def set_available(self, part_type: str, available: bool, *, force: bool = False) -> None:
        """Receive n(λ) = 0 (``available=False``) or n(λ) > 0 for ``part_type``.

        Applies ξ_s and, when supply-aware, Algorithm 2 or 3. Idempotent.
        """
        if part_type not in self._available:
            raise ConfigError("supply", part_type, "is not a part type of the blueprint")
        if self._available[part_type] == available and not force:
            return
        self._available[part_type] = available
        vs = self._parts_of_type[part_type]
        if self.supply_aware:
            if not available and part_type not in self._removed:
                # Algorithm 2: E_p^λ <- edges (v_i, v_j) of E_p with λ_{v_j} = λ; E_p -= E_p^λ.
                self.ep_lambda[part_type] = [(self.ids[u], self.ids[v]) for v in vs for u in self._pred_p0[v]]
                self._removed.add(part_type)
                self._on_edges_changed(vs)
            elif available and part_type in self._removed:
                # Algorithm 3: E_p <- E_p ∪ E_p^λ.
                self._removed.discard(part_type)
                self.ep_lambda.pop(part_type, None)
                self._on_edges_changed(vs)
        for v in vs:
            if available:
                self._add_if_placeable(v)
            else:
                self._discard(v)

    def _on_edges_changed(self, targets: Sequence[int]) -> None:
        """Update f after the E_p edges into ``targets`` left or re-entered E_p."""
        if self.priority != "direct":
            self._recompute_all_f()
            return
        sources = sorted({u for v in targets for u in self._pred_p0[v]})
        for u in sources:
            self._set_exponent(u, len(self._current_succ(u)) * self.tau_ref / self._tau[u])

    @property
    def complete(self) -> bool:
        """Every part is placed."""
        return self.n_placed == len(self.ids)
