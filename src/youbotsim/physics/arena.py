"""The arena of the team scene: floor, light, build-area marker, cache decals, overview camera.

Everything here is built with the :class:`mujoco.MjSpec` API on an empty spec that
:func:`~youbotsim.physics.scene.build_team_scene` then attaches the robots and parts to.

Contacts: robots and parts collide with each other (contype/conaffinity bit
:data:`CONTACT_BIT_BODIES`). The floor has only bit :data:`CONTACT_BIT_FLOOR`; parts, the arms and
the grippers carry both bits, so they rest on or bump into the floor, while the base boxes carry
bit 1 only: the bases ride on their planar joints and never touch the floor. The markings are
visual only (group 1, no contacts).
"""

from __future__ import annotations

import math
from typing import Sequence

import mujoco
import numpy as np

from youbotsim import constants as C
from youbotsim.blueprint import Blueprint
from youbotsim.physics.cache import PartCache
from youbotsim.physics.options import PhysicsOptions
from youbotsim.physics.team_config import BuildArea

CONTACT_BIT_BODIES = 1  #: robots and parts
CONTACT_BIT_FLOOR = 2  #: the floor (and whatever rests on it: parts)

#: a build area's marking lies this far outside the footprint of its structure [m]
BUILD_AREA_MARGIN = 0.10

_SKY_RGB = ((0.62, 0.72, 0.82), (0.95, 0.96, 0.98))  #: skybox gradient, top and bottom
_GRID_RGB, _GRID_LINE_RGB = (0.60, 0.61, 0.62), (0.45, 0.46, 0.47)  #: floor tiles, tile edges
#: floor and marking materials: name -> rgba
_MARKING_RGBA = {
    "build_area": (0.98, 0.62, 0.10, 1.0),
    "cache_pad": (0.30, 0.42, 0.52, 1.0),
    "cache_slot": (0.22, 0.30, 0.38, 1.0),
}


def arena_spec(physics: PhysicsOptions, floor_half: float) -> mujoco.MjSpec:
    """An empty arena: solver options, offscreen and lighting settings, a floor of half side
    ``floor_half`` [m] (friction 0.8) and a directional light overhead."""
    spec = mujoco.MjSpec()
    spec.modelname = "youbot_team"
    spec.compiler.degree = False
    spec.compiler.autolimits = True
    _set_visual(spec)
    _add_assets(spec)
    spec.worldbody.add_light(
        name="sun", pos=[0, 0, 6], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
        castshadow=True, diffuse=[0.6, 0.6, 0.6], specular=[0.1, 0.1, 0.1],
    )
    physics.apply(spec)
    spec.worldbody.add_geom(
        name=C.FLOOR_GEOM,
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[floor_half, floor_half, 0.05],
        material="grid",
        contype=CONTACT_BIT_FLOOR,
        conaffinity=CONTACT_BIT_FLOOR,
        condim=3,
        friction=[0.8, 0.005, 0.0001],
    )
    return spec


def _set_visual(spec: mujoco.MjSpec) -> None:
    """Offscreen buffer for 1080p video, the free camera's view, soft headlight, shadows."""
    vis = spec.visual
    vis.global_.offwidth, vis.global_.offheight = 1920, 1080
    vis.global_.azimuth, vis.global_.elevation = 120, -35
    vis.quality.shadowsize, vis.quality.offsamples = 2048, 4
    vis.headlight.ambient = [0.35, 0.35, 0.35]
    vis.headlight.diffuse = [0.55, 0.55, 0.55]
    vis.headlight.specular = [0.1, 0.1, 0.1]
    vis.map.znear, vis.map.zfar = 0.01, 60


def _add_assets(spec: mujoco.MjSpec) -> None:
    """The skybox, the floor's grid texture and material, the markings' materials."""
    spec.add_texture(
        name="skybox", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, rgb1=_SKY_RGB[0], rgb2=_SKY_RGB[1],
        width=256, height=256,
    )
    spec.add_texture(
        name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D, builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        rgb1=_GRID_RGB, rgb2=_GRID_RGB, mark=mujoco.mjtMark.mjMARK_EDGE, markrgb=_GRID_LINE_RGB,
        width=256, height=256,
    )
    grid = spec.add_material(name="grid", texrepeat=[2, 2], texuniform=True, reflectance=0.0)
    grid.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "grid"
    for name, rgba in _MARKING_RGBA.items():
        spec.add_material(name=name, rgba=rgba)


