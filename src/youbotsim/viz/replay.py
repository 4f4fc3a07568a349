"""Redraw a trial from its state log (:mod:`youbotsim.trial.statelog`) without stepping physics.

:class:`Replay` sets the logged ``qpos`` into an ``MjData`` of the logged model and runs
``mj_kinematics`` + ``mj_camlight`` (poses only, no dynamics, no collisions). The cameras:

- ``overview`` (:func:`fit_camera` on :meth:`Replay.site_box`): fixed for the clip, framing the
  structure, the cache and where the robots are during the clip (their logged base positions,
  3rd to 97th percentile: a start row left in the first seconds of a long trial is not kept
  in view), from the log's site plan and poses, whatever the blueprint;
- ``follow:ROBOT``: a camera 2.4 m from the robot, tracking its base (smoothed over +-1 s of
  the log, so the view does not shake and every frame is a function of the log alone: chunks
  rendered in parallel join without a seam);
- ``auto``: the overview with an inset close-up of the robots that are handing a part over or
  placing one at that instant (none: no inset);
- ``grid``: the overview beside one tile per robot that is still running.
"""

from __future__ import annotations

import math
import os
from typing import Any, Sequence

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from youbotsim.errors import ConfigError  # noqa: E402
from youbotsim.trial.statelog import StateLog  # noqa: E402

#: how far down the overview looks [deg] (90: straight down)
OVERVIEW_ELEVATION = 60.0
#: the follow camera: distance [m], elevation [deg]
FOLLOW_DISTANCE, FOLLOW_ELEVATION = 2.4, 35.0
#: robots closer than this to the first one the ``auto`` close-up follows share its frame [m]
#: (a giver and its receiver stand about 1 m apart, base centre to base centre)
GROUP_M = 2.0
#: the smoothing window of moving cameras: +- this much simulated time [s]
SMOOTH_S = 1.0
#: activity kinds the ``auto`` camera closes in on (``handoff:give``, ``handoff:take``, ``place``) ...
FOCUS_KINDS = ("handoff", "place")
#: ... except in these steps of their skill chains (driving there, waiting, leaving)
FOCUS_SKIP_STEPS = ("navigate", "to_cell", "wait_offer", "carry_pose", "carry_empty", "home", "done", "retreat",
                    "withdraw", "park")
#: margin around what the overview frames [m]; the robots' half-size
MARGIN_M, ROBOT_HALF_M = 0.3, 0.45
#: the overview frames the robots' positions between these percentiles of the clip's samples
ROBOT_PERCENTILE = 3.0
#: label anchor above a robot's base [m]
LABEL_HEIGHT_M = 0.9

CAMERAS = ("overview", "auto", "grid", "follow:ROBOT")


def parse_camera(text: str, robots: Sequence[str]) -> tuple[str, str | None]:
    """``overview`` / ``auto`` / ``grid`` / ``follow:ROBOT`` -> (mode, robot or None).

    Raises:
        ConfigError: another word, or a robot the trial does not have.
    """
    if text in ("overview", "auto", "grid"):
        return text, None
    if text.startswith("follow:"):
        robot = text.split(":", 1)[1]
        if robot.isdigit() and int(robot) < len(robots):
            robot = robots[int(robot)]
        if robot not in robots:
            raise ConfigError("--camera", text, f"no robot {robot!r} in this trial (robots: {', '.join(robots)})")
        return "follow", robot
    raise ConfigError("--camera", text, f"must be one of {', '.join(CAMERAS)}")


def free_camera(lookat: Sequence[float], distance: float, azimuth: float, elevation: float) -> mujoco.MjvCamera:
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = lookat
    cam.distance, cam.azimuth, cam.elevation = float(distance), float(azimuth), -float(elevation)
    return cam


