"""Argument types shared by the CLI subcommands: every number a flag takes is bounded
(:mod:`youbotsim.limits`), and a value out of bounds is one line naming the flag and the range."""

from __future__ import annotations

import argparse
import math
from typing import TYPE_CHECKING, Any, Callable, Mapping

from youbotsim.errors import ConfigError
from youbotsim import limits
from youbotsim.limits import BOUNDS, Bound

if TYPE_CHECKING:
    from youbotsim.blueprint import Blueprint


def int_at_least(minimum: int) -> Callable[[str], int]:
    """An argparse ``type`` accepting integers >= ``minimum``, with a one-line error otherwise."""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            v = None
        if v is None or v < minimum:
            raise argparse.ArgumentTypeError(f"expected an integer >= {minimum}, got {text!r}")
        return v

    return parse


def _shown(text: str) -> str:
    """``text`` quoted for a message, cut to 40 characters."""
    return repr(text if len(text) <= 40 else text[:37] + "...")


def bounded_int(key: str) -> Callable[[str], int]:
    """An argparse ``type``: an integer within ``BOUNDS[key]`` (e.g. ``"robots_per_role"``)."""
    bound = BOUNDS[key]

    def parse(text: str) -> int:
        try:
            v = int(text) if len(text) < 100 else None
        except ValueError:
            v = None
        if v is None or not bound.low <= v <= bound.high:
            raise argparse.ArgumentTypeError(
                f"expected an integer from {bound.text()} ({bound.what}: {bound.reason}), got {_shown(text)}")
        return v

    return parse


def bounded_float(key: str, low_open: bool = True) -> Callable[[str], float]:
    """An argparse ``type``: a number in ``(low, high]`` of ``BOUNDS[key]`` (``[low, high]``
    when ``low_open`` is false)."""
    bound = BOUNDS[key]
    left = "(" if low_open else "["

    def parse(text: str) -> float:
        try:
            v = float(text) if len(text) < 100 else math.nan
        except ValueError:
            v = math.nan
        above = v > bound.low if low_open else v >= bound.low
        if not (math.isfinite(v) and above and v <= bound.high):
            raise argparse.ArgumentTypeError(
                f"expected a number in {left}{bound.text().replace(' to ', ', ')}] ({bound.what}: "
                f"{bound.reason}), got {_shown(text)}")
        return v

    return parse


def integer(text: str) -> int:
    """An argparse ``type``: any integer (its bounds are checked by the command with
    :func:`check_bound`, so that a value out of range is a ConfigError the command reports)."""
    try:
        return int(text) if len(text) < 100 else int("not a short integer")
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {_shown(text)}") from None


