"""Shapes of one structure, in the structure's own frame (centred on the origin, ground z = 0).

Each builder takes a ``numpy.random.Generator`` and optional fixed parameters; a parameter left
as ``None`` is drawn from the generator (so one seed gives one shape). It returns a
:class:`Shape`: the pieces and the parameters actually used.

- :func:`cabin`: a log cabin of any number of layers: even layers two beams along x, odd layers
  two along y, each resting on the end supports of the two below; the top layer may hold one
  beam only. The cell is the beam model's support spacing (``beam.xml``): with one beam
  length, the supports of crossing beams meet only there.
- :func:`wall`: cube walls, ``length`` columns by ``height`` levels, stacked or in running bond
  (every upper cube on two below; a cube whose centre would lie over no support is left out,
  so a full course above a shifted one loses its end cubes, which would rest on half a cube
  and topple), one or two rows deep; a row is a wall one level high.
- :func:`pyramid`: a cube pyramid, ``base`` cubes at the bottom and one fewer per level, each
  cube on two below, one or two rows deep.
- :func:`stairs`: cube columns of 1, 2, ... ``steps`` cubes.
- :func:`mixed`: beams and cubes together where the models allow it: a log cabin standing on
  four cube legs, or a log cabin with a cube on each support of its top layer.

Cubes of a row stand ``row_gap`` apart (the fingers close across the row, so they never enter
that gap); rows of a two-deep shape stand :data:`DEPTH_GAP` apart (the fingers do enter it).
The top cube of every column is red (the paper's "finished" top), the cubes under it blue.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from youbotsim.errors import ConfigError
from youbotsim.generate.parts import BEAM, Piece, beam_support_offset, cube_size
from youbotsim.site.fingers import SIDE_GAP_MIN

#: gap between the two rows of a two-deep cube shape [m]: a finger (14 mm thick) goes down
#: between the rows on each side of a cube, with its opening clearance and placement error
DEPTH_GAP = 0.04
#: range of the gap between neighbouring cubes of a row [m] (the fingers close across the row;
#: the gap only has to absorb placement error)
ROW_GAP_RANGE = (0.008, 0.016)


@dataclass(frozen=True)
class Shape:
    """One structure in its own frame.

    Attributes:
        kind: the builder's name.
        pieces: the parts.
        params: the parameters used (drawn or given), for the file's header.
    """

    kind: str
    pieces: tuple[Piece, ...]
    params: dict[str, Any] = field(default_factory=dict)


def _pick(rng: np.random.Generator, value: Any, choices: Any) -> Any:
    """``value``, or one of ``choices`` drawn from ``rng`` when it is None."""
    if value is not None:
        return value
    return choices[int(rng.integers(len(choices)))]


def _check(name: str, value: int, lo: int, hi: int) -> int:
    if not isinstance(value, (int, np.integer)) or not lo <= int(value) <= hi:
        raise ConfigError(f"--{name}", None, f"must be an integer in {lo}..{hi}, got {value!r}")
    return int(value)


def _row_gap(rng: np.random.Generator, gap: float | None) -> float:
    if gap is None:
        return round(float(rng.uniform(*ROW_GAP_RANGE)), 4)
    # parts side by side closer than SIDE_GAP_MIN are refused at run time (the second is
    # lowered against the first's face): such a file is refused here, not written
    if not SIDE_GAP_MIN <= gap <= 0.5:
        raise ConfigError("--gap", None, f"must be in {SIDE_GAP_MIN:g}..0.5 m (parts side by side closer "
                          f"than {SIDE_GAP_MIN * 1e3:g} mm are knocked over as the second is lowered), got {gap!r}")
    return float(gap)


def _rows(depth: int) -> list[float]:
    """y of the rows of a ``depth``-deep cube shape [m]."""
    if depth == 1:
        return [0.0]
    half = 0.5 * (cube_size() + DEPTH_GAP)
    return [-half, half]


def _cube_type(level: int, top: int) -> str:
    return "red_cube" if level == top else "blue_cube"


def cabin_pieces(layers: int, single_top: bool, z0: float = 0.0) -> list[Piece]:
    """The beams of a log cabin of ``layers`` layers whose bottom is at ``z0`` [m]."""
    s = beam_support_offset()
    h = BEAM.size[2]
    out = []
    for k in range(layers):
        z = z0 + 0.5 * h + k * h
        sides = (-s, s) if not (single_top and k == layers - 1) else (-s,)
        for i, c in enumerate(sides):
            tag = "ab"[i]
            if k % 2 == 0:
                out.append(Piece(f"l{k}_{tag}", BEAM.name, (0.0, c, z), 0.0))
            else:
                out.append(Piece(f"l{k}_{tag}", BEAM.name, (c, 0.0, z), 0.5 * math.pi))
    return out


def cabin(rng: np.random.Generator, layers: int | None = None, single_top: bool | None = None) -> Shape:
    """A log cabin (module docstring); ``layers`` 1..8 (drawn 1..6)."""
    layers = _check("layers", _pick(rng, layers, range(1, 7)), 1, 8)
    single_top = bool(_pick(rng, single_top, (False, False, True))) and layers > 1
    return Shape("cabin", tuple(cabin_pieces(layers, single_top)), {"layers": layers, "single_top": single_top})


def wall(rng: np.random.Generator, length: int | None = None, height: int | None = None,
         bond: str | None = None, depth: int | None = None, gap: float | None = None) -> Shape:
    """A cube wall (module docstring): ``length`` 1..12 columns, ``height`` 1..5 levels,
    ``bond`` ``stacked`` or ``running``, ``depth`` 1 or 2 rows."""
    length = _check("length", _pick(rng, length, range(2, 7)), 1, 12)
    height = _check("height", _pick(rng, height, range(1, 4)), 1, 5)
    bond = _pick(rng, bond, ("stacked", "running"))
    if bond not in ("stacked", "running"):
        raise ConfigError("--bond", None, f"must be stacked or running, got {bond!r}")
    if bond == "running" and length < 2 and height > 1:
        raise ConfigError("--length", None, "a running bond needs at least 2 columns")
    depth = _check("depth", _pick(rng, depth, (1, 1, 2)), 1, 2)
    gap = _row_gap(rng, gap)
    c = cube_size()
    p = c + gap
    pieces = []
    for r, y in enumerate(_rows(depth)):
        below: list[float] | None = None
        for k in range(height):
            shifted = bond == "running" and k % 2 == 1
            n = length - 1 if shifted else length
            xs = [(i - 0.5 * (length - 1) + (0.5 if shifted else 0.0)) * p for i in range(n)]
            if below is not None:
                # a cube whose centre lies over no support would topple (an end cube of a
                # full course on a shifted one rests on half a cube, its centre over the gap)
                xs = [x for x in xs if _rests_stably(x, below, c)]
            if not xs:
                break
            for i, x in enumerate(xs):
                pieces.append(Piece(f"r{r}_k{k}_c{i}", _cube_type(k, height - 1), (x, y, 0.5 * c + k * c)))
            below = xs
    return Shape("wall", tuple(pieces), {"length": length, "height": height, "bond": bond, "depth": depth, "gap": gap})


def _rests_stably(x: float, below: Sequence[float], c: float) -> bool:
    """Whether a cube of edge ``c`` centred at ``x`` (along the wall) on cubes centred at
    ``below`` has its centre inside the span it rests on, by
    :data:`~youbotsim.blueprint.stability.STABILITY_MARGIN` (the check
    ``validate --physical`` makes)."""
    from youbotsim.blueprint.stability import STABILITY_MARGIN

    spans = [(max(b, x) - 0.5 * c, min(b, x) + 0.5 * c) for b in below if abs(b - x) < c]
    if not spans:
        return False
    lo, hi = min(s[0] for s in spans), max(s[1] for s in spans)
    return lo + STABILITY_MARGIN <= x <= hi - STABILITY_MARGIN


def row(rng: np.random.Generator, length: int | None = None, gap: float | None = None) -> Shape:
    """A row of ``length`` 2..12 cubes on the ground, colours drawn."""
    length = _check("length", _pick(rng, length, range(2, 9)), 1, 12)
    gap = _row_gap(rng, gap)
    c = cube_size()
    pieces = []
    for i in range(length):
        colour = "red_cube" if rng.random() < 0.5 else "blue_cube"
        pieces.append(Piece(f"c{i}", colour, ((i - 0.5 * (length - 1)) * (c + gap), 0.0, 0.5 * c)))
    return Shape("row", tuple(pieces), {"length": length, "gap": gap})


def pyramid(rng: np.random.Generator, base: int | None = None, depth: int | None = None,
            gap: float | None = None) -> Shape:
    """A cube pyramid (module docstring): ``base`` 2..8 cubes, ``depth`` 1 or 2 rows."""
    base = _check("base", _pick(rng, base, range(2, 6)), 1, 8)
    depth = _check("depth", _pick(rng, depth, (1, 1, 2)), 1, 2)
    gap = _row_gap(rng, gap)
    c = cube_size()
    p = c + gap
    pieces = []
    for r, y in enumerate(_rows(depth)):
        for k in range(base):
            for i in range(base - k):
                x = (i - 0.5 * (base - 1) + 0.5 * k) * p
                pieces.append(Piece(f"r{r}_k{k}_c{i}", _cube_type(k, base - 1), (x, y, 0.5 * c + k * c)))
    return Shape("pyramid", tuple(pieces), {"base": base, "depth": depth, "gap": gap})


def stairs(rng: np.random.Generator, steps: int | None = None, gap: float | None = None) -> Shape:
    """Cube stairs: columns of 1, 2, ... ``steps`` (2..6) cubes, red tops."""
    steps = _check("steps", _pick(rng, steps, range(2, 5)), 1, 6)
    gap = _row_gap(rng, gap)
    c = cube_size()
    pieces = []
    for i in range(steps):
        x = (i - 0.5 * (steps - 1)) * (c + gap)
        for k in range(i + 1):
            pieces.append(Piece(f"s{i}_k{k}", _cube_type(k, i), (x, 0.0, 0.5 * c + k * c)))
    return Shape("stairs", tuple(pieces), {"steps": steps, "gap": gap})


def mixed(rng: np.random.Generator, variant: str | None = None, layers: int | None = None,
          legs: int | None = None) -> Shape:
    """Beams and cubes: ``variant`` ``legs`` (a log cabin of ``layers`` on four cube columns of
    ``legs`` cubes under its corners, where the beams' supports rest on them) or ``finials`` (a
    log cabin with a red cube on each support of its top layer)."""
    variant = _pick(rng, variant, ("legs", "finials"))
    if variant not in ("legs", "finials"):
        raise ConfigError("--variant", None, f"must be legs or finials, got {variant!r}")
    s = beam_support_offset()
    c = cube_size()
    if variant == "legs":
        layers = _check("layers", _pick(rng, layers, range(1, 4)), 1, 6)
        legs = _check("legs", _pick(rng, legs, (1, 2)), 1, 4)
        pieces = [Piece(f"leg{j}_k{k}", "blue_cube", (x, y, 0.5 * c + k * c))
                  for j, (x, y) in enumerate(((-s, -s), (s, -s), (s, s), (-s, s))) for k in range(legs)]
        pieces += cabin_pieces(layers, False, z0=legs * c)
        return Shape("mixed", tuple(pieces), {"variant": variant, "layers": layers, "legs": legs})
    layers = _check("layers", _pick(rng, layers, range(1, 5)), 1, 7)
    pieces = cabin_pieces(layers, False)
    z = layers * BEAM.size[2] + 0.5 * c
    pieces += [Piece(f"top{j}", "red_cube", (x, y, z))
               for j, (x, y) in enumerate(((-s, -s), (s, -s), (s, s), (-s, s)))]
    return Shape("mixed", tuple(pieces), {"variant": variant, "layers": layers})


#: the part types each kind is made of
KIND_TYPES: dict[str, tuple[str, ...]] = {
    "cabin": ("beam",), "wall": ("blue_cube", "red_cube"), "row": ("blue_cube", "red_cube"),
    "pyramid": ("blue_cube", "red_cube"), "stairs": ("blue_cube", "red_cube"),
    "mixed": ("beam", "blue_cube", "red_cube"),
}

#: builder of each single-structure kind
BUILDERS: dict[str, Callable[..., Shape]] = {
    "cabin": cabin, "wall": wall, "row": row, "pyramid": pyramid, "stairs": stairs, "mixed": mixed,
}