def _ndc(points: np.ndarray, lookat: np.ndarray, distance: float, azimuth: float, elevation: float,
         tan_v: float, aspect: float) -> np.ndarray:
    """Normalized image coordinates (-1..1) of ``points`` seen by a free camera (pinhole)."""
    az, el = math.radians(azimuth), -math.radians(elevation)
    fwd = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    rel = points - (lookat - distance * fwd)
    z = np.maximum(rel @ fwd, 1e-6)
    return np.stack([(rel @ right) / z / (tan_v * aspect), (rel @ up) / z / tan_v], axis=1)


def fit_camera(model: mujoco.MjModel, lo: Sequence[float], hi: Sequence[float], width: int, height: int,
               elevation: float = OVERVIEW_ELEVATION, azimuth: float = 90.0, fill: float = 0.92,
               top: float = 0.5) -> mujoco.MjvCamera:
    """A free camera that frames the plan-view box ``lo`` .. ``hi`` (x, y) [m] (and up to
    ``top`` metres above it) in a ``width`` x ``height`` image, filling ``fill`` of it."""
    (x0, y0), (x1, y1) = lo, hi
    corners = np.array([(x, y, z) for x in (x0, x1) for y in (y0, y1) for z in (0.0, top)])
    tan_v = math.tan(0.5 * math.radians(float(model.vis.global_.fovy)))
    aspect = width / height
    lookat = np.array([0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.0])
    d = max(x1 - x0, y1 - y0, 1.0) * 1.5
    for _ in range(30):  # re-centre and re-scale until the box fills the frame
        ndc = _ndc(corners, lookat, d, azimuth, elevation, tan_v, aspect)
        lo_n, hi_n = ndc.min(axis=0), ndc.max(axis=0)
        scale = max((hi_n[0] - lo_n[0]) / (2.0 * fill), (hi_n[1] - lo_n[1]) / (2.0 * fill))
        centre = 0.5 * (lo_n + hi_n)
        az = math.radians(azimuth)
        right = np.array([math.sin(az), -math.cos(az), 0.0])
        ahead = np.array([math.cos(az), math.sin(az), 0.0])
        lookat = lookat + d * tan_v * (centre[0] * aspect * right
                                      + centre[1] * ahead / max(math.sin(math.radians(elevation)), 0.3))
        d *= scale
        if abs(scale - 1.0) < 1e-3 and float(np.abs(centre).max()) < 1e-3:
            break
    return free_camera(lookat, d, azimuth, elevation)


