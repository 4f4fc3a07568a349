"""The Python entry point: make a trial, run it or step it, read its typed record.

::

    import youbotsim as ys

    trial = ys.make("tower", assembly=2, delivery=2, seed=0,
                    params={"assembly.grip_force": 8.0}, max_time=900.0)
    record = trial.run()                      # or: while not trial.done: trial.step()
    print(record.success, record.runtime_s, record.utilization)

The blueprint is a shipped name (``"tower"``, :func:`youbotsim.assets.shipped_blueprints`), a
file path or a :class:`~youbotsim.blueprint.Blueprint`. Supply changes are
:class:`SupplyEvent` objects (or their command-line text), failures :class:`Failure` objects
(or ``"youbot3@150"``); ``params`` takes the names of ``youbotsim run --set``
(:mod:`youbotsim.trial.config`) with typed values. Everything is checked here, before the
trial is built: a bad name or value raises :class:`~youbotsim.errors.ConfigError` naming it.
"""

from __future__ import annotations

import numbers
import os
import sys
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping

from youbotsim import assets
from youbotsim import blueprint as _blueprint
from youbotsim.blueprint import Blueprint
from youbotsim.errors import ConfigError
from youbotsim.limits import SIM_TIME_MAX, check_bound
from youbotsim.outputs import check_output_file
from youbotsim.scheduling.supply import SupplyEvent, SupplyTrigger, parse_supply
from youbotsim.trial.config import ParamValue, TrialConfig, as_given, default_max_time, resolve_parameters
from youbotsim.trial.loop import Trial
from youbotsim.trial.record import TrialRecord
from youbotsim.trial.schedule import Failure, parse_failure

__all__ = ["Failure", "SupplyEvent", "SupplyTrigger", "Trial", "TrialConfig", "TrialRecord", "load_blueprint",
           "make"]

#: most worker processes a trial's video is rendered in (``make(video=...)``, ``run --video``)
VIDEO_JOBS = 2


def load_blueprint(name_or_path: str | os.PathLike[str]) -> Blueprint:
    """Load and validate a blueprint: a shipped name (``"square"``) or a file path.

    Raises:
        ConfigError: neither a file nor a shipped name.
        BlueprintError: an invalid blueprint.
    """
    return _blueprint.load_blueprint(assets.find_blueprint(name_or_path))


def make(
    blueprint: str | os.PathLike[str] | Blueprint,
    *,
    assembly: int = 1,
    delivery: int = 1,
    seed: int = 0,
    supply: Iterable[SupplyEvent | str] = (),
    failures: Iterable[Failure | str | tuple[str, float]] = (),
    params: Mapping[str, ParamValue] | None = None,
    max_time: float | None = None,
    video: str | os.PathLike[str] | None = None,
    on_step: Callable[[Any], None] | None = None,
    log_states: bool = False,
) -> Trial:
    """Build a trial, checked and ready to :meth:`~Trial.run` or :meth:`~Trial.step`.

    Args:
        blueprint: a shipped name, a blueprint file or a loaded blueprint.
        assembly: assembly robots (``youbot0 ...``), 1 to 16 (the command line's bound).
        delivery: delivery robots (after the assembly robots), 1 to 16.
        seed: the trial's seed, 0 to 2^32 - 1.
        supply: supply changes: :class:`SupplyEvent` objects or ``--supply`` text
            (``"red_cube:out_after_first_placed,return+180"``).
        failures: :class:`Failure` objects, ``(robot, time)`` pairs or ``--fail`` text
            (``"youbot3@150"``).
        params: a mapping, parameter name -> value (``"grip_force": 8.0``, ``"network.latency_s": 0.5``,
            ``"assembly.arm_speed_scale": 0.3``, ``"trial.stall_timeout": 120.0``, ...).
        max_time: simulated time limit [s] (default: 1800, or 150 per part per robot of the
            scarcer role if more, :func:`~youbotsim.trial.config.default_max_time`; at most
            86 400).
        video: write an MP4 of the trial to this file when it ends, rendered from its state log
            (the overview camera, labels and events; :mod:`youbotsim.viz.replay_video`); its
            folder must exist or be creatable, checked here.
        log_states: keep the trial's state log (``trial.state_log`` once it ended; implied by
            ``video``); ``trial.state_log.save(path)`` writes it.
        on_step: called with the executor after every control period (until the end or
            the structure's completion).

    Raises:
        ConfigError: a bad argument or parameter (named).
        BlueprintError: an invalid blueprint.
    """
    if not isinstance(blueprint, (Blueprint, str, os.PathLike)):
        raise ConfigError("make", "blueprint", f"must be a shipped name, a file path or a Blueprint, got {_shown(blueprint)}")
    assembly, delivery, seed = (_plain_int(v) for v in (assembly, delivery, seed))  # numpy's integers too
    _check_arguments(assembly, delivery, seed, params, on_step)
    supply = _sequence(supply, "supply", "SupplyEvent objects or --supply texts")
    failures = _sequence(failures, "failures", "Failure objects, (robot, time) pairs or --fail texts")
    video_path = None
    if video is not None:
        if not isinstance(video, (str, os.PathLike)) or not str(video).lower().endswith(".mp4"):
            raise ConfigError("video", None, f"must name a .mp4 file, got {_shown(video)}")
        video_path = check_output_file(video, "video", ".mp4")  # where it goes exists before the trial runs
        from youbotsim.viz.gl import check_gl_backend

        check_gl_backend()  # and a GL backend that can render it
    bp = blueprint if isinstance(blueprint, Blueprint) else load_blueprint(blueprint)
    names = tuple(f"youbot{i}" for i in range(assembly + delivery)) if _counts_ok(assembly, delivery) else None
    events = tuple(e for s in supply for e in (parse_supply(s, bp) if isinstance(s, str) else (s,)))
    stops = tuple(_failure(f, names) for f in failures)
    kwargs = {} if max_time is None else {"max_time": _seconds(max_time)}
    if max_time is None and "trial.max_time" not in dict(params or {}) and names is not None:
        # the default limit grows with the work (the watchdog ends a stuck trial anyway)
        kwargs = {"max_time": default_max_time(len(bp), assembly, delivery)}
    if max_time is not None and "trial.max_time" in dict(params or {}):
        # (the command line's --max-time and --set trial.max_time): one would silently win
        raise ConfigError("params", "trial.max_time", "is given as well as max_time (--max-time): give one of the two")
    config = TrialConfig(bp, assembly, delivery, seed, events, stops, tuple(dict(params or {}).items()), **kwargs)
    try:
        resolve_parameters(config, source="params")
    except ConfigError as exc:  # receiver.X / giver.X named as given, not as the role's X
        raise as_given(exc, [str(k) for k in dict(params or {})]) from None
    on_end = None if video_path is None else _video(video_path)
    return Trial(config, on_step=on_step, log_states=log_states or video is not None, on_end=on_end)


