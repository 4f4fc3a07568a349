"""Bounds on what the package accepts from a user, each with the reason for it.

Every command checks its flags against these before any work starts and states them in its
``--help``; the README's "Bounds" paragraph lists them. :data:`BOUNDS` holds each bound with its
reason in user terms, for the help texts and the README. What the scene and the gripper can
physically hold (part sizes, grip widths, cache capacity) is checked per blueprint by
:func:`youbotsim.blueprint.physical.check_physical`, with its own numbers there.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass
from typing import Any

# --- blueprint files -------------------------------------------------------------------------
#: largest blueprint file read [bytes]: ~65 000 parts in the shipped style; read in chunks
#: before parsing, so /dev/zero or an endless pipe is refused after this many bytes
BLUEPRINT_MAX_BYTES = 4 * 1024 * 1024
#: most YAML values (scalars, lists, mappings) in a blueprint, counted with every alias
#: expanded: an alias bomb (a few lines expanding to billions of values) is refused before the
#: values are built
YAML_MAX_VALUES = 1_000_000
#: deepest nesting of YAML lists and mappings (a blueprint needs 4)
YAML_MAX_DEPTH = 64
#: longest part id, part type name, model file name and blueprint name [characters]
NAME_MAX_CHARS = 200
#: largest initial supply of one part type (the abstract simulator counts parts; the physics
#: holds far fewer, see youbotsim.blueprint.physical)
SUPPLY_MAX = 1_000_000

# --- teams, runs and trials ------------------------------------------------------------------
#: most robots of one role in a trial (``run --assembly/--delivery``, the sweeps' ranges):
#: twice the starting row of 8, and each robot adds ~25 bodies to the physics
ROBOTS_PER_ROLE_MAX = 16
#: most robots in a scene (``render``/``view --robots``): two full roles
ROBOTS_MAX = 2 * ROBOTS_PER_ROLE_MAX
#: most runs per algorithm of ``figure2`` (one run is ~0.1-1 s of the abstract simulator)
RUNS_MAX = 1000
#: most trials per group or point (``reproduce --trials``, ``sweep --trials``, ``--baseline``);
#: one physics trial takes minutes
TRIALS_MAX = 1000
#: most generated blueprints of ``sweep blueprints --count`` (each is generated, written and
#: run as one physics trial of minutes, so 1000 is already days of simulation)
BLUEPRINTS_MAX = 1000
#: most values of a swept parameter (``sweep handoff-tolerance --values``)
SWEEP_VALUES_MAX = 100
#: largest seed: seeds are 32-bit unsigned integers, as numpy's legacy seeding and most tools
#: take them; every derived seed (seed + run index, + 1000 per group) stays well inside 64 bits
SEED_MAX = 2**32 - 1
#: most worker processes at once (``--jobs``); the machine's cores are the useful number
JOBS_MAX = 64
#: longest simulated time of one trial [s] (``run --max-time``): one simulated day
SIM_TIME_MAX = 86400.0
#: frames per simulated second of a video (``handoff --fps``)
FPS_MAX = 120.0
#: fastest playback of a video relative to simulated time (``video --speed``)
SPEED_MAX = 120.0
#: largest still (``render --width/--height``) [px]: the team scene's offscreen buffer
IMAGE_MAX = (1920, 1080)


@dataclass(frozen=True)
class Bound:
    """One bound on a user input.

    Attributes:
        what: what is bounded, in user terms (e.g. ``"robots per role"``).
        low: smallest accepted value.
        high: largest accepted value.
        reason: why, in one sentence.
    """

    what: str
    low: float
    high: float
    reason: str

    def text(self) -> str:
        """``"1 to 16"``: the accepted range as the help texts state it."""
        return f"{_num(self.low)} to {_num(self.high)}"


def _num(x: float) -> str:
    return f"{int(x)}" if float(x).is_integer() else f"{x:g}"


#: every bound by key, as the command line and the README state them
BOUNDS: dict[str, Bound] = {
    "robots_per_role": Bound("robots per role", 1, ROBOTS_PER_ROLE_MAX,
                             "two starting rows of 8; every robot adds ~25 bodies to the physics"),
    "robots": Bound("robots in a scene", 1, ROBOTS_MAX, "two full roles"),
    "runs": Bound("runs per algorithm", 1, RUNS_MAX, "one abstract run takes up to a second"),
    "trials": Bound("trials per group", 1, TRIALS_MAX, "one physics trial takes minutes"),
    "baseline": Bound("baseline trials", 0, TRIALS_MAX, "one physics trial takes minutes"),
    "blueprints": Bound("generated blueprints of a sweep", 1, BLUEPRINTS_MAX,
                        "each is a physics trial of minutes"),
    "sweep_values": Bound("values of a swept parameter", 1, SWEEP_VALUES_MAX,
                          "each value is a group of trials"),
    "seed": Bound("seed", 0, SEED_MAX, "seeds are 32-bit unsigned integers"),
    "jobs": Bound("worker processes", 1, JOBS_MAX, "more workers than cores only wait"),
    "sim_time": Bound("simulated time [s]", 0, SIM_TIME_MAX, "one simulated day"),
    "fps": Bound("video frames per simulated second", 0, FPS_MAX, "a video plays at most 120 fps"),
    "speed": Bound("playback speed [x simulated time]", 0, SPEED_MAX,
                   "the file plays fps x speed frames a second"),
    "width": Bound("image width [px]", 1, IMAGE_MAX[0], "the team scene's offscreen buffer"),
    "height": Bound("image height [px]", 1, IMAGE_MAX[1], "the team scene's offscreen buffer"),
    "blueprint_bytes": Bound("blueprint file size [bytes]", 0, BLUEPRINT_MAX_BYTES,
                             "about 65 000 parts; read before parsing"),
    "supply": Bound("initial supply of a part type", 0, SUPPLY_MAX,
                    "the physics holds far fewer (validate --physical)"),
}


def check_bound(value: Any, key: str, source: str, field: str | None = None, integer: bool = False) -> None:
    """``value`` within ``BOUNDS[key]`` (and an integer, with ``integer``), for every layer
    that takes user input: the command line's flags, the Python API, the generators.

    Raises:
        ConfigError: out of bounds or not a number, naming ``source`` (and ``field``), the
            range and the reason.
    """
    from youbotsim.errors import ConfigError

    bound = BOUNDS[key]
    kind = numbers.Integral if integer else numbers.Real
    if isinstance(value, bool) or not isinstance(value, kind) or not bound.low <= value <= bound.high:
        what = "an integer " if integer else ""
        raise ConfigError(source, field, f"must be {what}from {bound.text()} ({bound.what}: {bound.reason}), "
                                         f"got {value!r:.40}")
