"""Generate a blueprint: shapes turned, shifted and set on one site, linked by G_p and G_r.

:func:`generate` draws everything from ``numpy.random.default_rng(seed)``, so one seed (and one
set of options) gives one file. Steps:

1. the structures: one shape of the kind (:mod:`~youbotsim.generate.shapes`), or for ``site``
   ``structures`` shapes of the ``kinds`` given, or else of kinds drawn among
   :data:`ONE_MOUNT_KINDS` that share one grip width (beams or cubes: one finger mount);
2. each turned by its ``yaw`` and shifted by its ``offset`` (drawn unless given), the
   structures of a site kept :func:`site_gap` apart (outline to outline: a robot's placement
   station in front of one structure stays clear of the next);
3. G_p from the geometry (:func:`~youbotsim.blueprint.support_relations`: each part depends on
   exactly what it rests on), G_r from reachability (:func:`~youbotsim.generate.reach.reach_first`),
   which also refuses a part that no station reaches;
4. validated (:func:`~youbotsim.blueprint.validate_blueprint`) and written as YAML
   (:func:`to_yaml`), which loads back to the same blueprint.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from youbotsim.blueprint import Blueprint, Part, PartType, Pose, part_boxes, support_relations, validate_blueprint
from youbotsim.errors import BlueprintError, ConfigError
from youbotsim.generate.parts import PART_TYPES, Piece
from youbotsim.generate.reach import ReachModel, default_reach_model, reach_first
from youbotsim.generate.shapes import BUILDERS, KIND_TYPES, Shape
from youbotsim.limits import NAME_MAX_CHARS, check_bound

#: every kind :func:`generate` makes
KINDS = tuple(BUILDERS) + ("site",)
#: kinds a ``site`` may be given (``kinds`` option)
SITE_KINDS = ("cabin", "wall", "row", "pyramid", "stairs", "mixed")


def grip_widths(kind: str) -> tuple[float, ...]:
    """The grip widths of the part types of a single-structure ``kind`` [m], sorted."""
    return tuple(sorted({PART_TYPES[t].grip_width for t in KIND_TYPES[kind]}))


#: kinds whose parts one finger mount grips (the team scene sets one mount for every robot:
#: the beam's 24 mm grip and the 40 mm cubes need two, so ``mixed`` is for the blueprint layer
#: and the abstract simulator, not for the physics team)
ONE_MOUNT_KINDS = tuple(k for k in SITE_KINDS if len(grip_widths(k)) == 1)
#: kinds the physics team can build: the one-mount kinds and sites drawn from them
PHYSICS_KINDS = ONE_MOUNT_KINDS + ("site",)
#: offsets of a single structure are drawn in a disc of this radius [m] unless given
OFFSET_RADIUS = 1.0
#: placement attempts for a site's structures before giving up
SITE_ATTEMPTS = 200
#: extra parts of each type in the cache (a knocked or dropped part is out of play)
DEFAULT_SPARES = 1
#: most spares per type (a bound on the input; the physical checks judge whether the cache holds them)
SPARES_MAX = 100


@dataclass(frozen=True)
class Placed:
    """One structure of a generated site.

    Attributes:
        shape: the shape in its own frame; yaw [rad] and offset (x, y) [m]: how it was set.
    """

    shape: Shape
    yaw: float
    offset: tuple[float, float]


@dataclass(frozen=True)
class Generated:
    """A generated blueprint and how it was made.

    Attributes:
        blueprint: the validated blueprint.
        kind: the requested kind; seed: the seed; structures: what was placed;
        options: the options given (None: drawn).
    """

    blueprint: Blueprint
    kind: str
    seed: int
    structures: tuple[Placed, ...]
    options: Mapping[str, Any] = field(default_factory=dict)


def site_gap(model: ReachModel) -> float:
    """Outline-to-outline distance kept between a site's structures [m]: a placement station
    (joint 1 ``place_reach`` from a grasp point at most half a cube inside the outline, the base
    behind it) plus the navigator's margin on both sides."""
    return model.place_reach + model.j1_x + model.base_half[0] + 0.1


def _radius(shape: Shape) -> float:
    """Radius of the shape's outline about its origin [m] (box corners in plan)."""
    r = 0.0
    for p in shape.pieces:
        sx, sy = (0.5 * v for v in PART_TYPES[p.type].size[:2])
        r = max(r, math.hypot(p.position[0], p.position[1]) + math.hypot(sx, sy))
    return r


