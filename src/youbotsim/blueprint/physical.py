"""What the physics can hold: a blueprint checked against the youBot's gripper, the team scene's
part cache and arena, and MuJoCo's renderer, before any physics runs.

:func:`check_physical` is what ``youbotsim validate --physical`` runs, and what ``run``,
``render``, ``view`` and ``handoff`` run before they build a scene. Plain validation
(:func:`~youbotsim.blueprint.validate.validate_blueprint`) checks only the format, the graphs and
the geometry, so a blueprint for the abstract simulator (the airplane, whose parts have no
models) stays valid.

The numbers below restate, in the terms a blueprint author uses, what
:mod:`youbotsim.physics.robot` and :mod:`youbotsim.physics.scene` build (this layer may not
import them); ``tests/test_blueprint_physical.py`` checks that the two agree. The part and robot
models are compiled with MuJoCo (imported only here, so plain validation never loads it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from youbotsim import assets
from youbotsim.blueprint.model import Blueprint, PartType
from youbotsim.errors import BlueprintError

#: a part is held with the finger mounts this much narrower than its grip width [m]
GRIP_SQUEEZE = 0.014
#: the finger mounts sit 0 to this far apart [m] (the youBot gripper's mounting range)
MOUNT_GAP_MAX = 0.070
#: the grip widths the gripper can hold: above GRIP_SQUEEZE, up to GRIP_SQUEEZE + MOUNT_GAP_MAX [m]
GRIP_WIDTH_RANGE = (GRIP_SQUEEZE, GRIP_SQUEEZE + MOUNT_GAP_MAX)
#: widest part across a cache row (the y extent of its ``size``) [m]: a robot picks from a
#: station whose base front must stay 20 mm clear of the parts of the row
CACHE_PART_WIDTH_MAX = 0.154
#: most materials MuJoCo's renderer takes in a scene with a skybox
SCENE_MATERIALS_MAX = 999
#: materials of the arena itself (floor grid, build-area marker, cache pad, cache slots)
ARENA_MATERIALS = 4
#: largest part model file read [bytes]
MODEL_MAX_BYTES = 1024 * 1024
#: a part type's ``size`` must be its model's collision box (centred on the part frame) within this [m]
SIZE_TOLERANCE = 0.002
#: the youBot arm's payload [kg] (shared/reference/youbot.md, source MAN): a heavier part is
#: not one the team can lift
ARM_PAYLOAD = 0.5


@dataclass(frozen=True)
class ModelInfo:
    """What the physics needs from a part model file.

    Attributes:
        path: the file.
        materials: number of ``<material>`` elements it adds to a scene, per part.
        mass: the part's mass [kg].
    """

    path: Path
    materials: int
    mass: float


def check_physical(bp: Blueprint, robots: int = 2) -> None:
    """Refuse a blueprint the team scene cannot build or the gripper cannot hold.

    Args:
        bp: a blueprint that passed :func:`~youbotsim.blueprint.validate.validate_blueprint`.
        robots: the number of robots the scene will hold (they add materials).

    Raises:
        BlueprintError: the first problem, naming the part type (or part) and the field, with
            the limit in millimetres, parts or materials.
    """
    models = {name: _check_type(bp.source, pt) for name, pt in bp.part_types.items()}
    _check_one_grip_width(bp)
    # no bound on where the structure is: the site plan (youbotsim.site) puts the cache, the
    # robots' homes, start rows and map around the structure wherever it is
    _check_materials(bp, models, robots)
    _check_stable(bp, {name: info.mass for name, info in models.items()})


def _check_stable(bp: Blueprint, masses: dict[str, float]) -> None:
    """Refuse the first part whose centre of mass lies outside what it rests on
    (:func:`~youbotsim.blueprint.stability.unstable_parts`), then the first part whose
    placement leaves a part and what stands on it with their centre of mass outside what they
    rest on (:func:`~youbotsim.blueprint.stability.unstable_loads`): released, it would topple."""
    from youbotsim.blueprint.stability import STABILITY_MARGIN, tilted_on_ground, unstable_loads, unstable_parts

    def where(out: float) -> str:
        return f"{_mm(out)} outside" if out > 0 else f"only {_mm(-out)} inside"

    keep = f"keep {_mm(STABILITY_MARGIN)} inside"
    def refuse(found: list[tuple[str, float]], field: str, why: Callable[[float], str]) -> None:
        if found:
            pid, x = found[0]
            more = f" ({len(found) - 1} more part(s) too)" if len(found) > 1 else ""
            raise BlueprintError(bp.source, pid, field, f"would topple: {why(x)}{more}")

    refuse(tilted_on_ground(bp), "quaternion",
           lambda tilt: f"it stands on the ground on an edge or a corner, turned {math.degrees(tilt):.1f} deg from "
                        "upright (a part stands on one of its faces, one axis vertical)")
    refuse(unstable_parts(bp), "position",
           lambda out: f"its centre of mass lies {where(out)} the area it rests on ({keep})")
    loads = unstable_loads(bp, masses)
    if loads:
        placed, base, out = loads[0]
        more = f" ({len(loads) - 1} more such load(s))" if len(loads) > 1 else ""
        if placed == base:
            what = "with what stands on it in the finished structure: their centre of mass lies"
        else:
            what = (f"together with part {base!r} and what else stands on {base!r}, when it is placed "
                    "with only the parts that must come before it: their centre of mass lies")
        raise BlueprintError(bp.source, placed, "position",
                             f"would topple: {what} {where(out)} the area they rest on ({keep}){more}")


def _err(bp_source: str, tname: str, field: str, message: str) -> BlueprintError:
    return BlueprintError(bp_source, tname, field, message, kind="part type")


def _mm(x: float) -> str:
    """A length [m] as a blueprint author reads it: millimetres, or metres from 1 m on."""
    return f"{x:.4g} m" if abs(x) >= 1.0 else f"{x * 1e3:.4g} mm"


def _check_type(source: str, pt: PartType) -> ModelInfo:
    """The part model exists; the gripper and the cache can hold the part; the model is usable
    and its collision box is the part's ``size``."""
    model_path(source, pt)
    lo, hi = GRIP_WIDTH_RANGE
    w = pt.grip_width
    if not (math.isfinite(w) and lo < w <= hi + 1e-12):
        raise _err(
            source, pt.name, "grip_width",
            f"is {_mm(w)}; the youBot's gripper holds parts more than {_mm(lo)} and at most "
            f"{_mm(hi)} wide between its finger pads (its finger mounts sit 0 to "
            f"{_mm(MOUNT_GAP_MAX)} apart, {_mm(GRIP_SQUEEZE)} narrower than the part)",
        )
    width = pt.size[1]
    if width > CACHE_PART_WIDTH_MAX + 1e-12:
        raise _err(
            source, pt.name, "size",
            f"is {_mm(width)} across (y, its second extent); a part in the cache can be at most "
            f"{_mm(CACHE_PART_WIDTH_MAX)} across, so that a robot's base stays clear of the row it "
            "picks from (parts lie in the cache with their x along the row)",
        )
    return part_model(source, pt)


