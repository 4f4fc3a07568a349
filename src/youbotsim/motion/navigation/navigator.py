"""The navigator: a non-blocking state machine that plans, tracks, brakes and waits for other
robots, replans under a right-of-way rule, and hands over to the precision controller near the
goal.

A goal that cannot be planned even without the other robots (it lies in a static obstacle, or
no path exists on the map) fails at once: waiting would retry it unchanged. One blocked by
robots is planned again only once they moved, and fails after ``blocked_timeout``.

Known limit: two robots whose goals each lie where the other waits (a head-on swap) wait until
``blocked_timeout`` and fail; no robot steps aside.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from youbotsim.errors import PlanningError
from youbotsim.motion.navigation.costmap import CostMap, Obstacle
from youbotsim.motion.navigation.planner import (
    Path,
    PlannerParams,
    path_blocked,
    plan_path,
    truncate_polyline,
)
from youbotsim.motion.navigation.precision import (
    BaseFixPrecisionController,
    ControlStatus,
    PrecisionController,
    PrecisionParams,
)
from youbotsim.motion.navigation.tracker import TrackerParams, TrajectoryTracker
from youbotsim.motion.navigation.velocity import CommandLog, Velocity3, body_command, slew3
from youbotsim.motion.trajectory import BaseLimits, BaseTrajectory, plan_base_trajectory, unwrap_yaw
from youbotsim.physics.localization import Fix

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class NavGoal:
    """Where to drive.

    Attributes:
        base_pose: goal base pose (x [m], y [m], yaw [rad]) in the world frame.
        arm_target_xy: where the arm marker must end up (x, y) [m] with the arm in the pose it
            will hold at the goal; if given, the precision controller servoes on the arm fix,
            otherwise on the base fix (its ``base_pose``).
        straight: drive the straight line from where the robot stands (a placement's short
            drive in or out past parts its arm reaches over, :mod:`youbotsim.site.sweep`),
            not the grid path through cell centres, when the line crosses no lethal cell of
            the static map; the goal is still checked on the map, and the other robots as
            on any path.
    """

    base_pose: tuple[float, float, float]
    arm_target_xy: tuple[float, float] | None = None
    straight: bool = False


@dataclass(frozen=True)
class NavigatorParams:
    """Parameters of the navigator state machine.

    Attributes:
        fine_distance: distance to the goal below which (or when the path trajectory ends)
            the precision controller takes over [m].
        replan_period: least time between replans when the path is blocked [s].
        blocked_timeout: time spent waiting for a free path before failing [s].
        lookahead: length of the remaining path a yielding robot watches for the blocker [m].
        horizon: how far ahead in time the own trajectory is checked against the other
            robots' predicted motion (constant velocity) [s].
        velocity_window: time span over which other robots' velocities are estimated from
            their successive positions [s].
        still_distance: a blocking robot that moved less than this over one replan period is
            taken as parked, and planned around even when it has the right of way [m].
        tracker: trajectory-tracker gains.
        precision: near-goal controller parameters.
        planner: global planner parameters.
    """

    fine_distance: float = 0.10
    replan_period: float = 1.0
    blocked_timeout: float = 30.0
    lookahead: float = 1.5
    horizon: float = 2.0
    velocity_window: float = 0.3
    still_distance: float = 0.02
    tracker: TrackerParams = TrackerParams()
    precision: PrecisionParams = PrecisionParams()
    planner: PlannerParams = PlannerParams()


@dataclass(frozen=True)
class NavObservation:
    """What the navigator sees at one control step.

    Attributes:
        t: simulated time [s].
        fix: the robot's own latest delivered localization fix (or ``None`` before the first).
        others: other robots as obstacles, at their poses as this robot knows them.
    """

    t: float
    fix: Fix | None
    others: Sequence[Obstacle] = ()


class Navigator:
    """Non-blocking navigation to a goal: plan, track, replan, fine-position.

    Call :meth:`step` once per control period with a :class:`NavObservation`; it returns the
    **world-frame** velocity command (vx, vy, wz) for the base actuators. Check :attr:`status`
    (``ARRIVED`` / ``FAILED``, with :attr:`failure` as the reason).

    Traffic rule: when, within the next ``horizon`` seconds of its trajectory, this robot would
    come closer to another robot (predicted at constant velocity, estimated from the positions
    it is given) than the planner's clearance, it brakes and waits (``WAITING``). Once stopped
    it replans around the others every ``replan_period`` if it has the right of way over the
    blocker (higher ``priority``, ties broken by the smaller name), or if the blocker has left
    the old path or is parked; otherwise it yields. A goal inside another robot's disk also
    waits. After ``blocked_timeout`` of waiting it fails.

    Args:
        cost_map: the static cost map.
        goal: where to go.
        limits: base limits.
        params: navigator parameters.
        name: this robot's name (for the right-of-way tie-break).
        priority: this robot's right of way (higher goes first).
    """

    def __init__(
        self,
        cost_map: CostMap,
        goal: NavGoal,
        limits: BaseLimits = BaseLimits(),
        params: NavigatorParams = NavigatorParams(),
        name: str = "",
        priority: float = 0.0,
    ) -> None:
        self.cost_map = cost_map
        self.goal = goal
        self.limits = limits
        self.params = params
        self.name = name
        self.priority = float(priority)
        self.status = ControlStatus.IDLE
        self.failure: str | None = None
        self.path: Path | None = None
        self.trajectory: BaseTrajectory | None = None
        self.n_plans = 0
        self._tracker: TrajectoryTracker | None = None
        self._fine: PrecisionController | None = None
        self._v: Velocity3 = (0.0, 0.0, 0.0)  #: the command in force (vx, vy, wz), floats
        self._t_last: float | None = None
        self._t_blocked: float | None = None
        self._t_last_check = -math.inf
        self._blocker: Obstacle | None = None
        self._blocked_path: list[FloatArray] = []
        self._seen: dict[str, list[tuple[float, FloatArray]]] = {}
        self._log = CommandLog()
        self._last_check_key: tuple[object, ...] = ()
        #: the last plan failed on the static map alone (no robot moving away changes it)
        self._static_failure = False
        #: the other robots (name, centre) when the last plan failed (None: it did not)
        self._failed_among: list[tuple[str, FloatArray]] | None = None
        #: look-ahead instants of the conflict check [s from now] (11 over the horizon)
        self._taus = np.linspace(0.0, self.params.horizon, 11)
        self._tau_list: list[float] = self._taus.tolist()

    @property
    def fine_controller(self) -> PrecisionController | None:
        """The precision controller once it has taken over."""
        return self._fine

    def _yields_to(self, other: Obstacle) -> bool:
        if other.priority != self.priority:
            return other.priority > self.priority
        return other.name < self.name

    def _plan(self, t: float, pose: FloatArray, others: Sequence[Obstacle]) -> bool:
        """Plan a path and a rest-to-rest trajectory from ``pose`` (the robot is stopped)."""
        self.n_plans += 1
        gx, gy, gyaw = self.goal.base_pose
        try:
            path = plan_path(self.cost_map, pose[:2], (gx, gy), others, self.params.planner)
        except PlanningError as exc:
            self.failure = str(exc)
            # without the other robots too? then no robot moving away changes it
            self._static_failure = not others or not self._plans_alone(pose)
            self._failed_among = [(o.name, np.asarray(o.center, dtype=float)) for o in others]
            return False
        self._static_failure = False
        self._failed_among = None
        if self.goal.straight and len(path.waypoints) > 2 and self._line_free(path.waypoints[0], path.waypoints[-1]):
            path = replace(path, waypoints=(path.waypoints[0], path.waypoints[-1]))
        self.path = path
        yaw_goal = unwrap_yaw(pose[2], gyaw)
        wps: list[tuple[float, ...]] = [tuple(w) for w in path.waypoints[1:-1]]
        wps.append((gx, gy, yaw_goal))
        self.trajectory = plan_base_trajectory(pose, wps, limits=self.limits, t_start=t)
        self._tracker = TrajectoryTracker(self.trajectory, self.limits, self.params.tracker)
        self.failure = None
        return True

    def _line_free(self, a: Sequence[float], b: Sequence[float]) -> bool:
        """Whether the straight segment from ``a`` to ``b`` crosses no lethal cell of the static
        map (sampled every half cell)."""
        cm = self.cost_map
        n = max(2, int(math.ceil(math.hypot(b[0] - a[0], b[1] - a[1]) / (0.5 * cm.resolution))) + 1)
        for k in range(n):
            f = k / (n - 1)
            if cm.lethal[cm.cell_of((a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])))]:
                return False
        return True

    def _plans_alone(self, pose: FloatArray) -> bool:
        """Whether a path to the goal exists on the static map (no other robots)."""
        try:
            plan_path(self.cost_map, pose[:2], self.goal.base_pose[:2], (), self.params.planner)
        except PlanningError:
            return False
        return True

    def _others_moved(self, others: Sequence[Obstacle]) -> bool:
        """Whether the other robots moved (or came or went) since the last failed plan."""
        if self._failed_among is None:
            return True
        if len(others) != len(self._failed_among):
            return True
        for o, (name, c) in zip(others, self._failed_among):
            if o.name != name or math.hypot(o.center[0] - c[0], o.center[1] - c[1]) >= self.params.still_distance:
                return True
        return False

    def _brake(self, dt: float) -> Velocity3:
        self._v = slew3(0.0, 0.0, 0.0, self._v, dt, self.limits)
        return self._v

    def _start_fine(self, t: float) -> None:
        g = self.goal
        if g.arm_target_xy is None:
            self._fine = BaseFixPrecisionController(g.base_pose[:2], g.base_pose[2], t,
                                                    self.limits, self.params.precision, self._v)
        else:
            self._fine = PrecisionController(g.arm_target_xy, g.base_pose[2], t, self.limits,
                                             self.params.precision, self._v)
        self.status = ControlStatus.FINE

    def _wait(self, t: float, why: str, blocker: Obstacle | None, path: list[FloatArray]) -> None:
        self.status = ControlStatus.WAITING
        if self._t_blocked is None:
            self._t_blocked = t
        self._t_last_check = t
        self.failure = why
        self._blocker = blocker
        self._blocked_path = path

    def step_body(self, obs: NavObservation) -> FloatArray:
        """:meth:`step`, with the command rotated into the robot's own frame, as
        ``world.RobotCommand.base_velocity`` takes it (:func:`body_command`)."""
        v = self._step(obs.t, obs.fix, obs.others)
        # the commands since the fix, for the yaw's dead reckoning: kept only by this entry
        # point (a caller of :meth:`step` rotates the command itself, and a log it never
        # reads would grow by one entry a period)
        self._log.add(obs.t, v)
        return body_command(v, obs.fix, obs.t, self._log)

    def step(self, obs: NavObservation) -> FloatArray:
        """World-frame velocity command (vx [m/s], vy [m/s], wz [rad/s]) for time ``obs.t``."""
        return np.array(self._step(obs.t, obs.fix, obs.others))

    def step3(self, t: float, fix: Fix | None, others: Sequence[Obstacle] = ()) -> Velocity3:
        """:meth:`step` on floats, without building a :class:`NavObservation`."""
        return self._step(t, fix, others)

    def _step(self, t: float, fix: Fix | None, others: Sequence[Obstacle]) -> Velocity3:
        t = float(t)
        dt = 0.0 if self._t_last is None else t - self._t_last
        self._t_last = t
        status = self.status
        if status is ControlStatus.ARRIVED or status is ControlStatus.FAILED:
            return self._brake(dt)
        if status is ControlStatus.FINE:
            assert self._fine is not None
            self._v = self._fine.step3(t, fix)
            if self._fine.status in (ControlStatus.ARRIVED, ControlStatus.FAILED):
                self.status = self._fine.status
                if self.status == ControlStatus.FAILED:
                    self.failure = (f"precision positioning timed out with error "
                                    f"{self._fine.error_xy * 1000:.1f} mm")
            return self._v
        if fix is None:
            return self._brake(dt)
        p = fix.base.position
        # the fix's planar pose as floats (the values of ``fix.base_planar``); its array only
        # where numpy needs it (planning, the conflict check)
        px, py, pyaw = float(p[0]), float(p[1]), fix.base.yaw
        if status is ControlStatus.IDLE:
            if not self._plan(t, fix.base_planar, others):
                if self._static_failure:  # waiting changes nothing: fail now
                    self.status = ControlStatus.FAILED
                    return self._brake(dt)
                self._wait(t, self.failure or "no path", None, [])
                return self._brake(dt)
            self.status = ControlStatus.TRACKING
        if self.status is ControlStatus.WAITING:
            if not self._resume(t, fix.base_planar, others):
                assert self._t_blocked is not None
                if t - self._t_blocked > self.params.blocked_timeout:
                    self.status = ControlStatus.FAILED
                    self.failure = f"blocked for {t - self._t_blocked:.1f} s: {self.failure}"
                return self._brake(dt)
        # TRACKING
        assert self._tracker is not None and self.trajectory is not None
        gx, gy, _ = self.goal.base_pose
        if math.hypot(gx - px, gy - py) < self.params.fine_distance or \
                self.trajectory.done(fix.stamp):
            self._start_fine(t)
            assert self._fine is not None
            self._v = self._fine.step3(t, fix)
            return self._v
        if others and self._others_changed(t, others, fix.stamp):
            self._observe_others(t, others)
            pose = fix.base_planar
            blocker = self._conflict(t, pose, others)
            if blocker is not None:
                ahead = truncate_polyline(self._remaining_path(t, pose), self.params.lookahead)
                self._wait(t, f"path blocked by {blocker.name}", blocker, ahead)
                return self._brake(dt)
        v = self._tracker.command3(t, (px, py, pyaw), fix.stamp)
        self._v = slew3(*v, self._v, dt, self.limits, 1.5)
        return self._v

    def _resume(self, t: float, pose: FloatArray, others: Sequence[Obstacle]) -> bool:
        """In WAITING: decide whether to replan now; True when tracking again."""
        stopped = math.hypot(self._v[0], self._v[1]) < 1e-3 and abs(self._v[2]) < 1e-3
        if not stopped or t - self._t_last_check < self.params.replan_period:
            return False
        self._t_last_check = t
        go = True
        if self._blocker is not None:
            now = next((o for o in others if o.name == self._blocker.name), None)
            if now is not None and self._yields_to(now):
                moved = math.hypot(now.center[0] - self._blocker.center[0],
                                   now.center[1] - self._blocker.center[1])
                still_on_path = path_blocked(self.cost_map, self._blocked_path, [now],
                                             self.params.planner) is not None
                go = moved < self.params.still_distance or not still_on_path
            self._blocker = now
        if not go:
            return False
        if self._failed_among is not None and not self._others_moved(others):
            return False  # the plan that failed would fail again unchanged
        if not self._plan(t, pose, others):
            if self._static_failure:
                self.status = ControlStatus.FAILED
            return False
        self._observe_others(t, others)
        if self._conflict(t, pose, others) is not None:
            return False
        self.status = ControlStatus.TRACKING
        self._t_blocked = None
        self._blocker = None
        return True

    def _others_changed(self, t: float, others: Sequence[Obstacle], own_stamp: float) -> bool:
        """Whether to run the conflict check: at each new fix of this robot (10 Hz), when the
        set of other robots changes, or always when the others carry no stamps."""
        if any(o.stamp is None for o in others):
            return True
        key = (own_stamp,) + tuple(o.name for o in others)
        if key != self._last_check_key:
            self._last_check_key = key
            return True
        return False

    def _observe_others(self, t: float, others: Sequence[Obstacle]) -> None:
        """Record other robots' positions for velocity estimates."""
        for o in others:
            stamp = float(o.stamp) if o.stamp is not None else t
            hist = self._seen.setdefault(o.name, [])
            if not hist or stamp > hist[-1][0]:
                hist.append((stamp, np.asarray(o.center, dtype=float)))
            # keep one sample older than the window
            while len(hist) > 2 and hist[1][0] <= stamp - self.params.velocity_window:
                hist.pop(0)

    def _velocity_floats(self, o: Obstacle) -> tuple[float, float]:
        """Another robot's planar velocity as floats: given, or estimated from its positions
        over the velocity window (zero with too short a history)."""
        if o.velocity is not None:
            vx, vy = np.asarray(o.velocity, dtype=float).tolist()
            return vx, vy
        hist = self._seen.get(o.name, [])
        if len(hist) < 2 or hist[-1][0] - hist[0][0] < 0.5 * self.params.velocity_window:
            return 0.0, 0.0
        (t0, c0), (t1, c1) = hist[0], hist[-1]
        dt = t1 - t0
        x0, y0 = c0.tolist()
        x1, y1 = c1.tolist()
        return (x1 - x0) / dt, (y1 - y0) / dt

    def _conflict(self, t: float, pose: FloatArray, others: Sequence[Obstacle]) -> Obstacle | None:
        """The first robot this one would come too close to within the horizon, if any.

        The own motion is the reference trajectory (offset to the fix, so a lagging robot is
        checked where it is); the others move at their estimated velocities. Separating from
        a robot one is already too close to is never a conflict.
        """
        assert self.trajectory is not None
        # on floats, the same operations as the array forms (``t + taus``, the positions, the
        # offset to the fix, ``np.linalg.norm(axis=1)`` of a pair as the sqrt of the sum of
        # the two squares)
        tau_l = self._tau_list
        own = self.trajectory.positions_floats([t + tau for tau in tau_l])
        px, py = float(pose[0]), float(pose[1])
        dx0, dy0 = px - own[0][0], py - own[0][1]
        own_l = [(x + dx0, y + dy0) for x, y in own]
        res = self.cost_map.resolution
        for o in others:
            cx, cy = float(o.center[0]), float(o.center[1])
            vx, vy = self._velocity_floats(o)
            r = o.radius + self.cost_map.robot_radius + self.params.planner.robot_margin - res
            limit = None
            for (ox, oy), tau in zip(own_l, tau_l):
                dx, dy = ox - (cx + tau * vx), oy - (cy + tau * vy)
                d = math.sqrt(dx * dx + dy * dy)
                if limit is None:
                    limit = min(r, d - res)
                if d < limit:
                    return o
        return None

    def _remaining_path(self, t: float, pose: FloatArray) -> list[FloatArray]:
        """The planned polyline from the current reference point on."""
        assert self.path is not None and self.trajectory is not None
        p_ref = self.trajectory.sample(t)[0][:2]
        w = [np.asarray(p, dtype=float) for p in self.path.waypoints]
        best, best_d = 0, math.inf
        for k in range(len(w) - 1):
            ab = w[k + 1] - w[k]
            den = float(ab @ ab)
            s = 0.0 if den == 0.0 else min(max(float((p_ref - w[k]) @ ab) / den, 0.0), 1.0)
            d = float(np.linalg.norm(w[k] + s * ab - p_ref))
            if d < best_d:
                best, best_d = k, d
        return [p_ref] + w[best + 1:]