def _shape_params(kind: str) -> tuple[str, ...]:
    """The parameters of ``kind``'s shape builder (:data:`~youbotsim.generate.shapes.BUILDERS`)."""
    import inspect

    return tuple(n for n in inspect.signature(BUILDERS[kind]).parameters if n != "rng")


def _shape(kind: str, rng: np.random.Generator, options: Mapping[str, Any]) -> Shape:
    """The shape of ``kind`` with the options its builder takes (others ignored)."""
    names = _shape_params(kind)
    return BUILDERS[kind](rng, **{k: v for k, v in options.items() if k in names and v is not None})


#: the options of every kind (a shape's own come from its builder's parameters); ``site``
#: draws its structures' shapes and turns
COMMON_OPTIONS = ("yaw", "offset", "spares")
SITE_OPTIONS = ("offset", "spares", "structures", "kinds")


def kind_options(kind: str) -> tuple[str, ...]:
    """The options ``kind`` takes (the others would be ignored, so they are refused)."""
    return SITE_OPTIONS if kind == "site" else COMMON_OPTIONS + _shape_params(kind)


def _check_options(kind: str, options: dict[str, Any]) -> None:
    """Refuse an option ``kind`` does not take; ``legs`` (cubes per leg of ``mixed``) asks for the
    ``legs`` variant when none is given, and is refused with ``finials``."""
    takes = kind_options(kind)
    for key, value in options.items():
        if value is not None and key not in takes:
            flag = "--" + key.replace("_", "-")
            shown = ", ".join("--" + k.replace("_", "-") for k in takes)
            raise ConfigError(flag, None, f"does not apply to {kind} (it takes {shown})")
    if kind == "mixed" and options.get("legs") is not None:
        if options.get("variant") is None:
            options["variant"] = "legs"
        elif options["variant"] != "legs":
            raise ConfigError("--legs", None, f"applies to the legs variant of mixed, not to {options['variant']}")


def _check_name(name: Any) -> None:
    """``name`` can be a blueprint's name (as :func:`~youbotsim.blueprint.load_blueprint` reads
    it back): one line of printable text, not blank, at most ``NAME_MAX_CHARS`` characters."""
    if not isinstance(name, str) or not name.strip():
        raise ConfigError("--name", None, f"must be a non-empty string, got {name!r:.60}")
    if len(name) > NAME_MAX_CHARS or not name.isprintable():
        raise ConfigError("--name", None, f"must be one line of printable text of at most {NAME_MAX_CHARS} "
                                          f"characters, got {name!r:.60}")


def _check_offset(offset: Any) -> None:
    """``offset`` is ``None`` or two finite numbers (x, y) [m]."""
    if offset is None:
        return
    try:
        ok = len(offset) == 2 and all(math.isfinite(float(v)) for v in offset)
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ConfigError("--offset", None, f"must be two finite numbers X,Y [m], got {offset!r:.60}")
    from youbotsim.blueprint.validate import MAX_COORDINATE

    if math.hypot(float(offset[0]), float(offset[1])) > MAX_COORDINATE - OFFSET_RADIUS:
        raise ConfigError("--offset", None, f"must lie within {MAX_COORDINATE - OFFSET_RADIUS:g} m of the origin "
                                            f"(a blueprint's parts lie within {MAX_COORDINATE:g} m), got {offset!r:.60}")


def _yaw(rng: np.random.Generator, yaw: float | None) -> float:
    if yaw is None:
        return round(float(rng.uniform(-math.pi, math.pi)), 4)
    if not math.isfinite(yaw) or abs(yaw) > 2 * math.pi:
        raise ConfigError("--yaw", None, f"must be a finite angle within 2 pi rad, got {yaw!r}")
    return float(yaw)


