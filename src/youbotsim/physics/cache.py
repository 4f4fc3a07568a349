"""The part cache: where every part waits at the start, and where a robot stands to pick it.

The paper's robots have no vision, so every part waits at a fixed, known pose
(:class:`CacheSlot`): parts lie on the floor, long axis along x, in two back-to-back rows of an
island centred at ``TeamConfig.cache_center``, each slot picked from its own side::

      north row:  robot north of the row, facing south, picks slots 0, 2, 4, ...
      [====== part cache ======]
      south row:  robot south of the row, facing north, picks slots 1, 3, 5, ...

A slot's ``station`` is a base pose facing the slot across its row, from which the grasp site
is :data:`CACHE_PICK_REACH` ahead of the arm's joint-1 axis: a top-down pick with the wrist well
inside the arm's reach and the base front clear of the part. Floor slots, not a shelf: the
build area is on the floor too, so the skills need floor-level picks anyway, and a shelf would
add contacts and an obstacle without shortening the reach.

Capacity: each part type of the blueprint gets ``max(supply, number of parts of that type,
TeamConfig.cache_slots[type])`` slots, one part each. Slots ``0 ... supply - 1`` hold the initial
supply, the others the parts of a later resupply (the world decides when those become
available; physically they are there from the start).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from youbotsim import assets
from youbotsim import constants as C
from youbotsim.blueprint import Blueprint, PartType, Pose
from youbotsim.errors import ConfigError
from youbotsim.physics.robot_geometry import RobotGeometry
from youbotsim.physics.team_config import BasePose, TeamConfig

#: folder of the part models (``beam.xml``, ``cube_*.xml``)
PARTS_DIR = assets.parts_dir()

#: horizontal distance from the arm's joint-1 axis to a cache slot's grasp site at its station [m]
CACHE_PICK_REACH = 0.215
#: clear gap between neighbouring parts in a cache row, along the row [m]
CACHE_GAP_ALONG = 0.06
#: clear gap between the two back-to-back rows of the cache island [m]
CACHE_GAP_ACROSS = 0.06


@dataclass(frozen=True)
class CacheSlot:
    """One place in the part cache.

    Attributes:
        type_name: part type this slot holds.
        index: index of the slot among the slots of its type (0 ...).
        part_name: prefix of the part that waits here at the start, e.g. ``beam_03/``
            (:func:`~youbotsim.constants.part_prefix` of ``type_name`` and ``index``).
        T_world_part: pose of the part frame (centre of its collision box) at rest in the slot.
        p_world_grasp: the part's ``grasp_site`` at rest in the slot [m].
        station: base pose (x [m], y [m], yaw [rad]) facing the slot from which a top-down pick
            has the grasp site :data:`CACHE_PICK_REACH` ahead of the joint-1 axis.
        initially_supplied: whether the part belongs to the initial supply (index < supply).
    """

    type_name: str
    index: int
    part_name: str
    T_world_part: Pose
    p_world_grasp: tuple[float, float, float]
    station: BasePose
    initially_supplied: bool


@dataclass(frozen=True)
class PartCache:
    """The part cache: every slot, in a fixed order.

    Attributes:
        center: (x, y) of the island's centre [m].
        half_extents: (x, y) half extents of the island's footprint [m].
        slots: all slots, grouped by type, each group in index order.
    """

    center: tuple[float, float]
    half_extents: tuple[float, float]
    slots: tuple[CacheSlot, ...]

    def of_type(self, type_name: str) -> tuple[CacheSlot, ...]:
        """Slots holding parts of ``type_name`` (empty if none)."""
        return tuple(s for s in self.slots if s.type_name == type_name)

    def capacity(self, type_name: str) -> int:
        """Number of slots for ``type_name``."""
        return len(self.of_type(type_name))

    def slot_of(self, part_name: str) -> CacheSlot:
        """The slot where part ``part_name`` (e.g. ``beam_03/``) starts (KeyError if absent)."""
        for s in self.slots:
            if s.part_name == part_name:
                return s
        raise KeyError(part_name)


def slot_counts(blueprint: Blueprint, config: TeamConfig) -> dict[str, int]:
    """Number of cache slots per part type of ``blueprint`` (see the module's "Capacity")."""
    counts = {name: 0 for name in blueprint.part_types}
    for p in blueprint:
        counts[p.type] += 1
    for name in config.cache_slots:
        if name not in blueprint.part_types:
            raise ConfigError(
                "TeamConfig", "cache_slots", f"part type {name!r} is not in blueprint {blueprint.name!r}"
            )
    return {
        name: max(t.supply, counts[name], int(config.cache_slots.get(name, 0)))
        for name, t in blueprint.part_types.items()
    }


def cache_extent(blueprint: Blueprint, config: TeamConfig | None = None) -> tuple[float, float]:
    """Half extents (x, y) [m] of the cache island :func:`layout_cache` lays out (no part
    model needed)."""
    counts = slot_counts(blueprint, config or TeamConfig())
    types = [blueprint.part_types[n] for n in blueprint.part_types if counts[n] > 0]
    half_y_max = max((0.5 * t.size[1] for t in types), default=0.0)
    length = sum((t.size[0] + CACHE_GAP_ALONG) * ((counts[t.name] + 1) // 2) for t in types)
    return 0.5 * length, half_y_max + 0.5 * CACHE_GAP_ACROSS + half_y_max


def part_model_path(type_: PartType) -> Path:
    """The MJCF file of a part type (``models/parts/<type_.model>``); ConfigError if missing."""
    path = PARTS_DIR / type_.model
    if not path.is_file():
        raise ConfigError(
            "blueprint", f"part_types.{type_.name}.model", f"no part model file {path}"
        )
    return path


def grasp_site_offset(type_: PartType) -> np.ndarray:
    """``grasp_site`` position in the part frame [m], read from the part model (a copy).

    Raises:
        ConfigError: no model file, or no grasp site in it.
    """
    return _grasp_site(str(part_model_path(type_))).copy()


@functools.lru_cache(maxsize=64)
def _grasp_site(path: str) -> np.ndarray:
    m = mujoco.MjModel.from_xml_path(path)
    sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, C.GRASP_SITE)
    if sid < 0:
        raise ConfigError(path, C.GRASP_SITE, "the part model has no grasp site")
    return m.site_pos[sid].copy()


def _grasp_offset(type_: PartType) -> np.ndarray:
    """grasp_site position in the part frame [m], read from the part model."""
    m = mujoco.MjModel.from_xml_path(str(part_model_path(type_)))
    sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, C.GRASP_SITE)
    if sid < 0:
        raise ConfigError(str(part_model_path(type_)), C.GRASP_SITE, "the part model has no grasp site")
    return m.site_pos[sid].copy()


def layout_cache(
    blueprint: Blueprint, config: TeamConfig, geometry: RobotGeometry
) -> PartCache:
    """Lay out the cache slots and their stations (no MuJoCo model needed).

    Types are laid out west to east in the blueprint's type order; slot k of a type sits in
    column k // 2 of that type's block, in the north row for even k and the south row for odd
    k. Parts lie with their long side along x.
    """
    counts = slot_counts(blueprint, config)
    types = [blueprint.part_types[n] for n in blueprint.part_types if counts[n] > 0]
    half_y_max = max((0.5 * t.size[1] for t in types), default=0.0)
    row_offset = half_y_max + 0.5 * CACHE_GAP_ACROSS  # |y| of each row's centre line
    cx, cy = config.cache_center
    j1_x, j1_y = geometry.p_base_j1
    if abs(j1_y) > 1e-6:
        raise ConfigError("robot model", C.ARM_JOINTS[0], "joint 1 is off the base centre line")
    # the base front must clear the part it picks from
    front_clear = CACHE_PICK_REACH - (geometry.half_extents[0] - j1_x) - half_y_max
    if front_clear < 0.02:
        raise ConfigError(
            "scene", "CACHE_PICK_REACH", f"leaves only {front_clear * 1e3:.0f} mm between base and part"
        )
    blocks = []
    length = 0.0
    for t in types:
        pitch = t.size[0] + CACHE_GAP_ALONG
        ncol = (counts[t.name] + 1) // 2
        blocks.append((t, pitch, ncol, length))
        length += pitch * ncol
    x0 = cx - 0.5 * length
    slots = []
    for t, pitch, ncol, start in blocks:
        offset = _grasp_offset(t)
        for k in range(counts[t.name]):
            col, row = divmod(k, 2)
            north = row == 0
            px = x0 + start + (col + 0.5) * pitch
            py = cy + (row_offset if north else -row_offset)
            pz = 0.5 * t.size[2]
            grasp = (px + offset[0], py + offset[1], pz + offset[2])
            d = CACHE_PICK_REACH + j1_x  # base origin to grasp, along the base's heading
            if north:  # robot north of the row, facing south
                station = (grasp[0], grasp[1] + d, -0.5 * math.pi)
            else:
                station = (grasp[0], grasp[1] - d, 0.5 * math.pi)
            slots.append(
                CacheSlot(
                    type_name=t.name,
                    index=k,
                    part_name=C.part_prefix(t.name, k),
                    T_world_part=Pose((px, py, pz)),
                    p_world_grasp=tuple(float(c) for c in grasp),
                    station=tuple(float(c) for c in station),
                    initially_supplied=k < t.supply,
                )
            )
    half = (0.5 * length, row_offset + half_y_max)
    return PartCache((cx, cy), half, tuple(slots))