def model_path(source: str, pt: PartType) -> Path:
    """The file of ``pt``'s part model under ``models/parts/``.

    Raises:
        BlueprintError: no such file, or one over :data:`MODEL_MAX_BYTES`.
    """
    folder = assets.parts_dir()
    path = folder / pt.model
    if not path.is_file():
        shipped = ", ".join(sorted(p.name for p in folder.glob("*.xml")))
        raise _err(source, pt.name, "model",
                   f"no part model {pt.model!r} under models/parts/ (the physics needs one; shipped: {shipped})")
    if path.stat().st_size > MODEL_MAX_BYTES:
        raise _err(source, pt.name, "model", f"the part model {pt.model!r} is over {MODEL_MAX_BYTES:,} bytes")
    return path


def part_model(source: str, pt: PartType) -> ModelInfo:
    """The part model of ``pt`` under ``models/parts/``, compiled and checked: a body ``part``
    with a site ``grasp_site``, and a collision box of the blueprint's ``size``.

    Raises:
        BlueprintError: no such file, not a usable part model, or its collision box differs from
            ``size`` by more than :data:`SIZE_TOLERANCE`, naming the part type and the field.
    """
    import mujoco  # here, not at the top: plain validation never needs MuJoCo
    import numpy as np

    path = model_path(source, pt)
    try:
        m = mujoco.MjModel.from_xml_path(str(path))
    except Exception as exc:  # noqa: BLE001 - MuJoCo's parser reports any MJCF problem as its own error
        raise _err(source, pt.name, "model",
                   f"the part model {pt.model!r} does not compile ({' '.join(str(exc).split())[:200]})") from None
    if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "part") < 0:
        raise _err(source, pt.name, "model", f"the part model {pt.model!r} has no body named 'part'")
    if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "grasp_site") < 0:
        raise _err(source, pt.name, "model", f"the part model {pt.model!r} has no site 'grasp_site'")
    lo, hi = _collision_bounds(m)
    if lo is None:
        raise _err(source, pt.name, "model", f"the part model {pt.model!r} has no collision geoms")
    mass = float(m.body_mass[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "part")])
    if not math.isfinite(mass) or mass > ARM_PAYLOAD:
        raise _err(source, pt.name, "model",
                   f"the part model {pt.model!r} weighs {mass:.3g} kg, more than the youBot arm's payload "
                   f"of {ARM_PAYLOAD:g} kg")
    box = hi - lo
    if np.any(np.abs(box - np.asarray(pt.size)) > SIZE_TOLERANCE) or np.any(np.abs(lo + hi) / 2 > SIZE_TOLERANCE):
        raise _err(
            source, pt.name, "size",
            f"is {' x '.join(f'{x * 1e3:.4g}' for x in pt.size)} mm but the collision box of its model "
            f"{pt.model} is {' x '.join(f'{x * 1e3:.4g}' for x in box)} mm"
            + ("" if np.all(np.abs(lo + hi) / 2 <= SIZE_TOLERANCE) else " and not centred on the part frame")
            + f" (within {SIZE_TOLERANCE * 1e3:g} mm): the blueprint's geometry must be the model's",
        )
    return ModelInfo(path, int(m.nmat), mass)


