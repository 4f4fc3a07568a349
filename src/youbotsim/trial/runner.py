"""One assembly trial on the physics: config, supply schedule, failures, watchdog, record, video.

:func:`run_trial` builds the team scene for a blueprint with ``n_assembly + n_delivery``
youBots (robots ``youbot0 ...``; the first ``n_assembly`` are the assembly robots), a
:class:`~youbotsim.physics.world.World` from the seed and a :class:`~youbotsim.executor.team.TeamExecutor`, and
steps it until every part is placed (then a settle period, then the structure is judged from
ground truth) or the trial ends as a recorded failure:

- a physics blow-up (:class:`~youbotsim.errors.PhysicsError`) ends the trial with its reason;
- ``max_time`` simulated seconds;
- the watchdog: no part placed for ``stall_timeout`` seconds while no restock is pending
  (stuck robots, a deadlocked handoff, parts lost with no supply left);
- no assembly or no delivery robot left alive.

Supply schedule (``--supply``, repeatable): ``TYPE:EVENT[,EVENT...]`` with events

- ``out@T``: the cache runs out of ``TYPE`` at ``T`` s;
- ``out_after_first_placed``: it runs out right after the first part of ``TYPE`` is placed;
- ``return@T``: parts of ``TYPE`` are available again at ``T`` s (all still in the cache);
- ``return+S``: ... ``S`` s after it ran out;
- ``N@T``: the cache may give out ``N`` parts of ``TYPE`` from ``T`` s on.

Example (Table III's outage): ``red_cube:out_after_first_placed,return+180``.

Failures (``--fail ROBOT@SECONDS``, repeatable): the robot (``youbot2`` or its index ``2``)
stops dead at that time: its body freezes where it is, its radio goes silent and its agent
stops; the others detect it from missing heartbeats.

Randomness only through the world's generators from the seed: one seed, one bit-identical
record (apart from its ``wall`` key).
"""

from __future__ import annotations

import dataclasses
import logging
import math
import re
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from youbotsim import assets
from youbotsim.team import agents as A
from youbotsim.blueprint import Blueprint, load_blueprint
from youbotsim.errors import ConfigError, PhysicsError
from youbotsim.trial.record import SCHEMA, write_record

log = logging.getLogger(__name__)


# ============================================================================ supply schedule
@dataclass(frozen=True)
class SupplyRule:
    """One change of the cache's supply of ``part_type``.

    Attributes:
        part_type: the part type.
        trigger: ``"time"`` (at ``value`` s), ``"first_placed"`` (after the first part of the
            type is placed) or ``"after_out"`` (``value`` s after the type ran out).
        value: the time or delay [s] (unused for ``first_placed``).
        count: parts the cache may give out from then on; ``None``: all still in the cache.
    """

    part_type: str
    trigger: str
    value: float
    count: int | None

    def describe(self) -> str:
        what = "out" if self.count == 0 else ("return" if self.count is None else str(self.count))
        if self.trigger == "time":
            return f"{self.part_type}:{what}@{self.value:g}"
        if self.trigger == "first_placed":
            return f"{self.part_type}:{what}_after_first_placed"
        return f"{self.part_type}:{what}+{self.value:g}"


_TIME = r"(\d+(?:\.\d*)?|\.\d+)"


def parse_supply(text: str, blueprint: Blueprint | None = None) -> list[SupplyRule]:
    """Parse one ``--supply`` value (see the module doc).

    Raises:
        ConfigError: bad syntax or an unknown part type.
    """
    src = "--supply"
    head, sep, tail = text.partition(":")
    ptype = head.strip()
    if not sep or not ptype or not tail.strip():
        raise ConfigError(src, text, "expected TYPE:EVENT[,EVENT...], e.g. red_cube:out_after_first_placed,return+180")
    if blueprint is not None and ptype not in blueprint.part_types:
        raise ConfigError(src, ptype, f"is not a part type of the blueprint ({', '.join(blueprint.part_types)})")
    rules = []
    for ev in tail.split(","):
        ev = ev.strip()
        if ev == "out_after_first_placed":
            rules.append(SupplyRule(ptype, "first_placed", 0.0, 0))
            continue
        m = re.fullmatch(rf"(out|return|\d+)@{_TIME}", ev)
        if m:
            what = m.group(1)
            count = 0 if what == "out" else (None if what == "return" else int(what))
            rules.append(SupplyRule(ptype, "time", float(m.group(2)), count))
            continue
        m = re.fullmatch(rf"(return|\d+)\+{_TIME}", ev)
        if m:
            what = m.group(1)
            rules.append(SupplyRule(ptype, "after_out", float(m.group(2)), None if what == "return" else int(what)))
            continue
        raise ConfigError(src, ev, "unknown event; use out@T, out_after_first_placed, return@T, return+S or N@T")
    return rules