def _structures(kind: str, rng: np.random.Generator, options: Mapping[str, Any], model: ReachModel) -> list[Placed]:
    """The structures of the blueprint, turned and shifted (module docstring, steps 1-2)."""
    offset = options.get("offset")
    if kind != "site":
        shape = _shape(kind, rng, options)
        yaw = _yaw(rng, options.get("yaw"))
        if offset is None:
            r, a = OFFSET_RADIUS * math.sqrt(float(rng.random())), float(rng.uniform(-math.pi, math.pi))
            offset = (round(r * math.cos(a), 4), round(r * math.sin(a), 4))
        return [Placed(shape, yaw, (float(offset[0]), float(offset[1])))]
    n = options.get("structures")
    n = int(rng.integers(2, 4)) if n is None else int(n)
    if not 1 <= n <= 8:
        raise ConfigError("--structures", None, f"must be in 1..8, got {n}")
    kinds = options.get("kinds")
    for k in kinds or ():
        if k not in SITE_KINDS:
            raise ConfigError("--kinds", k, f"expected some of {', '.join(SITE_KINDS)}")
    if not kinds:  # one finger mount for the whole site: draw a grip width, then kinds of it
        widths = sorted({grip_widths(k)[0] for k in ONE_MOUNT_KINDS})
        width = widths[int(rng.integers(len(widths)))]
        kinds = tuple(k for k in ONE_MOUNT_KINDS if grip_widths(k) == (width,))
    shapes = [_shape(str(kinds[int(rng.integers(len(kinds)))]), rng, {}) for _ in range(n)]
    gap = site_gap(model)
    centre = (0.0, 0.0) if offset is None else (float(offset[0]), float(offset[1]))
    placed: list[Placed] = []
    for shape in shapes:
        r = _radius(shape)
        for attempt in range(SITE_ATTEMPTS):
            spread = 0.5 * gap * n + 0.02 * attempt
            x = round(centre[0] + float(rng.uniform(-spread, spread)), 4)
            y = round(centre[1] + float(rng.uniform(-spread, spread)), 4)
            if all(math.hypot(x - q.offset[0], y - q.offset[1]) >= r + _radius(q.shape) + gap for q in placed):
                placed.append(Placed(shape, _yaw(rng, None), (x, y)))
                break
        else:  # pragma: no cover - the spread grows until they fit
            raise ConfigError("generate", "site", f"could not place {n} structures apart")
    return placed


def _blueprint(name: str, description: str, structures: Sequence[Placed], spares: int) -> Blueprint:
    """The parts of every structure with their G_p edges (no G_r yet)."""
    pieces: list[Piece] = []
    for k, st in enumerate(structures):
        prefix = f"s{k}_" if len(structures) > 1 else ""
        for p in st.shape.pieces:
            q = p.moved(st.yaw, st.offset)
            pieces.append(dataclasses.replace(q, name=prefix + q.name,
                                              position=tuple(round(v, 6) for v in q.position),
                                              yaw=round(q.yaw, 6)))
    counts: dict[str, int] = {}
    for p in pieces:
        counts[p.type] = counts.get(p.type, 0) + 1
    types = {t: dataclasses.replace(PART_TYPES[t], supply=counts[t] + spares) for t in PART_TYPES if t in counts}
    parts = tuple(Part(p.name, p.type, Pose.from_yaw(p.position, p.yaw)) for p in pieces)
    bare = Blueprint(name, "<generated>", types, parts, description)
    rests_on, _ = support_relations(bare)
    parts = tuple(dataclasses.replace(p, depends_on=tuple(rests_on.get(p.id, ()))) for p in parts)
    return Blueprint(name, "<generated>", types, parts, description)


def generate(kind: str, seed: int, options: Mapping[str, Any] | None = None, *, name: str | None = None,
             model: ReachModel | None = None) -> Generated:
    """Generate a blueprint of ``kind`` (:data:`KINDS`) from ``seed``.

    Args:
        kind: what to build.
        seed: the seed of the one ``numpy.random.Generator`` every choice is drawn from.
        options: fixed parameters (``None`` values are drawn): ``yaw`` [rad], ``offset`` (x, y)
            [m], ``spares`` (per type), a shape's own parameters (:mod:`~youbotsim.generate.shapes`),
            and for ``site`` ``structures`` and ``kinds``.
        name: the blueprint's name (default ``KIND-SEED``).
        model: the robot numbers of the reach rule (default: the youBot).

    Raises:
        ConfigError: an unknown kind or a bad option; a part no robot could place (names it).
    """
    if kind not in KINDS:
        raise ConfigError("generate", kind, f"unknown kind; expected one of {', '.join(KINDS)}")
    check_bound(seed, "seed", "--seed", integer=True)
    if name is not None:
        _check_name(name)
    options = dict(options or {})
    _check_options(kind, options)
    _check_offset(options.get("offset"))
    model = model or default_reach_model()
    rng = np.random.default_rng(int(seed))
    structures = _structures(kind, rng, options, model)
    spares = options.get("spares")
    spares = DEFAULT_SPARES if spares is None else int(spares)
    if not 0 <= spares <= SPARES_MAX:
        raise ConfigError("--spares", None, f"must be from 0 to {SPARES_MAX} (extra parts per type in the cache), got {spares}")
    name = name or f"{kind}-{seed}"
    desc = "; ".join(f"{st.shape.kind} ({', '.join(f'{k} {v}' for k, v in st.shape.params.items())}) turned "
                     f"{math.degrees(st.yaw):.1f} deg at ({st.offset[0]:.3f}, {st.offset[1]:.3f}) m" for st in structures)
    bp = _blueprint(name, desc, structures, spares)
    try:
        gr = reach_first(bp, model)
    except ConfigError as exc:
        if exc.source != "generate" or exc.key not in bp.ids:
            raise
        raise _unplaceable(kind, int(seed), options, bp, exc) from None
    bp = Blueprint(bp.name, bp.source, bp.part_types,
                   tuple(dataclasses.replace(p, reach_first=tuple(gr.get(p.id, ()))) for p in bp.parts), bp.description)
    validate_blueprint(bp)
    return Generated(bp, kind, int(seed), tuple(structures), options)