def _collision_bounds(m: object) -> tuple[object, object]:
    """Axis-aligned bounds (lo, hi) [m] of a model's collision geoms at qpos0 (``None``s if none)."""
    import mujoco
    import numpy as np

    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    for g in range(m.ngeom):
        if m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0:
            continue
        centre, half = m.geom_aabb[g][:3], m.geom_aabb[g][3:]
        corners = d.geom_xpos[g] + (centre + signs * half) @ d.geom_xmat[g].reshape(3, 3).T
        lo, hi = np.minimum(lo, corners.min(axis=0)), np.maximum(hi, corners.max(axis=0))
    if not np.all(np.isfinite(lo)):
        return None, None
    return lo, hi


def _check_one_grip_width(bp: Blueprint) -> None:
    """Every part type shares one grip width: the robots' finger mounts are set once."""
    first: PartType | None = None
    for pt in bp.part_types.values():
        if first is None:
            first = pt
        elif round(pt.grip_width, 6) != round(first.grip_width, 6):
            raise _err(
                bp.source, pt.name, "grip_width",
                f"is {_mm(pt.grip_width)} but part type {first.name!r} has {_mm(first.grip_width)}; "
                "the robots' finger mounts are set once per trial, for one grip width",
            )


def _check_materials(bp: Blueprint, models: dict[str, ModelInfo], robots: int) -> None:
    """The scene's materials (arena, robots, one set per cache slot) within the renderer's limit."""
    counts = bp.type_counts()
    slots = {name: max(pt.supply, counts.get(name, 0)) for name, pt in bp.part_types.items()}
    per_robot = robot_materials()
    fixed = ARENA_MATERIALS + per_robot * robots
    total = fixed + sum(slots[n] * models[n].materials for n in slots)
    if total <= SCENE_MATERIALS_MAX:
        return
    big = max(slots, key=lambda n: slots[n] * models[n].materials)
    pt, per_part = bp.part_types[big], models[big].materials
    others = total - slots[big] * per_part
    room = max(0, (SCENE_MATERIALS_MAX - others) // per_part) if per_part else 0
    field, what = ("supply", f"a supply of {pt.supply}") if pt.supply >= counts.get(big, 0) else (
        "parts", f"{counts[big]} parts of this type in the blueprint")
    raise _err(
        bp.source, big, field,
        f"{what} needs {slots[big]} cache slots; the scene would hold {total} materials "
        f"({ARENA_MATERIALS} for the arena, {per_robot} per robot x {robots}, {per_part} per "
        f"{big} part) and MuJoCo renders at most {SCENE_MATERIALS_MAX}: at most {room} {big} "
        "parts fit",
    )


def robot_materials() -> int:
    """Materials one youBot adds to a scene (``models/youbot/youbot.xml``)."""
    import mujoco

    try:
        return int(mujoco.MjModel.from_xml_path(str(assets.youbot_xml())).nmat)
    except Exception as exc:  # noqa: BLE001 - an installation problem, not the blueprint's
        raise BlueprintError(str(assets.youbot_xml()), None, None, f"the robot model does not compile ({exc})") from None