def parse_failure(text: str, robot_names: Sequence[str] | None = None) -> tuple[str, float]:
    """Parse ``ROBOT@SECONDS`` (``ROBOT``: a name like ``youbot2`` or an index).

    Raises:
        ConfigError: bad syntax or an unknown robot.
    """
    name, sep, when = text.partition("@")
    name = name.strip()
    try:
        t = float(when)
    except ValueError:
        t = math.nan
    if not sep or not name or not (math.isfinite(t) and t >= 0.0):
        raise ConfigError("--fail", text, "expected ROBOT@SECONDS with SECONDS >= 0, e.g. youbot3@120")
    if name.isdigit():
        name = f"youbot{int(name)}"
    if robot_names is not None and name not in robot_names:
        raise ConfigError("--fail", name, f"is not a robot of the team ({', '.join(robot_names)})")
    return name, t


# ============================================================================ config
@dataclass(frozen=True)
class TrialConfig:
    """Everything that defines one trial.

    Attributes:
        blueprint: path of the blueprint file.
        n_assembly: assembly robots (>= 1).
        n_delivery: delivery robots (>= 1).
        seed: the trial's seed.
        supply: supply rules (:func:`parse_supply`).
        failures: (robot, time [s]) of robots that stop dead.
        overrides: ``--set`` pairs: skill parameters (for every robot, or for one role
            with ``assembly.X`` / ``delivery.X``), ``localization.X``, ``network.X``,
            ``agent.X`` (:class:`~youbotsim.team.agents.AgentConfig`) and ``trial.X`` (the
            numeric fields of this class below).
        max_time: simulated time limit [s].
        stall_timeout: the watchdog ends the trial when no part was placed for this long and
            no restock is pending [s].
        settle_time: simulated time after the last placement before the structure is judged [s].
        position_tolerance: a part stands if its centre is within this of its blueprint
            position at the end [m] ...
        angle_tolerance: ... and its orientation within this of the blueprint's [rad]
            (beams and cubes count as unchanged when turned by pi about z). The defaults
            (2 cm, 10 deg) judge whether the structure still *stands* (a log-cabin beam rests on
            7 cm supports, a cube on a 4 cm face), not placement precision: the record keeps
            every part's error, and ``error_at_place_m`` the error right after its placement.
        video_fps: simulated frame rate of the video [frames per simulated second].
        video_speed: playback speed of the video relative to simulated time.
        video_size: width, height of the video [px].
    """

    blueprint: str
    n_assembly: int = 1
    n_delivery: int = 1
    seed: int = 0
    supply: tuple[SupplyRule, ...] = ()
    failures: tuple[tuple[str, float], ...] = ()
    overrides: tuple[tuple[str, str], ...] = ()
    max_time: float = 1800.0
    stall_timeout: float = 300.0
    settle_time: float = 3.0
    position_tolerance: float = 0.02
    angle_tolerance: float = 0.1745
    video_fps: float = 5.0
    video_speed: float = 6.0
    video_size: tuple[int, int] = (768, 432)

    def __post_init__(self) -> None:
        src = "TrialConfig"
        for k in ("n_assembly", "n_delivery"):
            v = getattr(self, k)
            if not isinstance(v, int) or isinstance(v, bool) or v < 1:
                raise ConfigError(src, k, f"must be an integer >= 1, got {v!r}")
        if not isinstance(self.seed, int) or isinstance(self.seed, bool) or self.seed < 0:
            raise ConfigError(src, "seed", f"must be an integer >= 0, got {self.seed!r}")
        for k in ("max_time", "stall_timeout", "settle_time", "position_tolerance", "angle_tolerance",
                  "video_fps", "video_speed"):
            v = getattr(self, k)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigError(src, k, f"must be a positive number, got {v!r}")

    @property
    def n_robots(self) -> int:
        return self.n_assembly + self.n_delivery

    def robot_names(self) -> tuple[str, ...]:
        return tuple(f"youbot{i}" for i in range(self.n_robots))


