"""One assembly trial on the physics, stepped one control period at a time (:class:`Trial`).

A trial builds the team scene for a blueprint with ``n_assembly + n_delivery`` youBots
(``youbot0 ...``; the first ``n_assembly`` are the assembly robots), a
:class:`~youbotsim.physics.world.World` from the seed and a
:class:`~youbotsim.executor.team.TeamExecutor`. Each :meth:`Trial.step` fires the failures and
supply changes that are due, advances the executor by one control period and checks for the
end. A trial ends when every part is placed (then a settle period, then the structure is judged
from ground truth) or as a recorded failure:

- a physics blow-up (:class:`~youbotsim.errors.PhysicsError`), with its reason;
- ``max_time`` simulated seconds;
- the watchdog: no part placed for ``stall_timeout`` seconds plus the time the robots may
  spend driving across the site between two placements
  (:func:`~youbotsim.trial.deploy.drive_allowance`) while no restock is pending (stuck robots,
  a deadlocked handoff, parts lost with no supply left);
- no assembly or no delivery robot left alive;
- fewer parts of a type left outside dead robots' grippers than are left to place.

Randomness only through the world's generators from the seed: one seed, one bit-identical
record (apart from its ``wall`` key).
"""

from __future__ import annotations

import enum
import logging
import math
import time
from typing import Any, Callable, Protocol

from youbotsim import assets
from youbotsim.blueprint import Blueprint, load_blueprint, validate_blueprint
from youbotsim.errors import ConfigError, PhysicsError
from youbotsim.team import agents as A
from youbotsim.trial.config import TrialConfig, resolve_parameters, role_params
from youbotsim.trial.deploy import checked, deploy, drive_allowance, scene_config
from youbotsim.trial.record import TrialRecord
from youbotsim.trial.record_builder import TrialParameters, build_record, doing, judge_parts
from youbotsim.trial.schedule import FailureSchedule, SupplySchedule, check_schedule, check_supply
from youbotsim.trial.statelog import StateLog, StateLogger

log = logging.getLogger(__name__)

#: the watchdog looks at the parts in dead robots' grippers this often [s] (simulated)
LOST_CHECK_PERIOD = 1.0
#: ... and ends the trial once too few parts were left outside them this long [s]: a live
#: receiver may still be closing on a part the dead giver holds, and a tug may pull it free
LOST_FOR = 30.0
#: slack of the clock comparisons [s]
_EPS = 1e-9

#: a plan-view box ((x_min, y_min), (x_max, y_max)) [m]
Extent = tuple[tuple[float, float], tuple[float, float]]


class FrameSink(Protocol):
    """What records a trial's frames (e.g. :class:`youbotsim.viz.video.VideoRecorder`)."""

    frames: int

    def __call__(self, world: Any) -> None:
        """Called after every control period with the world."""

    def close(self) -> None:
        """Called once when the trial ends."""


#: builds a trial's frame sink from (the compiled model, the plan-view box the team uses,
#: the resolved trial config)
SinkFactory = Callable[[Any, Extent, TrialConfig], FrameSink]


class Phase(enum.Enum):
    """Where a trial is."""

    RUNNING = "running"
    SETTLING = "settling"  #: every part placed; the structure settles before it is judged
    DONE = "done"


def blueprint_of(spec: str | Blueprint) -> tuple[Blueprint, str]:
    """The blueprint and the file it came from, for a path, a shipped name or a blueprint.

    Raises:
        ConfigError, BlueprintError: no such blueprint, or an invalid one.
    """
    if isinstance(spec, Blueprint):
        # one built or changed in Python (e.g. dataclasses.replace) got no file's checks:
        # what a file's blueprint must pass, this one must too
        validate_blueprint(spec)
        return spec, spec.source
    path = assets.find_blueprint(spec)
    return load_blueprint(path), str(path)


def deploy_arguments(config: TrialConfig) -> tuple[Blueprint, str, int, Any]:
    """The arguments of the checks a :class:`Trial` of ``config`` makes before its site plan
    (:func:`~youbotsim.trial.deploy.checked`): the blueprint, its file, the robots, the
    assembly robots' skill parameters.

    Raises:
        ConfigError, BlueprintError: as :class:`Trial` would.
    """
    blueprint, source = blueprint_of(config.blueprint)
    skills, _world, _agent, config = resolve_parameters(config)
    return blueprint, source, config.n_robots, role_params(config, skills).get("assembly", skills)


