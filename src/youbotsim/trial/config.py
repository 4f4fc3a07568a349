"""What defines one trial (:class:`TrialConfig`) and how its parameter overrides resolve.

Overrides are ``(name, value)`` pairs, from ``--set NAME=VALUE`` (text) or from
:func:`youbotsim.make`'s ``params`` (typed values: ``float``, ``int``, ``bool`` or text):

- plain names: :class:`~youbotsim.skills.params.SkillParams` fields, for every robot;
- ``assembly.X`` / ``delivery.X``: a skill parameter for one role's robots only;
- ``localization.X`` / ``network.X``: the world's
  :class:`~youbotsim.physics.localization.LocalizationConfig` and
  :class:`~youbotsim.physics.world.NetworkConfig`;
- ``agent.X``: :class:`~youbotsim.team.agents.AgentConfig`;
- ``trial.X``: the numeric fields of :class:`TrialConfig` in :data:`TRIAL_SET_KEYS`.

A typed value is turned into the text ``--set`` would carry (a float by ``repr``, which reads
back to the same float), so both ways resolve through one parser and give the same trial.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import os
from dataclasses import dataclass
from typing import Any, Iterable, Sequence, Union

import numpy as np

from youbotsim.blueprint import Blueprint
from youbotsim.errors import ConfigError
from youbotsim.limits import SIM_TIME_MAX
from youbotsim.scheduling.supply import SupplyEvent
from youbotsim.team import agents as A
from youbotsim.trial.schedule import Failure

#: a parameter value: text as on the command line, or a typed value
ParamValue = Union[str, float, int, bool]

#: a trial's time limit when none is given [s] ...
DEFAULT_MAX_TIME = 1800.0
#: ... or, if more, this much per part for each robot of the scarcer role [s]: the limit only
#: bounds a slow trial (a stuck one is ended by the watchdog), so it grows with the work. Every
#: part passes one delivery robot (fetch, handoff) and one assembly robot (placement); at the
#: calibrated speeds either takes 80-100 s a part (session 6: a 26-part site for 1 + 3, one
#: every 83 s, the assembly robot 97 % busy; a 25-part site for 3 + 1, one every 86 s, the
#: delivery robot 97 % busy; both cut at 1800 s)
SECONDS_PER_PART = 150.0


def work_time(n_parts: int, robots: int) -> float:
    """:data:`SECONDS_PER_PART` per part for each of ``robots`` (the scarcer role's) [s]."""
    return SECONDS_PER_PART * n_parts / max(1, robots)


def default_max_time(n_parts: int, n_assembly: int, n_delivery: int) -> float:
    """The time limit of a trial given none [s]: :data:`DEFAULT_MAX_TIME`, or
    :func:`work_time` for the scarcer role if more (at most :data:`~youbotsim.limits.SIM_TIME_MAX`)."""
    return float(min(SIM_TIME_MAX, max(DEFAULT_MAX_TIME, work_time(n_parts, min(n_assembly, n_delivery)))))


#: ``trial.X`` fields that an override may change
TRIAL_SET_KEYS = ("max_time", "stall_timeout", "settle_time", "position_tolerance", "angle_tolerance",
                  "video_fps", "video_speed")

#: override prefixes for one role's skill parameters (``assembly.arm_speed_scale``)
ROLE_PREFIXES = ("assembly.", "delivery.")

#: the handoff command's prefixes, and the role that plays the part in a team trial
#: the handoff command's role names, accepted in a trial for the roles that play them: the
#: assembly robots receive the parts, the delivery robots give them
_HANDOFF_PREFIXES = {"receiver.": "assembly.", "giver.": "delivery."}


def as_given(exc: ConfigError, given: Iterable[str]) -> ConfigError:
    """``exc`` naming its key as the user gave it among ``given`` (``receiver.X`` for the
    ``assembly.X`` it became, :func:`role_name`); ``exc`` itself when nothing was renamed."""
    if exc.key is None:
        return exc
    for k in given:
        if k != exc.key and role_name(k) == exc.key:
            return ConfigError(exc.source, k, exc.message)
    return exc


def role_name(key: str) -> str:
    """``receiver.X`` -> ``assembly.X`` and ``giver.X`` -> ``delivery.X``; other keys unchanged."""
    for handoff, role in _HANDOFF_PREFIXES.items():
        if key.startswith(handoff):
            return role + key[len(handoff):]
    return key


@dataclass(frozen=True)
class TrialConfig:
    """Everything that defines one trial.

    Attributes:
        blueprint: the blueprint: a file path (as text) or a loaded
            :class:`~youbotsim.blueprint.Blueprint`.
        n_assembly: assembly robots (>= 1).
        n_delivery: delivery robots (>= 1).
        seed: the trial's seed.
        supply: supply changes (:class:`~youbotsim.scheduling.supply.SupplyEvent`).
        failures: robots that stop dead (:class:`~youbotsim.trial.schedule.Failure`;
            ``(robot, time)`` pairs are converted).
        overrides: ``(name, value)`` parameter overrides (see the module doc).
        max_time: simulated time limit [s].
        stall_timeout: the watchdog ends the trial when no part was placed for this long, plus
            the time the robots may spend driving across the site
            (:func:`~youbotsim.trial.deploy.drive_allowance`), and no restock is pending [s].
        settle_time: simulated time after the last placement before the structure is judged [s].
        position_tolerance: a part stands if its centre is within this of its blueprint
            position at the end [m] ...
        angle_tolerance: ... and its orientation within this of the blueprint's [rad]
            (beams and cubes count as unchanged when turned by pi about z). The defaults
            (2 cm, 10 deg) judge whether the structure still *stands*, not placement
            precision: the record keeps every part's error, and ``error_at_place_m`` the
            error right after its placement.
        video_fps: simulated frame rate of the video [frames per simulated second].
        video_speed: playback speed of the video relative to simulated time.
        video_size: width, height of the video [px].
    """

    blueprint: str | Blueprint
    n_assembly: int = 1
    n_delivery: int = 1
    seed: int = 0
    supply: tuple[SupplyEvent, ...] = ()
    failures: tuple[Failure, ...] = ()
    overrides: tuple[tuple[str, ParamValue], ...] = ()
    max_time: float = 1800.0
    stall_timeout: float = 300.0
    settle_time: float = 3.0
    position_tolerance: float = 0.02
    angle_tolerance: float = 0.1745
    video_fps: float = 5.0
    video_speed: float = 6.0
    video_size: tuple[int, int] = (1280, 720)

    def __post_init__(self) -> None:
        src = "TrialConfig"
        if isinstance(self.blueprint, os.PathLike):
            object.__setattr__(self, "blueprint", os.fspath(self.blueprint))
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
        for ev in self.supply:
            if not isinstance(ev, SupplyEvent):
                raise ConfigError(src, "supply", f"must hold SupplyEvent objects, got {ev!r}")
        object.__setattr__(self, "supply", tuple(self.supply))
        object.__setattr__(self, "failures", tuple(f if isinstance(f, Failure) else Failure(*f)
                                                   for f in self.failures))
        object.__setattr__(self, "overrides", tuple((role_name(str(k)), v) for k, v in self.overrides))

    @property
    def n_robots(self) -> int:
        return self.n_assembly + self.n_delivery

    def robot_names(self) -> tuple[str, ...]:
        """``youbot0 ...``: the first :attr:`n_assembly` are the assembly robots."""
        return tuple(f"youbot{i}" for i in range(self.n_robots))


def param_text(key: str, value: Any, source: str = "--set") -> str:
    """``value`` as the text of ``--set key=...`` (text is kept as it is).

    Raises:
        ConfigError: a value that is neither text, a number nor a bool.
    """
    if isinstance(value, str):
        return value
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return repr(float(value))
    raise ConfigError(source, key, f"must be a number, a bool or text, got {value!r}")


def resolve_parameters(config: TrialConfig, source: str = "--set") -> tuple[Any, Any, A.AgentConfig, TrialConfig]:
    """Split and validate the overrides: ``(skill params, world config, agent config, trial
    config)``.

    Raises:
        ConfigError: an unknown name or a bad value (the message names the key).
    """
    from youbotsim.skills.params import apply_overrides

    rest: dict[str, str] = {}
    agent: dict[str, str] = {}
    trial: dict[str, str] = {}
    for k, v in config.overrides:
        text = param_text(k, v, source)
        if k.startswith("agent."):
            agent[k[len("agent."):]] = text
        elif k.startswith("trial."):
            trial[k[len("trial."):]] = text
        elif not k.startswith(ROLE_PREFIXES):
            rest[k] = text
    skills, world = apply_overrides(rest, source=source)
    role_params(config, skills, source)  # validates the role overrides
    agent_keys = tuple(f.name for f in dataclasses.fields(A.AgentConfig))
    agent_cfg = _replace_numbers(A.AgentConfig(), agent, "agent.", agent_keys, source)
    config = _replace_numbers(config, trial, "trial.", TRIAL_SET_KEYS, source)
    check_timeouts(agent_cfg, world, source)
    return skills, world, agent_cfg, config


def check_timeouts(agent: A.AgentConfig, world: Any, source: str = "--set") -> None:
    """Refuse agent timeouts that the network's latency makes impossible to meet.

    With one-way latencies up to ``L = network.latency_s + network.jitter_s``, an answer comes
    back at the earliest ``2 L`` after its request, and a heartbeat is heard up to ``L`` late:
    a ``request_timeout`` not longer than ``2 L`` gives every request up before its answer can
    arrive (the team never gets a slot and stalls), and a ``failure_timeout`` not longer than
    ``heartbeat_period + L`` declares live robots dead.

    Raises:
        ConfigError: naming the agent field and the network fields it conflicts with.
    """
    net = world.network
    worst = float(net.latency_s) + float(net.jitter_s)
    if agent.request_timeout <= 2.0 * worst:
        raise ConfigError(source, "agent.request_timeout",
                          f"{agent.request_timeout:g} s is not longer than a message round trip of up to "
                          f"{2.0 * worst:g} s (2 x (network.latency_s + network.jitter_s)): every request "
                          "would be given up before its answer arrives; raise it or lower the latency")
    if agent.failure_timeout <= agent.heartbeat_period + worst:
        raise ConfigError(source, "agent.failure_timeout",
                          f"{agent.failure_timeout:g} s is not longer than agent.heartbeat_period + the network's "
                          f"largest latency ({agent.heartbeat_period + worst:g} s): live robots would be "
                          "declared dead; raise it or lower the latency")


def role_params(config: TrialConfig, skills: Any, source: str = "--set") -> dict[str, Any]:
    """Role -> skill parameters: ``skills`` (the trial-wide ones) with that role's
    ``assembly.X`` / ``delivery.X`` overrides applied. Only roles with overrides appear.

    Raises:
        ConfigError: an unknown skill parameter or a bad value (the message names the key).
    """
    from youbotsim.skills.params import apply_overrides

    out: dict[str, Any] = {}
    for prefix in ROLE_PREFIXES:
        own = {k[len(prefix):]: param_text(k, v, source) for k, v in config.overrides if k.startswith(prefix)}
        if not own:
            continue
        bad = [k for k in own if "." in k]
        if bad:
            raise ConfigError(source, prefix + bad[0], "a role prefix takes skill parameters only "
                              "(localization.X, network.X, agent.X and trial.X are trial-wide)")
        try:
            out[prefix[:-1]], _ = apply_overrides(own, skills)
        except ConfigError as exc:
            raise ConfigError(source, prefix + (exc.key or ""), exc.message) from None
    return out


def _replace_numbers(obj: Any, changes: dict[str, str], prefix: str, allowed: Sequence[str],
                     source: str) -> Any:
    """``obj`` (a dataclass) with the fields in ``changes`` parsed from text to their type."""
    values: dict[str, Any] = {}
    for k, text in changes.items():
        if k not in allowed:
            raise ConfigError(source, prefix + k, f"unknown parameter; known: {', '.join(prefix + a for a in allowed)}")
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
            raise ConfigError(source, prefix + k, f"bad value {text!r}") from None
    if not values:
        return obj
    try:
        return dataclasses.replace(obj, **values)
    except ConfigError as exc:
        raise ConfigError(source, prefix + (exc.key or ""), exc.message) from None