#: ``trial.X`` fields that ``--set`` may change
TRIAL_SET_KEYS = ("max_time", "stall_timeout", "settle_time", "position_tolerance", "angle_tolerance",
                  "video_fps", "video_speed")


def resolve_parameters(config: TrialConfig) -> tuple[Any, Any, A.AgentConfig, TrialConfig]:
    """Split and validate the ``--set`` overrides: ``(skill params, world config, agent
    config, trial config)``.

    Raises:
        ConfigError: an unknown name or a bad value (the message names the key).
    """
    from youbotsim.skills.params import apply_overrides

    rest: dict[str, str] = {}
    agent: dict[str, str] = {}
    trial: dict[str, str] = {}
    for k, v in config.overrides:
        if k.startswith("agent."):
            agent[k[len("agent."):]] = v
        elif k.startswith("trial."):
            trial[k[len("trial."):]] = v
        elif not k.startswith(ROLE_PREFIXES):
            rest[k] = v
    skills, world = apply_overrides(rest)
    role_params(config, skills)  # validates the role overrides (one line, exit 2)
    agent_cfg = _replace_numbers(A.AgentConfig(), agent, "agent.", tuple(f.name for f in dataclasses.fields(A.AgentConfig)))
    config = _replace_numbers(config, trial, "trial.", TRIAL_SET_KEYS)
    return skills, world, agent_cfg, config


#: ``--set`` prefixes for one role's skill parameters (``assembly.arm_speed_scale=0.3``)
ROLE_PREFIXES = ("assembly.", "delivery.")


def role_params(config: TrialConfig, skills: Any) -> dict[str, Any]:
    """Role -> skill parameters: ``skills`` (the trial-wide ones) with that role's
    ``assembly.X`` / ``delivery.X`` overrides applied. Only roles with overrides appear.

    Raises:
        ConfigError: an unknown skill parameter or a bad value (the message names the key).
    """
    from youbotsim.skills.params import apply_overrides

    out: dict[str, Any] = {}
    for prefix in ROLE_PREFIXES:
        own = {k[len(prefix):]: v for k, v in config.overrides if k.startswith(prefix)}
        if not own:
            continue
        bad = [k for k in own if "." in k]
        if bad:
            raise ConfigError("--set", prefix + bad[0], "a role prefix takes skill parameters only "
                              "(localization.X, network.X, agent.X and trial.X are trial-wide)")
        try:
            out[prefix[:-1]], _ = apply_overrides(own, skills)
        except ConfigError as exc:
            raise ConfigError("--set", prefix + (exc.key or ""), exc.message) from None
    return out


def _replace_numbers(obj: Any, changes: dict[str, str], prefix: str, allowed: Sequence[str]) -> Any:
    values: dict[str, Any] = {}
    for k, text in changes.items():
        if k not in allowed:
            raise ConfigError("--set", prefix + k, f"unknown parameter; known: {', '.join(prefix + a for a in allowed)}")
        cur = getattr(obj, k)
        try:
            if isinstance(cur, bool):
                low = text.lower()
                if low not in ("1", "0", "true", "false", "yes", "no", "on", "off"):
                    raise ValueError(text)
                values[k] = low in ("1", "true", "yes", "on")
            elif isinstance(cur, (int, float)):
                values[k] = type(cur)(float(text)) if isinstance(cur, float) else int(text)
            else:
                values[k] = text
        except ValueError:
            raise ConfigError("--set", prefix + k, f"bad value {text!r}") from None
    if not values:
        return obj
    try:
        return dataclasses.replace(obj, **values)
    except ConfigError as exc:
        raise ConfigError("--set", prefix + (exc.key or ""), exc.message) from None