def _shown(value: Any) -> str:
    """``value`` for a message: its repr cut to 60 characters, with its type."""
    text = repr(value)
    return f"{text if len(text) <= 60 else text[:57] + '...'} ({type(value).__name__})"


def _check_arguments(assembly: Any, delivery: Any, seed: Any, params: Any, on_step: Any) -> None:
    """The bounds the command line states (:data:`~youbotsim.limits.BOUNDS`) and the types
    :class:`~youbotsim.trial.config.TrialConfig` does not check (it checks the rest)."""
    for key, value in (("assembly", assembly), ("delivery", delivery)):
        if _counts_ok(value):  # other types: TrialConfig says so
            check_bound(value, "robots_per_role", "make", key)
    if _counts_ok(seed):
        check_bound(seed, "seed", "make", "seed")
    if params is not None and not isinstance(params, Mapping):
        raise ConfigError("make", "params", f"must be a mapping of parameter name to value such as "
                                            f"{{'grip_force': 3.0}}, got {_shown(params)}")
    if on_step is not None and not callable(on_step):
        raise ConfigError("make", "on_step", f"must be a function of the executor, or None, got {_shown(on_step)}")


def _sequence(items: Any, key: str, what: str) -> tuple[Any, ...]:
    """``items`` as a tuple: a list, tuple or other iterable of ``what``, not one text (which
    would be taken letter by letter) and not ``None``."""
    if items is None or isinstance(items, (str, bytes)) or not isinstance(items, Iterable):
        hint = " (one text: put it in a list)" if isinstance(items, str) else ""
        raise ConfigError("make", key, f"must be a list of {what}{hint}, got {_shown(items)}")
    return tuple(items)


def _plain_int(value: Any) -> Any:
    """An integer of any kind (``numpy.int64`` ...) as a Python ``int``; anything else as it is."""
    return int(value) if isinstance(value, numbers.Integral) and not isinstance(value, bool) else value


def _counts_ok(*counts: Any) -> bool:
    return all(isinstance(n, int) and not isinstance(n, bool) for n in counts)


def _seconds(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError("make", "max_time", f"must be a number of seconds, got {value!r}")
    if value > SIM_TIME_MAX:  # NaN, zero and negatives: TrialConfig says so
        raise ConfigError("make", "max_time", f"must be at most {SIM_TIME_MAX:g} s (one simulated day), got {value!r}")
    return float(value)


def _failure(spec: Any, names: tuple[str, ...] | None) -> Failure:
    if isinstance(spec, Failure):
        return spec
    if isinstance(spec, str):
        return parse_failure(spec, names)
    if isinstance(spec, (tuple, list)) and len(spec) == 2:
        return Failure(*spec)
    raise ConfigError("make", "failures", f"each failure must be a Failure, a (robot, time) pair or a text such as "
                                          f"'youbot3@150', got {_shown(spec)}")


def _video(path: Path) -> Callable[[Trial], None]:
    """Renders the ended trial's video from its state log (the trial's ``video_fps``,
    ``video_speed``, ``video_size``; the overview camera), in up to :data:`VIDEO_JOBS`
    processes (no more than the machine's cores)."""

    def render(trial: Trial) -> None:
        from youbotsim.viz.replay_video import VideoSpec, render_video

        assert trial.state_log is not None
        cfg = trial.config
        w, h = cfg.video_size
        jobs = max(1, min(VIDEO_JOBS, os.cpu_count() or 1))  # frames come from the log: chunks in parallel
        render_video(trial.state_log, path, VideoSpec(width=w, height=h, fps=cfg.video_fps, speed=cfg.video_speed),
                     jobs=jobs, progress=sys.stderr.isatty())

    return render