def precheck(config: TrialConfig) -> None:
    """Make those checks now, so that trials of the same blueprint, robots and assembly
    parameters made later in this process, or in processes forked from it, do not make them
    again.

    Raises:
        ConfigError, BlueprintError: as :class:`Trial` would.
    """
    checked(*deploy_arguments(config))


class NotEndedError(ConfigError, AttributeError):
    """:attr:`Trial.record` asked for before the trial ended: a :class:`ConfigError` (one line on
    the command line), and an ``AttributeError`` so that ``hasattr(trial, "record")`` is False
    until then instead of raising."""


class Trial:
    """One trial, built and ready to step.

    Args:
        config: the trial.
        video: builds the sink that gets every control period's world (a video recorder);
            ``None``: no frames.
        on_step: called with the :class:`~youbotsim.executor.team.TeamExecutor` after every
            control period until the structure is complete or the trial fails (not during the
            settle period).
        log_states: keep a state log (:mod:`youbotsim.trial.statelog`: qpos and what each
            robot does at 20 Hz of simulated time) in :attr:`state_log` once the trial ends;
            it only reads, so the record is the same with and without it.
        on_end: called with the trial once it has ended (its record and log are ready).

    Raises:
        ConfigError, BlueprintError: bad configuration (before anything runs).
    """

    def __init__(self, config: TrialConfig, *, video: SinkFactory | None = None,
                 on_step: Callable[[Any], None] | None = None, log_states: bool = False,
                 on_end: Callable[["Trial"], None] | None = None) -> None:
        from youbotsim.executor.team import TeamExecutor
        from youbotsim.physics.scene import build_team_scene
        from youbotsim.physics.world import World

        self._wall0 = time.perf_counter()
        self._cpu0 = time.process_time()
        self.blueprint, self.blueprint_file = blueprint_of(config.blueprint)
        skills, world_cfg, agent_cfg, config = resolve_parameters(config)
        names = config.robot_names()
        check_schedule(self.blueprint, names, config.supply, config.failures)
        check_supply(self.blueprint, self.blueprint_file, config.supply, config.max_time, config.n_delivery)
        self.parameters = TrialParameters(config, skills, world_cfg, agent_cfg)
        #: the trial config with its ``trial.X`` overrides applied
        self.config = config
        roles = role_params(config, skills)
        assembly, delivery = names[: config.n_assembly], names[config.n_assembly:]
        # refuses a part no assembly robot can place (exit 2), then plans the site
        site = deploy(self.blueprint, self.blueprint_file, assembly, delivery, roles.get("assembly", skills))
        speed = min(roles.get(role, skills).base_speed for role in ("assembly", "delivery"))
        #: drive time across the site the watchdog allows beyond ``stall_timeout`` [s]
        self.drive_allowance = drive_allowance(site, speed)
        #: the watchdog ends the trial after this long without a placement [s]
        self.stall_window = config.stall_timeout + self.drive_allowance
        scene = build_team_scene(self.blueprint, scene_config(site, names, skills.grip_force))
        self.scene = scene
        self.world = World(scene, world_cfg, seed=config.seed)
        team = A.Team(assembly, delivery, tuple(scene.cache.center))
        self.executor = TeamExecutor(self.world, self.blueprint, team, agent_cfg, skills,
                                     role_params=roles, site=site)
        self._sink = video(scene.model, site.extent(), config) if video else None
        self._on_step = on_step
        self._on_end = on_end
        self._logger = StateLogger(scene, site, self.executor, {
            "blueprint": self.blueprint.name, "blueprint_file": self.blueprint_file, "seed": config.seed,
        }) if log_states else None
        #: the state log, once the trial has ended with ``log_states``
        self.state_log: StateLog | None = None
        self._supply = SupplySchedule(config.supply, self.blueprint)
        self._type_counts = self.blueprint.type_counts()  # (the watchdog's, once)
        self._t_lost_check = -math.inf  # when the parts in dead grippers were last looked at
        self._lost_since: float | None = None  # too few parts outside them since
        self._failures = FailureSchedule(config.failures)
        self._phase = Phase.RUNNING
        self._started = False
        self._failure: str | None = None
        self._last_progress = 0.0
        self._n_placed = 0
        self._t_complete: float | None = None
        self._t_end = 0.0
        self._record: TrialRecord | None = None

    # ------------------------------------------------------------------ state
    @property
    def phase(self) -> Phase:
        return self._phase

    @property
    def done(self) -> bool:
        """The trial has ended (:attr:`record` is ready)."""
        return self._phase is Phase.DONE

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return self.world.t

    @property
    def record(self) -> TrialRecord:
        """The record of the ended trial.

        Raises:
            ConfigError: the trial has not ended yet.
        """
        if self._record is None:
            raise NotEndedError("Trial", "record", "the trial has not ended: step() until done, or run()")
        return self._record

    # ------------------------------------------------------------------ stepping
    def run(self) -> TrialRecord:
        """Step until the trial ends; returns its record."""
        while not self.done:
            self.step()
        return self.record

    def step(self) -> None:
        """Advance the trial by one control period (nothing once it is done)."""
        if self.done:
            return
        try:
            if self._phase is Phase.RUNNING:
                self._step_running()
            else:
                self._step_settling()
        except PhysicsError as exc:
            self._failure = f"physics: {exc.reason} at t={self.world.t:.3f} s"
            self._finish()
        except BaseException:
            self.close()
            raise

    def _step_running(self) -> None:
        ex = self.executor
        if not self._started:
            ex.start()
            self._started = True
        now = self.world.t
        self._failures.fire(now, ex)
        self._supply.fire(now, ex)
        ex.step()
        if self._sink is not None:
            self._sink(self.world)
        if self._logger is not None:
            self._logger.append(self.world)
        if self._on_step is not None:
            self._on_step(ex)
        now = self.world.t
        if len(ex.placements) != self._n_placed:
            self._n_placed = len(ex.placements)
            self._last_progress = now
        if ex.complete():
            self._t_complete = max(p.t for p in ex.placements.values())
            self._t_end = self.world.t + self.config.settle_time
            self._phase = Phase.SETTLING
            if not self.world.t < self._t_end - _EPS:
                self._finish()
            return
        self._failure = self._stop_reason(now)
        if self._failure is not None:
            self._finish()

    def _step_settling(self) -> None:
        self.executor.step()
        if self._sink is not None:
            self._sink(self.world)
        if self._logger is not None:
            self._logger.append(self.world)
        if not self.world.t < self._t_end - _EPS:
            self._finish()

    def _stop_reason(self, now: float) -> str | None:
        """Why the trial stops at ``now`` [s] without the structure, or ``None``."""
        ex, cfg = self.executor, self.config
        if ex.dead:  # (checked every control period: nothing to look at while no robot failed)
            if all(a in ex.dead for a in ex.team.assembly):
                return "every assembly robot failed"
            if all(d in ex.dead for d in ex.team.delivery):
                return "every delivery robot failed"
        locked = self._locked_in_cache() if self._supply.out_since else None
        if locked is not None:
            return locked
        lost = self._lost_with_the_dead(now) if ex.dead else None
        if lost is not None:
            return lost
        if now - self._last_progress > self.stall_window and not self._supply.restock_pending():
            return (f"stalled: no part placed for {self.stall_window:.0f} s ({cfg.stall_timeout:g} s + "
                    f"{self.drive_allowance:.0f} s to drive across the site; {self._progress()})")
        if now >= cfg.max_time:
            return f"time limit of {cfg.max_time:g} s reached ({self._progress()})"
        return None

    def _locked_in_cache(self) -> str | None:
        """Why the structure cannot be completed any more, if a supply change ran a type out
        for good (no return to come) while the cache still holds more parts of it than its
        spares: at least one part the structure needs is locked in (ground truth, the
        watchdog's; it stops the trial now instead of after the stall timeout)."""
        ex = self.executor
        for t, since in sorted(self._supply.out_since.items()):
            if ex.cache.available.get(t, 0) > 0 or any(ev.part_type == t and ev.restocks for ev in self._supply.pending):
                continue
            spares = len(ex.slots.slots.get(t, ())) - self._type_counts.get(t, 0)
            # (a slot held for a robot may be on its way out: its pick is under way)
            held_for = sum(1 for slot in ex.slots.reserved.values() if slot.type_name == t and ex.slots.full[slot.part_name])
            inside = ex.slots.remaining(t) - held_for
            if inside > spares:
                return (f"{t} out of stock for good since {since:g} s (no return to come), with {inside} of its "
                        f"parts left in the cache and {max(0, spares)} spare: the structure cannot be completed "
                        f"({self._progress()})")
        return None

    def _lost_with_the_dead(self, now: float) -> str | None:
        """Why the structure cannot be completed any more, if the parts that dead robots'
        fingers hold (and no live robot's) have left fewer parts of a type than are left to
        place for :data:`LOST_FOR` (ground truth, the watchdog's, looked at every
        :data:`LOST_CHECK_PERIOD`; it stops the trial then instead of after the stall timeout:
        a delivery robot that died with a beam of a blueprint without spares left the others
        idle for 400 s)."""
        if now < self._t_lost_check + LOST_CHECK_PERIOD:
            return None
        self._t_lost_check = now
        why = self._short_of_parts()
        if why is None:
            self._lost_since = None
            return None
        if self._lost_since is None:
            self._lost_since = now
        return why if now - self._lost_since >= LOST_FOR else None

    def _short_of_parts(self) -> str | None:
        """The type, if any, of which fewer parts are outside dead robots' grippers (and not
        placed) than are left to place, said with the parts they hold."""
        ex, world = self.executor, self.world
        live: set[str] = set()
        for r in ex.team.names:
            if r not in ex.dead:
                live |= world.parts_touching_fingers(r)
        lost: dict[str, list[str]] = {}
        for r in sorted(ex.dead):
            for body in sorted(world.parts_touching_fingers(r) - live):
                lost.setdefault(self.scene.cache.slot_of(body).type_name, []).append(f"{body} held by {r}")
        for t, held in sorted(lost.items()):
            placed = sum(1 for pid in ex.placements if self.blueprint.part(pid).type == t)
            left = self._type_counts.get(t, 0) - placed
            free = len(ex.slots.slots.get(t, ())) - placed - len(held)
            if left > free:
                return (f"{t}: {left} part(s) left to place, {free} not placed and not in a dead robot's "
                        f"gripper ({', '.join(held)}) for {LOST_FOR:g} s: the structure cannot be completed "
                        f"({self._progress()})")
        return None

    def _progress(self) -> str:
        return f"{self._n_placed} of {len(self.blueprint)} placed; {doing(self.executor)}"

    # ------------------------------------------------------------------ the end
    def close(self) -> None:
        """Close the frame sink (the trial's video); called when the trial ends."""
        if self._sink is not None:
            sink, self._sink = self._sink, None
            sink.close()

    def _finish(self) -> None:
        self._phase = Phase.DONE
        frames = self._sink.frames if self._sink is not None else 0
        self.close()
        ex, world, failure = self.executor, self.world, self._failure
        runtime = self._t_complete if self._t_complete is not None else world.t
        ex.close_open(world.t)
        parts, standing = judge_parts(ex, self.blueprint, self.config,
                                      physics_ok=not (failure or "").startswith("physics"))
        if failure is None and not standing:
            off = [p for p in parts if not p["standing"]]
            bad = [p["id"] for p in off]
            dp = [p["position_error_m"] for p in off if p.get("position_error_m") is not None]
            da = [p["angle_error_rad"] for p in off if p.get("angle_error_rad") is not None]
            how = (f" (largest {max(dp) * 1e3:.1f} mm and {math.degrees(max(da)):.1f} deg from their blueprint poses; "
                   f"trial.position_tolerance {self.config.position_tolerance * 1e3:g} mm, trial.angle_tolerance "
                   f"{math.degrees(self.config.angle_tolerance):.3g} deg)" if dp and da else "")
            failure = f"structure not standing: {', '.join(bad)} out of tolerance{how}"
        success = failure is None and self._t_complete is not None and standing
        wall = time.perf_counter() - self._wall0
        cpu = time.process_time() - self._cpu0
        wall_keys = {"wall_time_s": wall, "cpu_time_s": cpu,
                     "real_time_factor": (world.t / cpu) if cpu > 0 else None, "video_frames": frames}
        record = build_record(self.parameters, self.blueprint, self.blueprint_file, ex, blueprint_sha256=self.blueprint.digest(),
                              runtime=runtime,
                              success=success, failure=failure, parts=parts, standing=standing,
                              supply_log=self._supply.log, failed_at=self._failures.failed_at, wall=wall_keys)
        self._failure = failure
        self._record = TrialRecord.from_dict(record)
        log.info("trial %s seed %d: %s in %.1f s simulated (%.1f s wall)", self.blueprint.name, self.config.seed,
                 "success" if success else f"failure ({failure})", runtime, wall)
        if self._logger is not None:
            self.state_log = self._logger.finish(world, "success" if success else f"failure: {failure}")
        if self._on_end is not None:
            self._on_end(self)

    def __enter__(self) -> "Trial":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
