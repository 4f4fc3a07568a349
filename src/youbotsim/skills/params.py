"""The named, documented, tunable parameters of the skills.

Every parameter users may tune lives in :class:`SkillParams`, with its unit and meaning in the
attribute docs. ``--set name=value`` pairs are applied with :func:`apply_overrides`, which
validates each value and raises :class:`~youbotsim.errors.ConfigError` naming the key.

World-level parameters (localization noise and latency, network latency and loss) have their own
dataclasses (:class:`~youbotsim.physics.localization.LocalizationConfig`,
:class:`~youbotsim.physics.world.NetworkConfig`); :func:`apply_overrides` accepts them under the prefixes
``localization.`` and ``network.`` so one ``--set`` syntax covers both, e.g.
``--set network.latency_s=1.5 --set grip_force=0.2``.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, fields
from typing import Any, Mapping, Sequence

from youbotsim.errors import ConfigError


@dataclass(frozen=True)
class SkillParams:
    """Tunable parameters of pick, place and handoff.

    Attributes:
        handoff_position_tolerance: largest disagreement between the grasp location the
            receiver is using and the newest one the giver broadcast before the receiver
            re-targets; also the largest step between two consecutive broadcasts for the
            giver's location to count as steady [m].
        handoff_orientation_tolerance: the same for the part's yaw [rad].
        handoff_height: height of the part's grasp point above the floor while it is handed
            over [m]; the top-down reach of the arm limits it (about 0.22 m minus
            ``handoff_pregrasp_height`` at a 0.24 m reach).
        handoff_pregrasp_height: height above the offered grasp point from which the receiver
            descends [m].
        handoff_grasp_offset: distance along the beam from its grasp site to each robot's
            grasp point during a handoff: the giver holds at ``-offset``, the receiver at
            ``+offset`` (the beam's grip area is 0.14 m long, two grippers fit side by side) [m].
        handoff_reach: horizontal distance from a robot's joint-1 axis to its grasp point at a
            handoff [m]. A floor handoff uses the same stations, so there the part's grasp
            point (the cell centre) is ``handoff_reach + handoff_grasp_offset`` from each joint 1.
        handoff_palm_margin: least clear gap between the two palms (0.050 m long along the
            part) at a handoff in the air [m]: a part whose giver and receiver grasp points
            would be closer than a palm length plus this (a 40 mm cube, held at its centre)
            is handed over on the floor instead (:func:`~youbotsim.skills.handoff.handoff_on_floor`).
        handoff_offer_period: period at which the giver broadcasts its computed grasp location
            while it presents the part [s]; also the receiver's margin for judging its grasp
            report unheard: an offer sent later after the report than twice the longest
            delay seen on the giver's messages plus this period makes it report again.
        handoff_timeout: how long the giver waits for the receiver's "grasped" report after its
            first offer before it gives up (keeps the part and backs away) [s].
        offer_wait_timeout: how long the receiver waits for the first location before it
            gives up [s].
        release_timeout: how long the receiver waits for the giver's "released" report after
            its latest grasp report [s] (a report repeated because the giver's offers showed
            it unheard starts the wait again); after it, the receiver backs away with the
            part without the report.
        handoff_retries: attempts the receiver may make after a missed grasp (it re-opens,
            backs up and re-approaches on the newest location).
        grip_force: force each finger pad presses on a part with [N] (the gripper actuator's
            force limit, set on each robot by :meth:`~youbotsim.physics.world.World.set_grip_force`).
        grasp_min_opening: a closed gripper whose finger encoders read less than this total
            opening closed on nothing ("grasp missed") [m].
        grasp_settle_time: time the fingers are given to close, and the encoders must be
            still over, before the grasp is judged [s].
        pregrasp_height: height above the grasp point from which the top-down descent starts [m].
        lift_height: height the part is lifted after a grasp [m].
        place_clearance: height above its target pose from which a part is lowered [m].
        place_press: how far below the target pose the tool is lowered, so the part is set
            down rather than dropped [m].
        place_reach: horizontal distance from joint 1 to the grasp point at a placement
            station [m].
        retreat_distance: how far a robot backs away after a release [m].
        arm_speed_scale: fraction of the arm's velocity/acceleration/jerk limits used for
            free motions (0, 1].
        approach_speed_scale: fraction of the arm limits used for the final descent to a
            grasp or a placement (0, 1].
        base_speed: speed cap of the base on the global path [m/s].
        fine_position_tolerance: arrival tolerance of the precision controller on the arm
            fix [m].
        fine_timeout: time the precision controller may take [s].
        nav_blocked_timeout: time a navigator may wait for a free path before failing [s].
        arm_settle_tolerance: largest joint error (encoders vs target) at which an arm motion
            counts as finished [rad].
        arm_settle_timeout: extra time after the planned end of an arm motion before it fails [s].
    """

    handoff_position_tolerance: float = 0.004
    handoff_orientation_tolerance: float = 0.05
    handoff_height: float = 0.175
    handoff_pregrasp_height: float = 0.04
    handoff_grasp_offset: float = 0.035
    handoff_reach: float = 0.24
    handoff_palm_margin: float = 0.01
    handoff_offer_period: float = 0.1
    handoff_timeout: float = 30.0
    offer_wait_timeout: float = 300.0
    release_timeout: float = 3.0
    handoff_retries: int = 1
    grip_force: float = 10.0
    grasp_min_opening: float = 0.006
    grasp_settle_time: float = 0.4
    pregrasp_height: float = 0.06
    lift_height: float = 0.08
    place_clearance: float = 0.04
    place_press: float = 0.001
    place_reach: float = 0.215
    retreat_distance: float = 0.25
    arm_speed_scale: float = 1.0
    approach_speed_scale: float = 0.3
    base_speed: float = 0.5
    fine_position_tolerance: float = 0.003
    fine_timeout: float = 20.0
    nav_blocked_timeout: float = 60.0
    arm_settle_tolerance: float = 0.01
    arm_settle_timeout: float = 3.0

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            lo, hi, open_lo = _RANGES[f.name]
            if f.type in ("int", int):
                if not isinstance(v, int) or isinstance(v, bool):
                    raise ConfigError("SkillParams", f.name, f"must be an integer, got {v!r}")
            elif not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
                raise ConfigError("SkillParams", f.name, f"must be a finite number, got {v!r}")
            bad_lo = v <= lo if open_lo else v < lo
            if bad_lo or v > hi:
                left = "(" if open_lo else "["
                raise ConfigError("SkillParams", f.name, f"must be in {left}{lo:g}, {hi:g}], got {v!r}")


def param_unit(name: str) -> str:
    """The unit of :class:`SkillParams` field ``name`` as its docstring states it (``"m"``,
    ``"N"``, ``"m/s"``; ``""`` for a count or a fraction)."""
    doc = SkillParams.__doc__ or ""
    m = re.search(rf"^ {{8}}{re.escape(name)}: (.*?)(?=^ {{8}}\w+: |\Z)", doc, re.S | re.M)
    units = re.findall(r"\[([^\[\]]+)\]", m.group(1)) if m else []
    return units[-1] if units else ""


#: (low, high, low bound open) per parameter
_RANGES: dict[str, tuple[float, float, bool]] = {
    "handoff_position_tolerance": (0.0, 0.05, True),
    "handoff_orientation_tolerance": (0.0, 0.5, True),
    "handoff_height": (0.15, 0.30, False),
    "handoff_pregrasp_height": (0.01, 0.1, False),
    "handoff_grasp_offset": (0.02, 0.05, False),
    "handoff_reach": (0.15, 0.33, False),
    "handoff_palm_margin": (0.0, 0.05, False),
    "handoff_offer_period": (0.01, 5.0, False),
    "handoff_timeout": (0.0, 3600.0, True),
    "release_timeout": (0.0, 3600.0, True),
    "offer_wait_timeout": (0.0, 3600.0, True),
    "handoff_retries": (0, 10, False),
    "grip_force": (0.0, 100.0, True),
    "grasp_min_opening": (0.0, 0.02, True),
    "grasp_settle_time": (0.05, 5.0, False),
    "pregrasp_height": (0.02, 0.2, False),
    "lift_height": (0.02, 0.2, False),
    "place_clearance": (0.01, 0.2, False),
    "place_press": (0.0, 0.01, False),
    "place_reach": (0.15, 0.33, False),
    "retreat_distance": (0.0, 1.0, False),
    "arm_speed_scale": (0.0, 1.0, True),
    "approach_speed_scale": (0.0, 1.0, True),
    "base_speed": (0.0, 0.8, True),
    "fine_position_tolerance": (0.0, 0.05, True),
    "fine_timeout": (0.0, 600.0, True),
    "nav_blocked_timeout": (0.0, 3600.0, True),
    "arm_settle_tolerance": (0.0, 0.2, True),
    "arm_settle_timeout": (0.0, 60.0, True),
}


def parse_set_pairs(pairs: Sequence[str], source: str = "--set") -> dict[str, str]:
    """Split ``name=value`` strings into a dict (later pairs win).

    Raises:
        ConfigError: a pair without ``=`` or with an empty name.
    """
    out: dict[str, str] = {}
    for pair in pairs:
        name, sep, value = pair.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ConfigError(source, pair, "expected name=value")
        out[name] = value.strip()
    return out


def _convert(source: str, key: str, text: str, current: Any) -> Any:
    if isinstance(current, bool):
        low = text.lower()
        if low in ("1", "true", "yes", "on"):
            return True
        if low in ("0", "false", "no", "off"):
            return False
        raise ConfigError(source, key, f"must be true or false, got {text!r}")
    if isinstance(current, int):
        try:
            return int(text)
        except ValueError:
            raise ConfigError(source, key, f"must be an integer, got {text!r}") from None
    try:
        v = float(text)
    except ValueError:
        raise ConfigError(source, key, f"must be a number, got {text!r}") from None
    if not math.isfinite(v):
        raise ConfigError(source, key, f"must be finite, got {text!r}")
    return v


def _replace(obj: Any, changes: Mapping[str, str], source: str, prefix: str) -> Any:
    if not changes:
        return obj
    names = {f.name for f in fields(obj)}
    values = {}
    for key, text in changes.items():
        if key not in names:
            raise ConfigError(source, prefix + key, f"unknown parameter; known: {', '.join(sorted(prefix + n for n in names))}")
        values[key] = _convert(source, prefix + key, text, getattr(obj, key))
    try:
        return dataclasses.replace(obj, **values)
    except ConfigError as exc:
        raise ConfigError(source, prefix + (exc.key or ""), exc.message) from None


def apply_overrides(
    pairs: Mapping[str, str],
    skills: SkillParams | None = None,
    world: Any | None = None,
    source: str = "--set",
) -> tuple[SkillParams, Any]:
    """Apply ``name=value`` overrides to the skill parameters and the world configuration.

    Args:
        pairs: from :func:`parse_set_pairs`. Plain names are :class:`SkillParams` fields;
            ``localization.X`` and ``network.X`` are fields of the world's
            :class:`~youbotsim.physics.localization.LocalizationConfig` and
            :class:`~youbotsim.physics.world.NetworkConfig`.
        skills: the starting skill parameters (default :class:`SkillParams`).
        world: the starting :class:`~youbotsim.physics.world.WorldConfig` (default: the default one).

    Returns:
        ``(skill_params, world_config)``.

    Raises:
        ConfigError: an unknown name or a bad value; the message names the key.
    """
    from youbotsim.physics.world import WorldConfig

    skills = skills or SkillParams()
    world = world or WorldConfig()
    plain: dict[str, str] = {}
    loc: dict[str, str] = {}
    net: dict[str, str] = {}
    for key, text in pairs.items():
        if key.startswith("localization."):
            loc[key[len("localization."):]] = text
        elif key.startswith("network."):
            net[key[len("network."):]] = text
        else:
            plain[key] = text
    skills = _replace(skills, plain, source, "")
    new_loc = _replace(world.localization, loc, source, "localization.")
    new_net = _replace(world.network, net, source, "network.")
    world = dataclasses.replace(world, localization=new_loc, network=new_net)
    return skills, world


def describe() -> list[tuple[str, Any, str]]:
    """(name, default, first line of its documentation) of every skill parameter."""
    doc = SkillParams.__doc__ or ""
    lines = doc.splitlines()
    out = []
    for f in fields(SkillParams):
        text = ""
        for i, line in enumerate(lines):
            if line.strip().startswith(f.name + ":"):
                text = line.strip()[len(f.name) + 1:].strip()
                for more in lines[i + 1:]:
                    s = more.strip()
                    if not s or (":" in s.split()[0] if s.split() else False):
                        break
                    text += " " + s
                break
        out.append((f.name, f.default, text))
    return out