def path_text(text: str) -> str:
    """An argparse ``type`` for a file or folder argument: the text as given, refusing an empty
    one (``Path("")`` is the current folder, so ``--out ''`` would write there)."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"{text!r} is empty; give a path")
    if "\x00" in text:
        raise argparse.ArgumentTypeError("contains a NUL byte")
    return text


def check_bound(value: int | float, key: str, flag: str) -> None:
    """``value`` of ``flag`` within ``BOUNDS[key]``.

    Raises:
        ConfigError: out of bounds, naming the flag, the range and the reason.
    """
    limits.check_bound(value, key, flag)


def help_with_bound(text: str, key: str, low_open: bool = False) -> str:
    """A flag's help text with its accepted range appended: ``"... (1 to 16)"``, or with
    ``low_open`` (the low end refused, as :func:`bounded_float` does by default)
    ``"... (> 0, at most 120)"``."""
    b = BOUNDS[key]
    if low_open:
        return f"{text} (> {b.text().split(' to ')[0]}, at most {b.text().split(' to ')[1]})"
    return f"{text} ({b.text()})"


def parse_int_range(text: str, flag: str, key: str) -> list[int]:
    """``"1..4"`` -> [1, 2, 3, 4]; ``"1,3"`` -> [1, 3]; ``"2"`` -> [2]: integers within
    ``BOUNDS[key]``, checked before the list is built (so ``1..100000000`` costs nothing).

    Raises:
        ConfigError: anything else, naming ``flag``.
    """
    bound: Bound = BOUNDS[key]
    text = str(text).strip()
    shape = "expected a range like 1..4 or a list like 1,2,4"
    if len(text) > 200:
        raise ConfigError(flag, text[:40] + "...", shape)
    try:
        if ".." in text:
            lo, hi = (int(x) for x in text.split("..", 1))
            ends = [lo, hi]
        else:
            ends = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise ConfigError(flag, text, shape) from None
    if not ends:
        raise ConfigError(flag, text, shape)
    if min(ends) < bound.low or max(ends) > bound.high:
        raise ConfigError(flag, text, f"expected integers from {bound.text()} ({bound.what}), e.g. 1..4")
    if ".." in text:
        if ends[1] < ends[0]:
            raise ConfigError(flag, text, f"the range is empty ({ends[0]} > {ends[1]})")
        return list(range(ends[0], ends[1] + 1))
    return ends


#: robots of ``render``'s and ``view``'s scene without ``--robots``
SCENE_ROBOTS = 4


def scene_roles(args: argparse.Namespace) -> tuple[int, int]:
    """(assembly, delivery) robots of ``render``/``view``: ``--assembly``/``--delivery`` if
    given, else ``--robots`` split (:func:`~youbotsim.trial.deploy.split_roles`); each within
    its bound."""
    from youbotsim.trial.deploy import split_roles

    for key, flag in (("assembly", "--assembly"), ("delivery", "--delivery")):
        v = getattr(args, key, None)
        if v is not None:
            check_bound(v, "robots_per_role", flag)
    robots = getattr(args, "robots", None)
    a_given, d_given = getattr(args, "assembly", None), getattr(args, "delivery", None)
    if robots is not None and a_given is not None and d_given is not None and robots != a_given + d_given:
        raise ConfigError("--robots", None, f"is {robots}, but --assembly {a_given} and --delivery {d_given} make "
                                            f"{a_given + d_given}; give --robots or both roles, not both")
    a, d = split_roles(SCENE_ROBOTS if robots is None else robots, a_given, d_given)
    check_bound(a + d, "robots", "--robots")
    return a, d


def planned_scene(args: argparse.Namespace) -> tuple["Blueprint", Any]:
    """The blueprint of ``args.blueprint`` and its team scene as ``run`` would deploy it (the
    site plan: build areas, cache, start poses), for ``render`` and ``view``.

    Raises:
        BlueprintError: a blueprint the physics cannot build or a part no station reaches.
    """
    from youbotsim.physics.scene import build_team_scene
    from youbotsim.trial.deploy import planned_config

    a, d = scene_roles(args)
    blueprint = physical_blueprint(args.blueprint, a + d)
    return blueprint, build_team_scene(blueprint, planned_config(blueprint, blueprint.source or args.blueprint, a, d))


def physical_blueprint(name_or_path: str, robots: int) -> "Blueprint":
    """A blueprint (a shipped name or a file) that the physics can build for ``robots`` robots:
    loaded, validated and checked by :func:`~youbotsim.blueprint.check_physical`, before any
    scene is built.

    Raises:
        BlueprintError: an invalid blueprint, or one the scene or the gripper cannot hold.
    """
    from youbotsim import assets
    from youbotsim.blueprint import check_physical, load_blueprint

    try:
        path = str(assets.find_blueprint(name_or_path))
    except ConfigError:  # neither: loading the path as given says what is wrong with it
        path = name_or_path
    bp = load_blueprint(path)
    check_physical(bp, robots)
    return bp


#: ``--set trial.X`` fields with a bound: the key in :data:`~youbotsim.limits.BOUNDS`
_TRIAL_BOUNDS = {"trial.max_time": "sim_time", "trial.stall_timeout": "sim_time",
                 "trial.settle_time": "sim_time", "trial.video_fps": "fps"}


def check_trial_overrides(pairs: Mapping[str, str], flag: str = "--set") -> None:
    """The ``trial.X`` overrides among ``--set`` pairs within their bounds (the simulated time
    of a trial, the frames of its video), so that ``--set trial.max_time=1e12`` is refused as
    ``--max-time 1e12`` is. Text that is not a number is left to the trial's own parser.

    Raises:
        ConfigError: a bounded value out of its range, naming ``flag`` and the key.
    """
    for key, text in pairs.items():
        bound_key = _TRIAL_BOUNDS.get(key)
        if bound_key is None:
            continue
        try:
            v = float(text)
        except (TypeError, ValueError):
            continue
        bound = BOUNDS[bound_key]
        if math.isfinite(v) and bound.low < v <= bound.high:
            continue
        raise ConfigError(flag, key, f"must be a number in ({bound.text().replace(' to ', ', ')}] "
                                     f"({bound.what}: {bound.reason}), got {_shown(str(text))}")


def add_scene_team_arguments(p: argparse.ArgumentParser) -> None:
    """``--robots`` / ``--assembly`` / ``--delivery`` of the scene commands (``render``, ``view``)."""
    p.add_argument("--robots", type=integer, default=None, metavar="N",
                   help=help_with_bound("number of youBots (default: 4, half of them, rounded up, assembly "
                                        "robots)", "robots"))
    p.add_argument("--assembly", type=integer, default=None, metavar="A",
                   help="assembly robots (default: from --robots); the site plan is the one `run` uses")
    p.add_argument("--delivery", type=integer, default=None, metavar="D",
                   help="delivery robots (default: from --robots)")


def add_state_log_arguments(p: argparse.ArgumentParser, out_metavar: str, out_help: str,
                            span: str = "") -> None:
    """The arguments of a command that reads a recorded trial's state log: the log (``DIR``),
    ``--out`` and the time span ``--from`` / ``--to`` [s of simulated time] (``span``: what
    the span is of, e.g. ``" of the clip"``, for the help). Check the span with
    :func:`check_time_span`."""
    seconds = bounded_float("sim_time", low_open=False)
    p.add_argument("log", metavar="DIR", type=path_text,
                   help="a trial's folder (holding states.npz) or a .states.npz file")
    p.add_argument("--out", required=True, metavar=out_metavar, help=out_help)
    p.add_argument("--from", dest="t_from", type=seconds, default=0.0, metavar="S",
                   help=f"start{span} [s of simulated time] (default 0)")
    p.add_argument("--to", dest="t_to", type=seconds, default=None, metavar="S",
                   help=f"end{span} [s] (default: the end of the trial)")


def check_time_span(args: argparse.Namespace) -> None:
    """``--to`` is not before ``--from``.

    Raises:
        ConfigError: it is.
    """
    if args.t_to is not None and args.t_to < args.t_from:
        raise ConfigError("--to", None, f"must not be before --from ({args.t_from:g} s), got {args.t_to:g}")
