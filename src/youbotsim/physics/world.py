"""The world: the one place that steps the physics.

Agents and skills never touch ``MjData``. Each control period the world hands every robot a
:class:`RobotObservation` (what a real youBot could know: its own joint encoders, the
newest localization fix delivered to it, and the simulated time) and takes back a
:class:`RobotCommand` (base velocity in the robot's own frame, arm joint targets, gripper
opening). It applies the commands to the actuators, steps MuJoCo ``substeps`` times (in runs
between localization captures, each capture at the substep where it falls due), feeds the
localization system with ground truth and checks the physics for blow-ups.

Ground truth (part poses, robot poses) is available from the world for metrics and tests
only: see :meth:`World.truth_part_pose` and friends.

The control period is a whole multiple of the physics timestep; both are set once, in
:class:`WorldConfig` and :class:`~youbotsim.physics.options.PhysicsOptions`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Callable, Mapping, Sequence

import mujoco
import numpy as np
from numpy.typing import NDArray

from youbotsim import constants as C
from youbotsim.blueprint import Pose
from youbotsim.errors import ConfigError, PhysicsError
from youbotsim.physics.localization import Fix, Localization, LocalizationConfig
from youbotsim.physics.network import BernoulliLoss, ConstantLatency, Envelope, Network, NoLoss, UniformLatency
from youbotsim.physics.robot import GRIPPER_SATURATION_ERROR, RobotIndex
from youbotsim.physics.scene import TeamScene

FloatArray = NDArray[np.float64]

#: warnings that end a trial: the simulation is no longer trustworthy
_FATAL_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADCTRL,
)


_sum = mujoco.mju_sum  #: the sum of a contiguous float vector

#: applied generalized force [N] that holds a robot's tree awake (see ``World._hold_commanded_awake``)
_NUDGE = 1e-300


@dataclass
class _Sleeper:
    """A robot whose tree may sleep: its actuators, the dof nudged awake, its quiet time."""

    name: str
    act: slice | list[int]  #: its actuator ids (a slice when consecutive)
    dof: int
    quiet_needed: int  #: control periods with unchanged controls before it may sleep
    last: list[float]  #: its controls at the last change
    quiet_periods: int = 0
    nudged: bool = False  #: its dof holds the nudge now


@dataclass(frozen=True)
class NetworkConfig:
    """The WiFi stand-in.

    Attributes:
        latency_s: base one-way message latency [s].
        jitter_s: extra uniform latency in [0, jitter_s] [s].
        loss: probability that a message is lost [0, 1).
    """

    latency_s: float = 0.02
    jitter_s: float = 0.02
    loss: float = 0.0

    def __post_init__(self) -> None:
        for key in ("latency_s", "jitter_s"):
            v = getattr(self, key)
            if not (math.isfinite(v) and v >= 0.0):
                raise ConfigError("NetworkConfig", key, f"must be >= 0, got {v!r}")
        if not (0.0 <= self.loss < 1.0):
            raise ConfigError("NetworkConfig", "loss", f"must be in [0, 1), got {self.loss!r}")

    def make(self, rng: np.random.Generator) -> Network:
        """A :class:`~youbotsim.physics.network.Network` drawing from ``rng``."""
        latency = (
            UniformLatency(self.latency_s, self.latency_s + self.jitter_s)
            if self.jitter_s > 0.0
            else ConstantLatency(self.latency_s)
        )
        loss = BernoulliLoss(self.loss) if self.loss > 0.0 else NoLoss()
        return Network(rng=rng, latency=latency, loss=loss)


@dataclass(frozen=True)
class WorldConfig:
    """Timing and sensing of the world.

    Attributes:
        control_period: period of the robots' control loop [s]; a whole multiple of the
            physics timestep.
        localization: the Vicon model.
        network: the WiFi model.
        register_robots: register every robot (by name) as an endpoint of the network, so
            robots can message each other by name and :meth:`World.tick` delivers their mail.
    """

    control_period: float = 0.02
    localization: LocalizationConfig = field(default_factory=LocalizationConfig)
    network: NetworkConfig = field(default_factory=NetworkConfig)
    register_robots: bool = True


@dataclass(frozen=True)
class RobotObservation:
    """What one robot knows at one control step.

    Attributes:
        robot: robot name (its prefix without the slash, e.g. ``youbot0``).
        t: simulated time [s].
        q_arm: arm joint encoder readings [rad] (5).
        qd_arm: arm joint velocities [rad/s] (5).
        finger_opening: total finger opening beyond the mount gap, from the finger encoders [m].
        fix: newest localization fix delivered to the robot, or ``None`` before the first.
        others: newest delivered fixes of the other robots, by name (the paper's Vicon
            broadcast every robot's pose to every robot, for collision avoidance); a read-only
            mapping, shared by the observations until the next fix arrives.
    """

    robot: str
    t: float
    q_arm: FloatArray
    qd_arm: FloatArray
    finger_opening: float
    fix: Fix | None
    others: Mapping[str, Fix] = field(default_factory=dict)


@dataclass(frozen=True)
class RobotCommand:
    """What one robot asks of its motors for one control period.

    Attributes:
        base_velocity: (vx [m/s], vy [m/s], wz [rad/s]) in the robot's own frame; the wheels
            (here the world) turn it into motion.
        arm_q: arm joint position targets [rad] (5), or ``None`` to hold the last targets.
        gripper_opening: total finger opening target [m] (0 = closed on the mount gap,
            0.023 = fully open), or ``None`` to hold. The actuator is force-limited, so
            closing on a part squeezes it with the grip force.
    """

    base_velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    arm_q: tuple[float, ...] | None = None
    gripper_opening: float | None = None


HOLD = RobotCommand()

#: a robot's controller: (observation, newly delivered messages) -> command
Controller = Callable[["RobotObservation", Sequence[Envelope]], RobotCommand]


def _id(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> int:
    i = mujoco.mj_name2id(model, kind, name)
    if i < 0:
        raise ConfigError("team scene", name, f"no {kind.name[6:].lower()} of that name")
    return int(i)


def _as_slice(addresses: Sequence[int]) -> slice | NDArray[np.intp]:
    """Consecutive addresses as a slice (cheaper to index with), else an index array."""
    a = list(addresses)
    if a and a == list(range(a[0], a[0] + len(a))):
        return slice(a[0], a[0] + len(a))
    return np.array(a, dtype=np.intp)


def _site_pose(data: mujoco.MjData, site: int) -> Pose:
    """The world pose of a site (quaternion with w >= 0)."""
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, data.site_xmat[site])
    w, x, y, z = q.tolist()
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    return Pose(tuple(data.site_xpos[site].tolist()), (w, x, y, z))  # type: ignore[arg-type]


class World:
    """Steps the team scene and mediates everything the robots sense and do.

    Args:
        scene: the built team scene.
        config: timing and sensing.
        seed: the trial's seed; localization noise and network latency/loss draw from
            independent generators spawned from it.
        data: an ``MjData`` to start from (default: the scene's ``home`` keyframe).

    Raises:
        ConfigError: the control period is not a whole multiple of the timestep.
    """

    def __init__(
        self,
        scene: TeamScene,
        config: WorldConfig | None = None,
        seed: int = 0,
        data: mujoco.MjData | None = None,
    ) -> None:
        self.scene = scene
        self.config = config or WorldConfig()
        self.model = scene.model
        self.data = data if data is not None else scene.make_data()
        ts = float(self.model.opt.timestep)
        n = self.config.control_period / ts
        if n < 1.0 - 1e-9 or abs(n - round(n)) > 1e-6:
            raise ConfigError(
                "WorldConfig", "control_period",
                f"{self.config.control_period!r} s is not a whole multiple of the timestep {ts!r} s",
            )
        self.substeps = int(round(n))
        self._timestep = ts
        self.control_period = self.substeps * ts
        ss = np.random.SeedSequence(int(seed))
        loc_ss, net_ss, _ = ss.spawn(3)
        self._robots = [RobotIndex(self.model, p) for p in scene.robot_prefixes]
        self.robot_names: tuple[str, ...] = tuple(r.name for r in self._robots)
        self._by_name = {r.name: r for r in self._robots}
        self.localization = Localization(
            self.robot_names, self.config.localization, np.random.default_rng(loc_ss)
        )
        self.network = self.config.network.make(np.random.default_rng(net_ss))
        if self.config.register_robots:
            for name in self.robot_names:
                self.network.register(name)
        self._inbox: dict[str, list[Envelope]] = {name: [] for name in self.robot_names}
        #: per robot: (arm qpos index, arm dof index, finger qpos a, finger qpos b) for observe;
        #: index arrays, as indexing with one copies in one step (cheaper than a slice's copy)
        self._obs_index = {
            r.name: (np.array(r.arm_qpos, dtype=np.intp), np.array(r.arm_dof, dtype=np.intp),
                     int(r.finger_qpos[0]), int(r.finger_qpos[1]))
            for r in self._robots
        }
        self._fixes: dict[str, Fix] = {}
        self._fixes_t = math.nan
        #: per robot: the other robots' newest fixes (read-only; rebuilt when a fix arrives)
        self._others_of: dict[str, Mapping[str, Fix]] = {}
        #: per geom: index of its robot, or -1 (Python ints, for record_collisions)
        self._owner_of_geom: list[int] = self._geom_owners().tolist()
        self._floor_geom = _id(self.model, mujoco.mjtObj.mjOBJ_GEOM, C.FLOOR_GEOM)
        #: robot-robot contacts seen at control steps, one entry per contact episode (when it
        #: began): (time [s], robot a, robot b); ground truth
        self.robot_collisions: list[tuple[float, str, str]] = []
        self._touching: set[tuple[str, str]] = set()
        #: per robot: the model's own grip force [N] and finger damping [N s/m]
        self._grip0 = {
            r.name: (float(self.model.actuator_forcerange[r.gripper_ctrl][1]),
                     tuple(float(self.model.dof_damping[d]) for d in r.finger_dof))
            for r in self._robots
        }
        self._dead: set[str] = set()
        self._warnings0 = self.data.warning.number.copy()
        # per-step bookkeeping without per-step allocations: index arrays per robot, and
        # views of the MjData arrays (fixed buffers for the life of ``self.data``)
        self._arm_act = {r.name: _as_slice(r.arm_ctrl.tolist()) for r in self._robots}
        #: per robot, for apply: (yaw qpos address, base x/y/yaw actuators, arm actuators,
        #: gripper actuator) as Python ints and a slice (numpy integers index more slowly)
        self._apply_index = {
            r.name: (int(r.base_qpos[2]), *(int(a) for a in r.base_ctrl), self._arm_act[r.name],
                     int(r.gripper_ctrl))
            for r in self._robots
        }
        self._qpos: FloatArray = self.data.qpos
        self._qvel: FloatArray = self.data.qvel
        self._ctrl: FloatArray = self.data.ctrl
        self._warning_number = self.data.warning.number
        self._fatal_counts = tuple((int(k), int(self._warnings0[k])) for k in _FATAL_WARNINGS)
        #: per robot in order, its base and arm marker sites (as ints and as an index array),
        #: and a scratch for their quaternions
        self._marker_site_ids = [int(s) for r in self._robots for s in (r.base_marker_site, r.arm_marker_site)]
        self._marker_sites = np.array(self._marker_site_ids, dtype=np.intp)
        self._marker_quat = np.empty((len(self._marker_site_ids), 4))
        self._sleepers = self._robot_sleepers()
        self._robot_tree = {
            r.name: int(self.model.body_treeid[_id(self.model, mujoco.mjtObj.mjOBJ_BODY, r.prefix + C.ROBOT_ROOT_BODY)])
            for r in self._robots
        }
        self._capture()

    # -- time ------------------------------------------------------------------------------
    @property
    def t(self) -> float:
        """Simulated time [s]."""
        return float(self.data.time)

    # -- robots ----------------------------------------------------------------------------
    def kill(self, robot: str) -> None:
        """Robot ``robot`` stops dead: its base stops, its arm and gripper freeze, it ignores
        commands from now on (its agent should be stopped too)."""
        r = self._by_name[robot]
        self._dead.add(robot)
        self.data.ctrl[r.base_ctrl] = 0.0
        self.data.ctrl[r.arm_ctrl] = self.data.qpos[r.arm_qpos]

    def is_dead(self, robot: str) -> bool:
        """Whether :meth:`kill` stopped ``robot``."""
        return robot in self._dead

    def robot_index(self, robot: str) -> RobotIndex:
        """The model addresses (qpos, dof, actuators, sites) of ``robot``."""
        return self._by_name[robot]

    def observe(self, robot: str) -> RobotObservation:
        """The observation of ``robot`` at the current time."""
        t = float(self.data.time)
        if self._fixes_t != t:  # every robot's newest fix, once per instant
            # (before the earliest pending fix arrives, the newest fixes are the same ones)
            if t >= self.localization.next_arrival():
                fixes = self.localization.latest_all(t)
                old = self._fixes
                if len(fixes) != len(old) or any(fixes.get(n) is not f for n, f in old.items()):
                    self._fixes = fixes  # a new fix arrived (10 Hz): the others' views change
                    self._others_of = {}
            self._fixes_t = t
        fixes = self._fixes
        others = self._others_of.get(robot)
        if others is None:
            others = MappingProxyType({n: f for n, f in fixes.items() if n != robot})
            self._others_of[robot] = others
        q_idx, qd_idx, fa, fb = self._obs_index[robot]
        qpos = self._qpos
        # copies (indexing with an array copies): the observation must not change with the state
        return RobotObservation(robot, t, qpos[q_idx], self._qvel[qd_idx],
                                float(qpos[fa] + qpos[fb]), fixes.get(robot), others)

    def apply(self, robot: str, cmd: RobotCommand) -> None:
        """Set the actuators of ``robot`` from ``cmd`` (ignored for a dead robot)."""
        if robot in self._dead:
            return
        yaw_adr, ax, ay, az, arm, grip = self._apply_index[robot]
        ctrl = self._ctrl
        yaw = float(self._qpos[yaw_adr])
        vx, vy, wz = cmd.base_velocity
        c, s = math.cos(yaw), math.sin(yaw)
        ctrl[ax] = c * vx - s * vy
        ctrl[ay] = s * vx + c * vy
        ctrl[az] = wz
        if cmd.arm_q is not None:
            ctrl[arm] = cmd.arm_q
        if cmd.gripper_opening is not None:
            ctrl[grip] = cmd.gripper_opening

    # -- stepping --------------------------------------------------------------------------
    def step(self, commands: Mapping[str, RobotCommand] | None = None) -> None:
        """Apply ``commands`` (robots not named keep their controls), advance one control
        period, feed localization.

        Raises:
            PhysicsError: NaN/Inf in the state or a fatal MuJoCo warning.
        """
        if commands:
            for name, cmd in commands.items():
                self.apply(name, cmd)
        if self._sleepers:
            self._hold_commanded_awake()
        m, d = self.model, self.data
        loc = self.localization
        # The physics advances in runs of substeps, each up to the next localization capture.
        # ``t >= t_due`` is the test of ``loc.due``; the run's length comes from replaying
        # MuJoCo's clock (``time += timestep`` per step), so captures happen at exactly the
        # substep at which a per-substep check would take them.
        t_due = loc.next_capture_time() - 1e-9
        ts = self._timestep
        step = mujoco.mj_step
        left = self.substeps
        while left:
            t = float(d.time)
            k = 0
            while k < left:
                t += ts
                k += 1
                if t >= t_due:
                    break
            step(m, d, k)
            left -= k
            if d.time >= t_due:
                self._capture()
                t_due = loc.next_capture_time() - 1e-9
        self.check_physics()

    def _robot_sleepers(self) -> list["_Sleeper"]:
        """The robots whose tree may sleep (``PhysicsOptions.robot_sleep``), with their state."""
        m = self.model
        if not m.opt.enableflags & mujoco.mjtEnableBit.mjENBL_SLEEP:
            return []
        quiet = max(1, int(round(self.scene.config.physics.robot_sleep_after / self.control_period)))
        out = []
        for r in self._robots:
            tree = int(m.body_treeid[_id(m, mujoco.mjtObj.mjOBJ_BODY, r.prefix + C.ROBOT_ROOT_BODY)])
            if m.tree_sleep_policy[tree] != int(mujoco.mjtSleepPolicy.mjSLEEP_ALLOWED):
                continue
            ids = [int(a) for a in (*r.base_ctrl, *r.arm_ctrl, r.gripper_ctrl)]
            act = slice(ids[0], ids[-1] + 1) if ids == list(range(ids[0], ids[-1] + 1)) else ids
            ctrl = self._ctrl.tolist()
            out.append(_Sleeper(r.name, act, int(r.base_dof[0]), quiet, [ctrl[a] for a in ids]))
        return out

    def _hold_commanded_awake(self) -> None:
        """Keep a robot awake while its controls changed within its quiet time, and wake it
        (if asleep) when they change: MuJoCo wakes, and keeps awake, a tree with a nonzero
        applied force (``mj_wake``), and a change of ``ctrl`` alone wakes nothing. The force,
        1e-300 N on the base's x slide, is far below anything the solver can resolve."""
        ctrl, qfrc = self._ctrl.tolist(), self.data.qfrc_applied
        for s in self._sleepers:
            # floats: == as np.array_equal (no NaN in ctrl)
            c = ctrl[s.act.start:s.act.stop] if isinstance(s.act, slice) else [ctrl[a] for a in s.act]
            if c != s.last:
                s.last, s.quiet_periods = c, 0
            elif s.quiet_periods < s.quiet_needed:
                s.quiet_periods += 1
            nudge = s.quiet_periods < s.quiet_needed
            if nudge or s.nudged:  # writes only what changes (nothing else writes it)
                qfrc[s.dof] = _NUDGE if nudge else 0.0
                s.nudged = nudge

    def inbox(self, robot: str) -> list[Envelope]:
        """Take the messages delivered to ``robot`` so far (each message is returned once)."""
        t_next = self.network.next_time()
        if t_next is not None and t_next <= self.data.time:
            for env in self.network.deliver(self.t):
                self._inbox.setdefault(env.to, []).append(env)
        out = self._inbox.get(robot, [])
        self._inbox[robot] = []
        return out

    def tick(self, controllers: Mapping[str, "Controller"]) -> dict[str, RobotCommand]:
        """One control period of closed-loop control: every controller gets its robot's
        observation and newly delivered messages and returns a command; then :meth:`step`.

        ``controllers`` maps robot names to callables ``(obs, inbox) -> RobotCommand``, e.g. a
        skill's ``step``. Robots without a controller (or dead ones) keep their controls.
        Also records robot-robot contacts (:attr:`robot_collisions`).
        """
        commands = {}
        for name, ctrl in controllers.items():
            if name in self._dead:
                continue
            commands[name] = ctrl(self.observe(name), self.inbox(name))
        self.step(commands)
        self.record_collisions()
        return commands

    def set_grip_force(self, robot: str, grip_force: float) -> None:
        """Set the force each pad of ``robot`` presses with [N]: its gripper actuator's force
        limit and gain (as :func:`youbotsim.physics.robot.set_grip_force` does on a spec).

        The finger joints' damping is scaled with the force, so the fingers close and open at
        the same speed whatever the force: like the real gripper's motor controller, the force
        limit caps only the squeeze.
        """
        f = float(grip_force)
        if not (math.isfinite(f) and 0.0 < f <= 100.0):
            raise ConfigError("World.set_grip_force", "grip_force", f"must be in (0, 100] N, got {grip_force!r}")
        r = self._by_name[robot]
        a = r.gripper_ctrl
        f0, damping0 = self._grip0[robot]
        kp = f / GRIPPER_SATURATION_ERROR
        self.model.actuator_forcerange[a] = (-f, f)
        self.model.actuator_gainprm[a, 0] = kp
        self.model.actuator_biasprm[a, 1] = -kp
        for dof, d0 in zip(r.finger_dof, damping0):
            self.model.dof_damping[dof] = d0 * f / f0
        for s in self._sleepers:  # a model change: the robot must react
            if s.name == robot:
                s.quiet_periods = 0

    def check_physics(self) -> None:
        """Raise :class:`PhysicsError` if the simulation has blown up."""
        # The warning counters are the real check: MuJoCo counts mjWARN_BADQPOS/BADQVEL for
        # a NaN or huge (> mjMAXVAL) state and mjWARN_BADQACC for a bad acceleration (and then
        # resets the state, so the state alone may look fine afterwards).
        w = self._warning_number.tolist()
        for kind, n0 in self._fatal_counts:
            if w[kind] > n0:
                raise PhysicsError(f"MuJoCo warning {mujoco.mjtWarning(kind).name}", self.t)
        # One sum each is NaN/Inf exactly when an entry is (entries stay below mjMAXVAL = 1e10,
        # or MuJoCo warns, so no sum of finite entries overflows, in whatever order it adds):
        # cheaper than an elementwise isfinite on every control period (``mju_sum`` costs
        # half of ``np.add.reduce``, a numpy reduction's set-up).
        if not math.isfinite(_sum(self._qpos) + _sum(self._qvel)):
            raise PhysicsError("non-finite state", self.t)

    # -- ground truth: for the world, the metrics and the tests only ------------------------
    def _capture(self) -> None:
        """Hand the true marker poses to the localization (a capture is due now)."""
        d = self.data
        sites = self._marker_site_ids
        xmat, quat, mat2quat = d.site_xmat, self._marker_quat, mujoco.mju_mat2Quat
        for i, site in enumerate(sites):
            mat2quat(quat[i], xmat[site])
        xyz = d.site_xpos[self._marker_sites].tolist()
        wxyz = quat.tolist()
        for q in wxyz:  # the quaternion with w >= 0, as _site_pose gives it
            if q[0] < 0.0:
                q[0], q[1], q[2], q[3] = -q[0], -q[1], -q[2], -q[3]
        self.localization.sample_markers(
            d.time, [(xyz[i], wxyz[i], xyz[i + 1], wxyz[i + 1]) for i in range(0, len(sites), 2)])

    def truth_base_pose(self, robot: str) -> FloatArray:
        """True planar base pose (x [m], y [m], yaw [rad]) of ``robot``."""
        r = self._by_name[robot]
        return self.data.qpos[r.base_qpos].copy()

    def truth_pinch(self, robot: str) -> Pose:
        """True world pose of the ``pinch_site`` of ``robot``."""
        return _site_pose(self.data, self._by_name[robot].pinch_site)

    def truth_part_pose(self, part_name: str) -> Pose:
        """True world pose of part ``part_name`` (e.g. ``beam_03/``)."""
        sl = self.scene.part_qpos_slice(part_name)
        q = self.data.qpos[sl]
        return Pose(tuple(float(v) for v in q[:3]), tuple(float(v) for v in q[3:]))  # type: ignore[arg-type]

    def _geom_owners(self) -> NDArray[np.int64]:
        """Per geom: index of the robot it belongs to, or -1."""
        m = self.model
        owner = np.full(m.ngeom, -1, dtype=np.int64)
        roots = {}
        for k, r in enumerate(self._robots):
            roots[_id(m, mujoco.mjtObj.mjOBJ_BODY, r.prefix + C.ROBOT_ROOT_BODY)] = k
        for g in range(m.ngeom):
            b = int(m.geom_bodyid[g])
            while b > 0 and b not in roots:
                b = int(m.body_parentid[b])
            if b in roots:
                owner[g] = roots[b]
        return owner

    def record_collisions(self) -> None:
        """Add the robot-robot contact episodes that began at this instant to
        :attr:`robot_collisions` (:meth:`tick` does it after every period)."""
        d = self.data
        now: set[tuple[str, str]] = set()
        if d.ncon:
            # a loop over the contacts' geom pairs as Python ints: cheaper than numpy's
            # indexing and reductions for the tens of contacts a period has
            owner = self._owner_of_geom
            for g1, g2 in d.contact.geom.tolist():  # (ncon, 2)
                a = owner[g1]
                if a >= 0:
                    b = owner[g2]
                    if b >= 0 and a != b:
                        na, nb = sorted((self._robots[a].name, self._robots[b].name))
                        now.add((na, nb))
        if not now and not self._touching:
            return
        if self._sleepers:  # two robots asleep against each other still touch (no contacts listed)
            now |= {p for p in self._touching if self._asleep(p[0]) and self._asleep(p[1])}
        for pair in sorted(now - self._touching):
            self.robot_collisions.append((self.t, pair[0], pair[1]))
        self._touching = now

    def part_lowest_point(self, part_name: str) -> float:
        """Ground truth: height of the lowest corner of the part's collision boxes [m]."""
        m, d = self.model, self.data
        body = self.scene.part_body(part_name)
        lowest = math.inf
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
        for g in range(m.ngeom):
            if m.geom_bodyid[g] != body or not (m.geom_contype[g] or m.geom_conaffinity[g]):
                continue
            R = d.geom_xmat[g].reshape(3, 3)
            if int(m.geom_type[g]) == int(mujoco.mjtGeom.mjGEOM_BOX):
                corners = d.geom_xpos[g] + (signs * m.geom_size[g]) @ R.T
                lowest = min(lowest, float(corners[:, 2].min()))
            else:
                lowest = min(lowest, float(d.geom_xpos[g][2] - m.geom_rbound[g]))
        return lowest

    def part_touches_floor(self, part_name: str, tolerance: float = 0.001) -> bool:
        """Ground truth: ``part_name`` is in contact with the floor (a contact, or, for a part
        asleep and so without contacts, its lowest corner within ``tolerance`` [m] of it)."""
        m, d = self.model, self.data
        body = self.scene.part_body(part_name)
        floor = self._floor_geom
        for i in range(d.ncon):
            c = d.contact[i]
            if (c.geom1 == floor and m.geom_bodyid[c.geom2] == body) or (
                    c.geom2 == floor and m.geom_bodyid[c.geom1] == body):
                return True
        return self.part_lowest_point(part_name) < tolerance

    def placement_error(
        self, part_name: str, T_world_target: Pose, symmetric: bool = True
    ) -> tuple[float, float]:
        """Ground truth: (position error [m], rotation error [rad]) of ``part_name`` against
        a target pose; the rotation error is the angle of the relative rotation. With
        ``symmetric`` the part counts as unchanged when turned by pi about its own z axis
        (beams and cubes are), so the smaller of the two angles is returned."""
        pose = self.truth_part_pose(part_name)
        dp = math.dist(pose.position, T_world_target.position)
        q1 = np.asarray(pose.quaternion, dtype=float)
        q1 = q1 / np.linalg.norm(q1)
        q2 = np.asarray(T_world_target.quaternion, dtype=float)
        q2 = q2 / np.linalg.norm(q2)
        candidates = [q2]
        if symmetric:  # q2 * (0, 0, 0, 1): turned by pi about the part's z
            w, x, y, z = q2
            candidates.append(np.array([-z, y, -x, w]))
        angle = min(2.0 * math.acos(min(1.0, abs(float(np.dot(q1, c))))) for c in candidates)
        return dp, angle

    def part_at_rest(self, part_name: str, speed: float = 0.005) -> bool:
        """Ground truth: the part moves slower than ``speed`` [m/s] (and rad/s)."""
        adr = int(self.model.jnt_dofadr[self.model.body_jntadr[self.scene.part_body(part_name)]])
        return bool(np.all(np.abs(self.data.qvel[adr: adr + 6]) < speed))

    def parts_touching_fingers(self, robot: str) -> set[str]:
        """Parts (by name) in contact with both finger pads of ``robot`` (ground truth).

        A sleeping robot has no contacts in ``MjData`` (MuJoCo skips sleeping pairs), so for
        it the pads' signed distance to every part's collision geoms decides (touching: under
        0.1 mm, i.e. the resting penetration of a held part)."""
        m, d = self.model, self.data
        prefix = self._by_name[robot].prefix
        pads = {
            _id(m, mujoco.mjtObj.mjOBJ_GEOM, prefix + g): side
            for side, g in enumerate(C.FINGER_PAD_GEOMS)
        }
        if self._asleep(robot):
            return self._parts_near_pads(pads)
        touching: dict[str, set[int]] = {}
        for i in range(d.ncon):
            con = d.contact[i]
            for a, b in ((con.geom1, con.geom2), (con.geom2, con.geom1)):
                if a in pads:
                    body = m.geom_bodyid[b]
                    name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, body) or ""
                    if name.endswith(C.PART_BODY) and name != C.PART_BODY:
                        touching.setdefault(name[: -len(C.PART_BODY)], set()).add(pads[a])
        return {n for n, sides in touching.items() if len(sides) == 2}

    def _asleep(self, robot: str) -> bool:
        """Whether ``robot``'s tree sleeps (only with ``PhysicsOptions.robot_sleep``)."""
        return bool(self._sleepers) and int(self.data.tree_asleep[self._robot_tree[robot]]) >= 0

    def _parts_near_pads(self, pads: Mapping[int, int]) -> set[str]:
        """Parts within 0.1 mm of both pads (signed geom distance; for a sleeping robot)."""
        m, d = self.model, self.data
        out = set()
        for name in self.scene.part_names:
            body = self.scene.part_body(name)
            geoms = [g for g in range(m.body_geomadr[body], m.body_geomadr[body] + m.body_geomnum[body])
                     if m.geom_contype[g] or m.geom_conaffinity[g]]
            sides = {side for pad, side in pads.items()
                     for g in geoms if mujoco.mj_geomDistance(m, d, pad, g, 0.01, None) < 1e-4}
            if len(sides) == 2:
                out.add(name)
        return out