# ============================================================================ video
#: 3 x 5 bitmap glyphs for the on-screen clock
_GLYPHS = {
    "0": "111101101101111", "1": "010110010010111", "2": "111001111100111", "3": "111001111001111",
    "4": "101101111001001", "5": "111100111001111", "6": "111100111101111", "7": "111001001001001",
    "8": "111101111101111", "9": "111101111001111", ".": "000000000000010", " ": "000000000000000",
    "t": "010111010010011", "s": "000011110001110", "=": "000111000111000", "/": "001001010100100",
    ":": "000010000010000",
}


def draw_text(image: np.ndarray, text: str, x: int = 12, y: int = 12, scale: int = 4) -> None:
    """Draw ``text`` (digits, ``. t s = / :``) in white on a dark box into ``image`` in place."""
    w = len(text) * 4 * scale
    h = 5 * scale
    y0, x0 = max(0, y - scale), max(0, x - scale)
    image[y0: y + h + scale, x0: x + w + scale] //= 3
    for i, ch in enumerate(text):
        g = _GLYPHS.get(ch, _GLYPHS[" "])
        for r in range(5):
            for c in range(3):
                if g[r * 3 + c] == "1":
                    xx = x + (i * 4 + c) * scale
                    yy = y + r * scale
                    image[yy: yy + scale, xx: xx + scale] = 255


class VideoRecorder:
    """Frames of the whole scene at a fixed simulated frame rate, sim time on screen, written
    with imageio-ffmpeg (shadows and reflections off, no anti-aliasing: the CPU renderer's
    cheap settings, see :mod:`youbotsim.viz.render`).

    The camera is a free camera looking north and down at the box ``extent`` ((x_min, y_min),
    (x_max, y_max)) [m]: the scene's ``overview`` camera frames the start poses, the cache and
    the build area, but not the handoff cells and waiting poses of the team layout.
    """

    def __init__(
        self,
        model: Any,
        path: Path,
        fps_sim: float,
        speed: float,
        size: tuple[int, int],
        extent: tuple[tuple[float, float], tuple[float, float]],
    ) -> None:
        import youbotsim.viz.render as render  # sets MUJOCO_GL=egl if unset
        import imageio.v2 as imageio
        import mujoco

        w, h = size
        model.vis.quality.offsamples = 0
        self.renderer = mujoco.Renderer(model, height=h, width=w)
        self.option = mujoco.MjvOption()
        for g in range(len(self.option.geomgroup)):
            self.option.geomgroup[g] = 1 if g in render.VISIBLE_GEOM_GROUPS else 0
        self.option.sitegroup[:] = 0
        (x0, y0), (x1, y1) = extent
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        cam.azimuth, cam.elevation = 90.0, -58.0
        half_w, half_d = 0.5 * (x1 - x0), 0.5 * (y1 - y0)
        fovy = math.radians(float(model.vis.global_.fovy))
        tan_v = math.tan(0.5 * fovy)
        need = max(half_w / (tan_v * w / h), half_d * math.sin(math.radians(58.0)) / tan_v + half_d * 0.3)
        cam.distance = 0.95 * need + 0.2
        cam.lookat[:] = (0.5 * (x0 + x1), 0.5 * (y0 + y1) - 0.1 * half_d, 0.0)
        self.camera = cam
        self.dt = 1.0 / fps_sim
        self.next_t = 0.0
        self.frames = 0
        path.parent.mkdir(parents=True, exist_ok=True)
        self.writer = imageio.get_writer(
            str(path), fps=fps_sim * speed, codec="libx264", quality=6, macro_block_size=16,
            ffmpeg_log_level="error",
        )

    def maybe_frame(self, data: Any) -> None:
        t = float(data.time)
        if t + 1e-9 < self.next_t:
            return
        import mujoco

        r = self.renderer
        r.update_scene(data, camera=self.camera, scene_option=self.option)
        r.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
        r.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
        img = r.render().copy()
        draw_text(img, f"t={t:6.1f}s")
        self.writer.append_data(img)
        self.frames += 1
        self.next_t += self.dt * max(1, math.floor((t - self.next_t) / self.dt) + 1)

    def close(self) -> None:
        self.writer.close()
        self.renderer.close()