#: the options that shape a structure (the others place, turn or name it)
SHAPE_OPTIONS = ("layers", "single_top", "length", "height", "bond", "depth", "base", "steps", "gap", "variant",
                 "legs", "structures", "kinds")


def _unplaceable(kind: str, seed: int, options: Mapping[str, Any], bp: Blueprint, exc: ConfigError) -> ConfigError:
    """The refusal of a structure with a part no robot could place, named by the flags that
    shaped it (or the seed that drew them): ``--layers 7: part 'l6_a' (top at z = 0.28 m)
    cannot be placed: ...``."""
    given = [f"--{k.replace('_', '-')} {options[k]}" for k in SHAPE_OPTIONS if options.get(k) is not None
             and options.get(k) is not False]
    where = " ".join(given) if given else f"{kind} --seed {seed} (its shape drawn from the seed)"
    part = bp.part(str(exc.key))
    top = part.pose.position[2] + 0.5 * bp.part_types[part.type].size[2]
    return ConfigError(where, None, f"part {exc.key!r} (top at z = {top:.3f} m) {exc.message}; "
                                    "a smaller shape, or another seed, may be built")


def _num(v: float) -> str:
    """A float for YAML: short, exact enough (1 µm, 1 µrad), never an integer literal."""
    text = f"{v:.6f}".rstrip("0")
    return text + "0" if text.endswith(".") else text


def to_yaml(gen: Generated, command: str = "") -> str:
    """The blueprint as a YAML file in the shipped format (blueprints/README.md)."""
    bp = gen.blueprint
    lines = [f"# Generated blueprint: {bp.name}." + (f" Made by `{command}`." if command else ""),
             "# G_p: what each part rests on (blueprint geometry); G_r: youbotsim.generate.reach.",
             f"name: {_yaml_text(bp.name)}", f"description: {_quote(bp.description)}", "", "part_types:"]
    for t in bp.part_types.values():
        lines += [f"  {t.name}:", f"    model: {t.model}", f"    size: [{', '.join(_num(v) for v in t.size)}]",
                  f"    tau: {_num(t.tau)}", f"    supply: {t.supply}", f"    grip_width: {_num(t.grip_width)}",
                  f"    description: {_quote(t.description)}"]
    lines += ["", "parts:"]
    for p in bp.parts:
        pos = ", ".join(_num(v) for v in p.pose.position)
        item = f"  - {{id: {p.id}, type: {p.type}, position: [{pos}], yaw: {_num(p.pose.yaw)}"
        if p.depends_on:
            item += f", depends_on: [{', '.join(p.depends_on)}]"
        if p.reach_first:
            item += f", reach_first: [{', '.join(p.reach_first)}]"
        lines.append(item + "}")
    return "\n".join(lines) + "\n"


def _yaml_text(text: str) -> str:
    """``text`` as a YAML scalar: as it is when YAML reads it back as that string (the shipped
    style, ``name: cabin-3``), else double-quoted (``name: "x: [1"``)."""
    import yaml

    from youbotsim.blueprint.yaml_source import load_yaml

    try:  # read back as the blueprint loader reads it (YAML 1.2's floats: 1e3 is a number)
        plain = dict(load_yaml(f"k: {text}", "<generated>")) == {"k": text}
    except (yaml.YAMLError, BlueprintError):
        plain = False
    return text if plain else _quote(text)


def _quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def parts_extent(bp: Blueprint) -> tuple[float, float, float, float]:
    """(x_min, y_min, x_max, y_max) of every part's box [m]."""
    boxes = part_boxes(bp)
    return (min(b.centre[0] - b.extent[0] for b in boxes), min(b.centre[1] - b.extent[1] for b in boxes),
            max(b.centre[0] + b.extent[0] for b in boxes), max(b.centre[1] + b.extent[1] for b in boxes))
