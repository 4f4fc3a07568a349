"""The part models (models/parts/*.xml): structure, geometry against the blueprints, physics."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from conftest import blueprint_file
from youbotsim import constants as C
from youbotsim.blueprint import load_blueprint

MODELS = ("beam.xml", "cube_blue.xml", "cube_red.xml")


@pytest.fixture(scope="module")
def parts_dir(models_dir: Path) -> Path:
    return models_dir / "parts"


def _load(parts_dir: Path, name: str) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(parts_dir / name))


def _collision_geoms(m: mujoco.MjModel) -> list[int]:
    return [g for g in range(m.ngeom) if m.geom_contype[g] or m.geom_conaffinity[g]]


def collision_aabb(m: mujoco.MjModel, body: int) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper corners of the collision geoms' bounding box in the body frame [m]."""
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    signs = np.array([[a, b, c] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)], float)
    for g in _collision_geoms(m):
        assert m.geom_bodyid[g] == body
        assert m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX, "collision geoms are boxes only"
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, m.geom_quat[g])
        corners = m.geom_pos[g] + (signs * m.geom_size[g]) @ R.reshape(3, 3).T
        lo, hi = np.minimum(lo, corners.min(0)), np.maximum(hi, corners.max(0))
    return lo, hi


@pytest.mark.parametrize("name", MODELS)
def test_part_model_structure(parts_dir: Path, name: str) -> None:
    m = _load(parts_dir, name)
    assert m.nbody == 2 and m.njnt == 1 and m.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    assert mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, 1) == C.PART_BODY
    assert mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, 0) == C.PART_JOINT
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, C.GRASP_SITE) >= 0
    assert m.nkey == 0 and m.nu == 0, "a part model is the part only"
    for g in range(m.ngeom):
        collides = bool(m.geom_contype[g] or m.geom_conaffinity[g])
        if collides:
            assert m.geom_group[g] == 3
            assert m.geom_contype[g] == 3 and m.geom_conaffinity[g] == 3  # robots + floor bits
        else:
            assert m.geom_group[g] == 2
    for s in range(m.nsite):
        assert m.site_group[s] == 4


def test_beam_geometry_and_mass(parts_dir: Path) -> None:
    m = _load(parts_dir, "beam.xml")
    lo, hi = collision_aabb(m, 1)
    np.testing.assert_allclose(hi - lo, [0.32, 0.07, 0.04], atol=1e-5)
    np.testing.assert_allclose(0.5 * (hi + lo), 0.0, atol=1e-9)  # origin at the box centre
    gid = {n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, n) for n in ("support_pos", "support_neg", "flat", "grip")}
    # diamonds: 0.0495 squares turned 45 degrees about z
    for n in ("support_pos", "support_neg"):
        g = gid[n]
        np.testing.assert_allclose(m.geom_size[g], [0.02475, 0.02475, 0.02])
        yaw = 2.0 * math.atan2(m.geom_quat[g][3], m.geom_quat[g][0])
        assert yaw == pytest.approx(math.pi / 4)
        assert abs(m.geom_pos[g][0]) == pytest.approx(0.125)
    # flat section lifted off the floor; grip area top flush with the supports, 24 mm wide
    f, gr = gid["flat"], gid["grip"]
    assert m.geom_pos[f][2] - m.geom_size[f][2] == pytest.approx(-0.016)
    assert m.geom_pos[f][2] + m.geom_size[f][2] == pytest.approx(-0.004)
    assert 2 * m.geom_size[f][0] == pytest.approx(0.25) and 2 * m.geom_size[f][1] == pytest.approx(0.02)
    assert m.geom_pos[gr][2] + m.geom_size[gr][2] == pytest.approx(0.02)
    assert m.geom_pos[gr][2] - m.geom_size[gr][2] == pytest.approx(-0.004)
    assert 2 * m.geom_size[gr][1] == pytest.approx(0.024) and 2 * m.geom_size[gr][0] == pytest.approx(0.14)
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, C.GRASP_SITE)
    np.testing.assert_allclose(m.site_pos[site], [0, 0, 0.008])
    # EPS foam, 30 kg/m^3 (overlapping boxes count twice: about 10 g)
    assert 0.009 < m.body_mass[1] < 0.013


@pytest.mark.parametrize("name", ["cube_blue.xml", "cube_red.xml"])
def test_cube_geometry_and_mass(parts_dir: Path, name: str) -> None:
    m = _load(parts_dir, name)
    lo, hi = collision_aabb(m, 1)
    np.testing.assert_allclose(hi - lo, [0.04, 0.04, 0.04], atol=1e-9)
    np.testing.assert_allclose(0.5 * (hi + lo), 0.0, atol=1e-9)
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, C.GRASP_SITE)
    np.testing.assert_allclose(m.site_pos[site], 0.0)
    assert m.body_mass[1] == pytest.approx(30 * 0.04**3)
    g = _collision_geoms(m)[0]
    assert m.geom_friction[g][0] >= 1.0  # sandpaper faces


@pytest.mark.parametrize("blueprint", ["square", "tower", "stairs"])
def test_collision_extents_match_blueprint(parts_dir: Path, blueprint: str) -> None:
    bp = load_blueprint(blueprint_file(blueprint))
    for t in bp.part_types.values():
        m = mujoco.MjModel.from_xml_path(str(parts_dir / t.model))
        lo, hi = collision_aabb(m, 1)
        np.testing.assert_allclose(hi - lo, t.size, atol=1e-4, err_msg=f"{t.name}: {t.model}")
        np.testing.assert_allclose(0.5 * (hi + lo), 0.0, atol=1e-9, err_msg=t.name)
        # the grip faces are grip_width apart across y
        gid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "grip")
        gid = gid if gid >= 0 else _collision_geoms(m)[0]
        assert 2 * m.geom_size[gid][1] == pytest.approx(t.grip_width), t.name


@pytest.mark.parametrize("name", MODELS)
def test_part_rests_on_its_supports(parts_dir: Path, name: str) -> None:
    parent = mujoco.MjSpec()
    parent.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    parent.option.impratio = 10
    parent.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.1], contype=2, conaffinity=2)
    frame = parent.worldbody.add_frame(pos=[0, 0, 0.02])
    parent.attach(mujoco.MjSpec.from_file(str(parts_dir / name)), prefix="p/", frame=frame)
    m = parent.compile()
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    start = d.qpos[:3].copy()
    for _ in range(1000):  # 2 s
        mujoco.mj_step(m, d)
    assert np.linalg.norm(d.qpos[:3] - start) < 5e-4
    assert d.qpos[2] == pytest.approx(0.02, abs=5e-4)
    touching = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, int(c.geom[1])) for c in d.contact[: d.ncon]}
    touching |= {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, int(c.geom[0])) for c in d.contact[: d.ncon]}
    touching.discard("floor")
    if name == "beam.xml":
        assert touching == {"p/support_pos", "p/support_neg"}, "only the diamonds touch the floor"
    else:
        assert touching == {"p/box"}
    assert not np.any(d.warning.number)