# ============================================================================ the trial
def run_trial(
    config: TrialConfig,
    out_dir: str | Path | None = None,
    *,
    video: bool = False,
    on_step: Callable[[Any], None] | None = None,
) -> dict[str, Any]:
    """Run one trial and return its record (written to ``out_dir/record.json`` if given).

    Args:
        config: the trial.
        out_dir: where to write ``record.json`` (and ``trial.mp4`` with ``video``).
        video: render the ``overview`` camera to ``out_dir/trial.mp4``.
        on_step: called with the :class:`~youbotsim.executor.team.TeamExecutor` after every control
            period (tests, progress).

    Raises:
        ConfigError, BlueprintError: bad configuration (before anything runs).
    """
    from youbotsim.physics.scene import build_team_scene
    from youbotsim.trial.deploy import deploy, scene_config
    from youbotsim.executor.team import TeamExecutor
    from youbotsim.physics.world import World

    wall0 = time.perf_counter()
    cpu0 = time.process_time()
    bp_path = Path(config.blueprint)
    blueprint = load_blueprint(bp_path)
    skills, world_cfg, agent_cfg, config = resolve_parameters(config)
    names = config.robot_names()
    for r in config.supply:
        if r.part_type not in blueprint.part_types:
            raise ConfigError("--supply", r.part_type, f"is not a part type of the blueprint ({', '.join(blueprint.part_types)})")
    for name, _ in config.failures:
        if name not in names:
            raise ConfigError("--fail", name, f"is not a robot of the team ({', '.join(names)})")
    if video and out_dir is None:
        raise ConfigError("run", "video", "needs an output folder")

    roles = role_params(config, skills)
    assembly, delivery = names[: config.n_assembly], names[config.n_assembly:]
    site = deploy(blueprint, str(bp_path), assembly, delivery, roles.get("assembly", skills))
    scene = build_team_scene(blueprint, scene_config(site, names, skills.grip_force))
    world = World(scene, world_cfg, seed=config.seed)
    team = A.Team(assembly, delivery, tuple(scene.cache.center))
    ex = TeamExecutor(world, blueprint, team, agent_cfg, skills, role_params=roles, site=site)

    recorder = VideoRecorder(scene.model, Path(out_dir) / "trial.mp4", config.video_fps, config.video_speed,
                             config.video_size, _extent(scene, ex)) if video else None
    pending = list(config.supply)
    fired: list[dict[str, Any]] = []
    out_since: dict[str, float] = {}
    failures = sorted(config.failures, key=lambda f: (f[1], f[0]))
    failed_at: dict[str, float] = {}
    failure: str | None = None
    last_progress = 0.0
    n_placed = 0
    t_complete: float | None = None

    def apply_rule(rule: SupplyRule, now: float) -> None:
        count = ex.cache.remaining(rule.part_type) if rule.count is None else rule.count
        ex.set_available(rule.part_type, count)
        if count == 0:
            out_since[rule.part_type] = now
        fired.append({"t": now, "rule": rule.describe(), "available": ex.cache.available[rule.part_type]})

    try:
        ex.start()
        while True:
            now = world.t
            # scheduled failures and supply changes
            while failures and failures[0][1] <= now + 1e-9:
                name, _ = failures.pop(0)
                ex.kill(name)
                failed_at[name] = now
            for rule in list(pending):
                due = False
                if rule.trigger == "time":
                    due = now + 1e-9 >= rule.value
                elif rule.trigger == "first_placed":
                    due = any(blueprint.part(p).type == rule.part_type for p in ex.placements)
                elif rule.trigger == "after_out":
                    due = rule.part_type in out_since and now + 1e-9 >= out_since[rule.part_type] + rule.value
                if due:
                    pending.remove(rule)
                    apply_rule(rule, now)
            ex.step()
            if recorder is not None:
                recorder.maybe_frame(world.data)
            if on_step is not None:
                on_step(ex)
            now = world.t
            if len(ex.placements) != n_placed:
                n_placed = len(ex.placements)
                last_progress = now
            if ex.complete():
                t_complete = max(p.t for p in ex.placements.values())
                break
            if not [a for a in team.assembly if a not in ex.dead]:
                failure = "every assembly robot failed"
                break
            if not [d for d in team.delivery if d not in ex.dead]:
                failure = "every delivery robot failed"
                break
            restock_pending = any(
                r.count != 0 and (r.trigger == "time" or (r.trigger == "after_out" and r.part_type in out_since))
                for r in pending
            )
            if not restock_pending and now - last_progress > config.stall_timeout:
                failure = (f"stalled: no part placed for {config.stall_timeout:g} s "
                           f"({n_placed} of {len(blueprint)} placed; {_doing(ex)})")
                break
            if now >= config.max_time:
                failure = f"time limit of {config.max_time:g} s reached ({n_placed} of {len(blueprint)} placed; {_doing(ex)})"
                break
        if t_complete is not None:
            t_end = world.t + config.settle_time
            while world.t < t_end - 1e-9:
                ex.step()
                if recorder is not None:
                    recorder.maybe_frame(world.data)
    except PhysicsError as exc:
        failure = f"physics: {exc.reason} at t={world.t:.3f} s"
    finally:
        if recorder is not None:
            recorder.close()

    runtime = t_complete if t_complete is not None else world.t
    ex.close_open(world.t)
    parts, standing = _judge_parts(ex, blueprint, config, physics_ok=not (failure or "").startswith("physics"))
    if failure is None and not standing:
        bad = [p["id"] for p in parts if not p["standing"]]
        failure = f"structure not standing: {', '.join(bad)} out of tolerance"
    success = failure is None and t_complete is not None and standing
    wall = time.perf_counter() - wall0
    cpu = time.process_time() - cpu0
    record = _make_record(config, bp_path, blueprint, skills, world_cfg, agent_cfg, ex, runtime, success, failure,
                          parts, standing, fired, failed_at, world, wall, cpu, recorder)
    if out_dir is not None:
        write_record(Path(out_dir) / "record.json", record)
    log.info("trial %s seed %d: %s in %.1f s simulated (%.1f s wall)", blueprint.name, config.seed,
             "success" if success else f"failure ({failure})", runtime, wall)
    return record