class Replay:
    """A state log set into a model, sample by sample.

    Args:
        log: the state log.
    """

    def __init__(self, log: StateLog) -> None:
        self.log = log
        self.model = log.model()
        if self.model.nq != log.qpos.shape[1]:
            raise ConfigError("state log", "qpos", f"{log.qpos.shape[1]} values a sample for a model with nq = "
                                                   f"{self.model.nq}")
        self.data = mujoco.MjData(self.model)
        self.robots = log.robots
        bodies = []
        for name in self.robots:
            j = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, f"{name}/base_yaw")
            if j < 0:
                raise ConfigError("state log", "model", f"no joint {name}/base_yaw for robot {name}")
            bodies.append(int(self.model.jnt_bodyid[j]))
        self._bodies = np.array(bodies, dtype=int)
        #: every sample's robot base positions (T, R, 2) [m] (world frame, from the kinematics)
        self.base_xy = np.empty((len(log.t), len(bodies), 2))
        for i in range(len(log.t)):
            self.data.qpos[:] = log.qpos[i]
            mujoco.mj_kinematics(self.model, self.data)
            self.base_xy[i] = self.data.xpos[self._bodies, :2]

    def set_time(self, t: float) -> int:
        """Pose the scene as logged at ``t`` [s]; returns the sample index."""
        i = self.log.index_at(t)
        self.data.qpos[:] = self.log.qpos[i]
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_camlight(self.model, self.data)
        return i

    def smoothed_xy(self, t: float, robots: Sequence[int]) -> np.ndarray:
        """Robots' base positions averaged over ``t`` +- :data:`SMOOTH_S` (R x 2) [m]."""
        tt = self.log.t
        a, b = np.searchsorted(tt, t - SMOOTH_S), np.searchsorted(tt, t + SMOOTH_S, side="right")
        if b <= a:
            a = b = self.log.index_at(t)
            b += 1
        return self.base_xy[a:b][:, list(robots)].mean(axis=0)

    def robot_anchors(self) -> np.ndarray:
        """Label anchors above each robot's base in the current pose (R x 3) [m]."""
        xy = self.data.xpos[self._bodies, :2]
        return np.column_stack([xy, np.full(len(xy), LABEL_HEIGHT_M)])

    def site_box(self, t0: float, t1: float) -> tuple[np.ndarray, np.ndarray]:
        """Plan-view box (lo, hi) [m] of the structure, the cache and where the robots are
        between ``t0`` and ``t1``."""
        meta = self.log.meta
        pts = [np.asarray(meta["structure"], float)[:, :2].reshape(-1, 2),
               np.asarray(meta["cache_slots"], float)[:, :2].reshape(-1, 2)]
        c, h = np.asarray(meta["cache_center"], float), np.asarray(meta["cache_half"], float)
        pts.append(np.array([c - h, c + h]))
        a, b = self.log.index_at(t0), self.log.index_at(t1) + 1
        xy = self.base_xy[a:b].reshape(-1, 2)  # where the robots spend the clip (not a start row
        pts.append(np.percentile(xy, [ROBOT_PERCENTILE, 100 - ROBOT_PERCENTILE], axis=0))  # left early)
        allp = np.concatenate(pts)
        pad = MARGIN_M + ROBOT_HALF_M
        return allp.min(axis=0) - pad, allp.max(axis=0) + pad

    def focus(self, i: int) -> list[int]:
        """Robots (indices) handing over or placing a part at sample ``i``."""
        out = []
        for r in range(len(self.robots)):
            if self.log.kind_at(i, r).split(":")[0] in FOCUS_KINDS:
                step = self.log.activity_at(i, r).rpartition(" / ")[2]
                if step not in FOCUS_SKIP_STEPS:
                    out.append(r)
        return out

    def one_group(self, t: float, robots: Sequence[int]) -> list[int]:
        """Of ``robots``, the first and those near it at ``t`` (within :data:`GROUP_M` of its
        smoothed position): a close-up of two handoffs or placements at opposite ends of the
        site would frame the whole site, not either of them."""
        if len(robots) < 2:
            return list(robots)
        xy = self.smoothed_xy(t, robots)
        near = np.linalg.norm(xy - xy[0], axis=1) <= GROUP_M
        return [r for r, ok in zip(robots, near) if ok]

    def follow_camera(self, t: float, robots: Sequence[int], distance: float = FOLLOW_DISTANCE,
                      extra: Sequence[Sequence[float]] = ()) -> mujoco.MjvCamera:
        """A camera on ``robots`` (smoothed base positions) and the plan-view points ``extra``."""
        xy = self.smoothed_xy(t, robots)
        if len(extra):
            xy = np.concatenate([xy, np.asarray(extra, float).reshape(-1, 2)])
        centre = xy.mean(axis=0)
        spread = float(np.max(np.linalg.norm(xy - centre, axis=1))) if len(xy) > 1 else 0.0
        return free_camera((centre[0], centre[1], 0.25), distance + 1.6 * spread, 90.0, FOLLOW_ELEVATION)

    def place_targets(self, i: int, robots: Sequence[int]) -> list[tuple[float, float]]:
        """Plan-view targets (x, y) [m] of the parts ``robots`` are placing at sample ``i``."""
        ids = {p: k for k, p in enumerate(self.log.meta["part_ids"])}
        out = []
        for r in robots:
            if self.log.kind_at(i, r) == "place":
                part = self.log.activity_at(i, r).partition(" / ")[0].split(" ")[-1]
                if part in ids:
                    x, y = self.log.meta["structure"][ids[part]][:2]
                    out.append((float(x), float(y)))
        return out

    def alive(self, i: int) -> list[int]:
        return [r for r in range(len(self.robots)) if self.log.kind_at(i, r) != "dead"]