def _decal(
    spec: mujoco.MjSpec,
    name: str,
    center: Sequence[float],
    half: Sequence[float],
    material: str,
    height: float,
    yaw: float = 0.0,
) -> None:
    """A visual-only floor marking (group 1, no contacts) of half extents ``half`` [m],
    turned by ``yaw`` [rad] about vertical."""
    spec.worldbody.add_geom(
        name=name,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=[center[0], center[1], 0.5 * height],
        quat=[math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw)],
        size=[half[0], half[1], 0.5 * height],
        material=material,
        contype=0,
        conaffinity=0,
        group=1,
    )


def add_build_area(spec: mujoco.MjSpec, areas: Sequence[BuildArea]) -> None:
    """Each build area as an orange outline (24 mm wide lines, 1.2 mm high) on its rectangle,
    and the ``build_area`` site: the first area's rectangle (``build_area1`` ... for the others)."""
    w, t = 0.012, 0.0012
    for k, a in enumerate(areas):
        hx, hy = a.half_extents
        cs, sn = math.cos(a.yaw), math.sin(a.yaw)
        tag = "" if k == 0 else f"{k}_"
        for i, ((u, v), half) in enumerate(
            [((0, hy), (hx + w, w)), ((0, -hy), (hx + w, w)), ((hx, 0), (w, hy - w)), ((-hx, 0), (w, hy - w))]
        ):
            c = (a.center[0] + cs * u - sn * v, a.center[1] + sn * u + cs * v)
            _decal(spec, f"build_area_{tag}edge{i}", c, half, "build_area", t, a.yaw)
        spec.worldbody.add_site(
            name=C.BUILD_AREA_SITE + ("" if k == 0 else str(k)),
            type=mujoco.mjtGeom.mjGEOM_BOX,
            pos=[a.center[0], a.center[1], 0.0005],
            quat=[math.cos(0.5 * a.yaw), 0.0, 0.0, math.sin(0.5 * a.yaw)],
            size=[hx, hy, 0.0005],
            rgba=[0.98, 0.62, 0.10, 0.25],
            group=4,
        )


def add_cache_decals(spec: mujoco.MjSpec, cache: PartCache, blueprint: Blueprint) -> None:
    """A pad 2 cm larger than the cache island, a darker outline 8 mm around each slot's part,
    and the ``cache`` site at the island's centre."""
    margin = 0.02
    _decal(
        spec,
        "cache_pad",
        cache.center,
        (cache.half_extents[0] + margin, cache.half_extents[1] + margin),
        "cache_pad",
        0.0008,
    )
    for s in cache.slots:
        size = blueprint.part_types[s.type_name].size
        name = f"cache_slot_{s.part_name.rstrip('/')}"
        half = (0.5 * size[0] + 0.008, 0.5 * size[1] + 0.008)
        _decal(spec, name, s.T_world_part.position, half, "cache_slot", 0.0012)
    spec.worldbody.add_site(
        name=C.CACHE_SITE,
        pos=[cache.center[0], cache.center[1], 0.001],
        size=[0.01, 0.01, 0.01],
        group=4,
    )


def add_overview_camera(
    spec: mujoco.MjSpec,
    lo: np.ndarray,
    hi: np.ndarray,
    *,
    fovy_deg: float = 40.0,
    aspect: float = 16 / 9,
    azimuth_deg: float = -75.0,
    elevation_deg: float = 42.0,
) -> None:
    """A fixed camera that frames the box [lo, hi] [m] in a ``aspect`` (width / height) image.

    It looks from azimuth ``azimuth_deg`` (from +x towards +y) and ``elevation_deg`` above the
    horizon at the box centre, as close as it can with every box corner inside the view.
    """
    center = 0.5 * (lo + hi)
    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    back = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    forward = -back
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    tan_v = math.tan(math.radians(0.5 * fovy_deg))
    tan_h = tan_v * aspect
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    rel = corners - center
    xc, yc, zc = rel @ right, rel @ up, rel @ forward
    dist = float(np.max(np.concatenate([np.abs(xc) / tan_h - zc, np.abs(yc) / tan_v - zc])))
    pos = center + 1.04 * dist * back
    R = np.column_stack([right, up, -forward])  # the camera looks along its -z
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, R.flatten())
    spec.worldbody.add_camera(name=C.OVERVIEW_CAMERA, pos=pos.tolist(), quat=quat.tolist(), fovy=fovy_deg)