def _extent(scene: Any, ex: Any) -> tuple[tuple[float, float], tuple[float, float]]:
    """Plan-view box [m] around everything the team uses (robots' disks included)."""
    return ex.site.extent()


def _doing(ex: Any) -> str:
    """What each robot is doing (for failure messages)."""
    out = []
    for name in ex.team.names:
        if name in ex.dead:
            out.append(f"{name}: dead")
            continue
        run = ex.running.get(name)
        if run is None:
            out.append(f"{name}: idle")
        else:
            phase = getattr(run.skill, "phase", "")
            out.append(f"{name}: {run.record.kind}" + (f"/{phase}" if phase else ""))
    gave_up = getattr(ex, "gave_up", {})
    if gave_up:
        out.append("gave up: " + "; ".join(f"part {p}: {why}" for p, why in sorted(gave_up.items())))
    return ", ".join(out)


def _judge_parts(ex: Any, blueprint: Blueprint, config: TrialConfig, physics_ok: bool) -> tuple[list[dict[str, Any]], bool]:
    """Per part: placement and the final pose error (ground truth); whether all stand."""
    parts = []
    all_ok = True
    for part in blueprint:
        pl = ex.placements.get(part.id)
        entry: dict[str, Any] = {"id": part.id, "type": part.type, "placed_at": None, "placed_by": None,
                                 "body": None, "error_at_place_m": None, "position_error_m": None,
                                 "angle_error_rad": None, "standing": False}
        if pl is not None:
            entry.update(placed_at=pl.t, placed_by=pl.robot, body=pl.body, error_at_place_m=pl.error_at_place[0])
            if physics_ok and pl.body:
                dp, da = ex.world.placement_error(pl.body, part.pose)
                entry.update(position_error_m=dp, angle_error_rad=da,
                             standing=bool(dp <= config.position_tolerance and da <= config.angle_tolerance))
        all_ok = all_ok and entry["standing"]
        parts.append(entry)
    return parts, all_ok


def _make_record(config: TrialConfig, bp_path: Path, blueprint: Blueprint, skills: Any, world_cfg: Any,
                 agent_cfg: A.AgentConfig, ex: Any, runtime: float, success: bool, failure: str | None,
                 parts: list[dict[str, Any]], standing: bool, fired: list[dict[str, Any]],
                 failed_at: dict[str, float], world: Any, wall: float, cpu: float,
                 recorder: VideoRecorder | None) -> dict[str, Any]:
    robots = []
    for name in ex.team.names:
        agent = ex.agents[name]
        end = min(runtime, failed_at.get(name, runtime))
        busy = ex.busy_time(name, end)
        robots.append({
            "name": name,
            "role": agent.role,
            "utilization": busy / runtime if runtime > 0 else 0.0,
            "busy_s": busy,
            "failed_at": failed_at.get(name),
            "deliveries": getattr(agent, "deliveries", None),
            "placed": list(getattr(agent, "placed_by_me", [])),
        })
    activity_log = {
        name: [
            {"t0": r.t0, "t1": r.t1, "kind": r.kind, "detail": r.detail, "ok": r.ok, "reason": r.reason,
             "wait_s": r.wait, "phases": [list(p) for p in r.phases]}
            for r in ex.activity_log[name]
        ]
        for name in ex.team.names
    }
    hlist = [dataclasses.asdict(h) for h in ex.handoffs]
    judged = [h for h in ex.handoffs if h.success is not None]
    st = world.network.stats
    trial_params = {k: getattr(config, k) for k in TRIAL_SET_KEYS}
    return {
        "schema": SCHEMA,
        "blueprint": {"name": blueprint.name, "file": str(bp_path), "parts": len(blueprint)},
        "seed": config.seed,
        "team": {"assembly": config.n_assembly, "delivery": config.n_delivery,
                 "assembly_robots": list(ex.team.assembly), "delivery_robots": list(ex.team.delivery)},
        "parameters": {
            "skills": dataclasses.asdict(skills),
            # per role, where ``assembly.X`` / ``delivery.X`` overrides give it its own
            "role_skills": {r: dataclasses.asdict(p) for r, p in sorted(ex.role_params.items())},
            "localization": dataclasses.asdict(world_cfg.localization),
            "network": dataclasses.asdict(world_cfg.network),
            "control_period": world.control_period,
            "timestep": float(world.model.opt.timestep),
            "agent": dataclasses.asdict(agent_cfg),
            "trial": trial_params,
            "overrides": {k: v for k, v in config.overrides},
            "supply": [r.describe() for r in config.supply],
            "fail": [[n, t] for n, t in config.failures],
        },
        "runtime_s": runtime,
        "success": bool(success),
        "failure": failure,
        "robots": robots,
        "activity_log": activity_log,
        "handoffs": {"attempts": len(judged), "successes": sum(1 for h in judged if h.success), "list": hlist},
        "parts": parts,
        "placement_attempts": ex.placement_attempts,
        "structure_standing": bool(standing),
        "supply_log": fired,
        "failures": [{"robot": n, "t": t} for n, t in sorted(failed_at.items(), key=lambda kv: (kv[1], kv[0]))],
        "collisions": [list(c) for c in world.robot_collisions],
        "messages": {"sent": st.sent, "delivered": st.delivered, "lost": st.lost, "dropped_down": st.dropped_down},
        "wall": {"wall_time_s": wall, "cpu_time_s": cpu,
                 "real_time_factor": (world.t / cpu) if cpu > 0 else None,
                 "video_frames": recorder.frames if recorder is not None else 0},
    }


def demo(out_dir: str | Path = "out/demo", seed: int = 0, video: bool = True) -> dict[str, Any]:
    """``make demo``: the square with 1 assembly + 1 delivery robot, headless, with video.

    Writes ``out_dir/record.json`` and ``out_dir/trial.mp4``; returns the record.
    """
    bp = assets.blueprint_path("square")
    return run_trial(TrialConfig(str(bp), 1, 1, seed), out_dir, video=video)
