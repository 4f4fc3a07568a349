"""The generality sweep: generated blueprints of mixed kinds, random teams, on the physics.

``youbotsim sweep blueprints --count N --seed S --out DIR`` (:func:`run_blueprint_sweep`):

1. :func:`blueprint_specs` draws, from ``numpy.random.default_rng(seed)``, ``N`` blueprints
   (kinds cycled through :data:`~youbotsim.generate.PHYSICS_KINDS` in a drawn order: every
   kind whose parts one finger mount grips, each with a drawn
   generator seed, so every kind appears) and a team of 1-3 assembly and 1-3 delivery robots
   for each; the files go to ``DIR/blueprints/`` (kept: a failure can be rerun from its file).
   With ``big``, one more: a structure of :data:`BIG_OPTIONS` (40 cubes) for 4 + 4 robots.
   Each trial's simulated time limit grows with its work (:func:`time_limit`).
2. :func:`~youbotsim.experiments.pool.run_trials` runs them (one record per trial in
   ``DIR/records/sweep-blueprints/``, written atomically as each finishes; a rerun skips the
   trials that have a record; progress bar).
3. :func:`derive_blueprints` makes the table (``DIR/sweep-blueprints.md`` and ``.csv``) from the
   records alone: kind, parts, team, success, runtime, real-time factor and the failure reason,
   each failure classed as *planning* (:data:`PLANNING_MARKERS`), *time* (the time limit
   reached, no planning failure named) or *physical*.
"""

from __future__ import annotations

import csv
import io
import logging
import math
import os
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from youbotsim.errors import ConfigError
from youbotsim.trial.config import DEFAULT_MAX_TIME, SECONDS_PER_PART, work_time
from youbotsim.experiments.records import completed, load_records, write_text_atomic
from youbotsim.experiments.reports import _f, _md_table
from youbotsim.experiments.specs import TrialSpec
from youbotsim.limits import BOUNDS, check_bound

log = logging.getLogger(__name__)

#: the experiment's name (records folder, table files)
EXPERIMENT = "sweep-blueprints"
#: the large structure for 4 + 4 robots: a two-row running-bond cube wall, 8 + 7 + 6 cubes a
#: row (42 cubes; the top course loses the end cubes, which would rest on half a cube)
BIG_OPTIONS: dict[str, Any] = {"length": 8, "height": 3, "bond": "running", "depth": 2}
BIG_KIND = "wall"
BIG_TEAM = (4, 4)
#: simulated time limit of a sweep trial [s] (the stall watchdog ends a stuck one sooner): a
#: trial's default ...
MAX_TIME = DEFAULT_MAX_TIME
#: ... and of the large structure, times this (its robots share few stations) ...
BIG_TIME_FACTOR = 2.0
#: ... or, if more, SECONDS_PER_PART per part for each robot of the scarcer role (the default
#: time limit's rule, :func:`~youbotsim.trial.config.default_max_time`)


def time_limit(max_time: float | None, n_parts: int, n_assembly: int, n_delivery: int | None = None,
               big: bool = False) -> float | None:
    """A sweep trial's simulated time limit [s]: ``max_time`` (times :data:`BIG_TIME_FACTOR`
    for the large structure) or :data:`SECONDS_PER_PART` per part per robot of the scarcer
    role (``n_delivery`` None: the assembly robots), the larger; ``None`` (no limit) stays
    ``None``."""
    if max_time is None:
        return None
    floor = max_time * BIG_TIME_FACTOR if big else max_time
    robots = n_assembly if n_delivery is None else min(n_assembly, n_delivery)
    return max(floor, work_time(n_parts, robots))
#: words of a failure reason that mark a planning failure (the rest are physical or time)
PLANNING_MARKERS = ("obstacle", "no path", "unreachable", "no candidate", "no free", "no station", "cannot be placed")


def blueprint_specs(count: int, seed: int, out: str | os.PathLike[str], calibration: Sequence[tuple[str, str]] = (),
                    *, big: bool = True, max_time: float | None = MAX_TIME) -> list[TrialSpec]:
    """Write the sweep's blueprints to ``out/blueprints/`` and return one spec per trial.

    Raises:
        ConfigError: ``count``, ``seed`` or ``max_time`` out of its bound
            (:data:`~youbotsim.limits.BOUNDS`).
    """
    from youbotsim.generate import PHYSICS_KINDS as KINDS

    _check_counts(count, seed, max_time)
    rng = np.random.default_rng(seed)
    order = [KINDS[int(k)] for k in rng.permutation(len(KINDS))]
    folder = Path(out) / "blueprints"
    jobs: list[tuple[str, str, int, dict[str, Any], int, int]] = []
    for i in range(count):
        kind = order[i % len(order)]
        gseed = int(rng.integers(2**31 - 1))
        n_a, n_d = (int(v) for v in rng.integers(1, 4, size=2))
        jobs.append((f"bp{i:03d}-{kind}", kind, gseed, {}, n_a, n_d))
    if big:
        jobs.append((f"big-{BIG_KIND}", BIG_KIND, int(seed), dict(BIG_OPTIONS), *BIG_TEAM))
    specs = []
    raised: list[float] = []
    for i, (tid, kind, gseed, options, n_a, n_d) in enumerate(jobs):
        command = f"youbotsim generate {kind} --seed {gseed}" + "".join(f" --{k} {v}" for k, v in options.items())
        path, n_parts, description = _blueprint_file(folder / f"{tid}.yaml", tid, kind, gseed, options, command)
        limit = time_limit(max_time, n_parts, n_a, n_d, big=tid.startswith("big-"))
        if limit is not None and limit > time_limit(max_time, 0, 1, big=tid.startswith("big-")):
            raised.append(limit)
        specs.append(TrialSpec(
            experiment=EXPERIMENT, trial=tid, blueprint=str(path.resolve()), n_assembly=n_a, n_delivery=n_d,
            seed=int(seed) + i, overrides=tuple(calibration), group=kind, index=i, max_time=limit,
            tags=(("kind", kind), ("generator_seed", gseed), ("parts", n_parts), ("description", description)),
        ))
    if raised and max_time != MAX_TIME:  # the user's own limit, raised: say so
        log.warning("--max-time %g s raised to %g s per part per robot of the scarcer role for %d of %d trials "
                    "(up to %g s)", max_time, SECONDS_PER_PART, len(raised), len(specs), max(raised))
    return specs


def _check_counts(count: Any, seed: Any, max_time: Any) -> None:
    """``count`` and ``seed`` integers within their bounds, ``max_time`` ``None`` or a number of
    seconds in (0, SIM_TIME_MAX], each named by its flag."""
    check_bound(count, "blueprints", "--count", integer=True)
    check_bound(seed, "seed", "--seed", integer=True)
    if max_time is None:
        return
    bound = BOUNDS["sim_time"]
    ok = not isinstance(max_time, bool) and isinstance(max_time, (int, float, np.floating))
    if not (ok and math.isfinite(max_time) and bound.low < max_time <= bound.high):
        raise ConfigError("--max-time", None, f"must be a number of seconds in (0, {bound.high:g}] ({bound.what}: "
                                              f"{bound.reason}), got {max_time!r:.40}")


def _blueprint_file(path: Path, name: str, kind: str, gseed: int, options: Mapping[str, Any],
                    command: str) -> tuple[Path, int, str]:
    """Generate the blueprint into ``path`` unless a file made by the same command is there
    (a resumed sweep reuses it). Returns (path, its number of parts, its description)."""
    from youbotsim.blueprint import load_blueprint
    from youbotsim.errors import BlueprintError
    from youbotsim.generate import generate, to_yaml

    if path.is_file():
        try:
            with open(path) as f:
                made_by = f.readline()
            if f"Made by `{command}`." in made_by:
                bp = load_blueprint(path)
                return path, len(bp), bp.description
        except (OSError, BlueprintError):
            pass
    gen = generate(kind, gseed, options, name=name)
    write_text_atomic(path, to_yaml(gen, command))
    return path, len(gen.blueprint), gen.blueprint.description


def failure_class(reason: str | None) -> str:
    """``planning``, ``time`` (the time limit ended a trial that was still at work),
    ``physical`` or empty (no failure) for a record's failure reason."""
    if not reason:
        return ""
    text = reason.lower()
    if any(m in text for m in PLANNING_MARKERS):
        return "planning"
    return "time" if text.startswith("time limit") else "physical"


def _rows(records: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    rows = []
    for r in sorted(records, key=lambda r: (str(r.get("spec", {}).get("trial", "")).startswith("big"),
                                            r.get("spec", {}).get("index", 0))):
        spec = r.get("spec", {})
        tags = spec.get("tags", {})
        parts = r.get("parts") or []
        wall = r.get("wall") or {}
        reason = r.get("failure")
        # the reason of the first placement that failed says more than the watchdog's summary
        detail = _first_failed_place(r)
        rows.append({
            "trial": spec.get("trial"), "kind": tags.get("kind"), "parts": tags.get("parts", len(parts)),
            "team": f"{spec.get('n_assembly')}+{spec.get('n_delivery')}", "success": bool(r.get("success")),
            "placed": sum(1 for p in parts if p.get("placed_at") is not None),
            "runtime_s": r.get("runtime_s"), "cpu_s": wall.get("cpu_time_s"),
            "real_time_factor": wall.get("real_time_factor"),
            "failure": reason or "", "class": "" if r.get("success") else (failure_class(reason) or "physical"),
            "first_failed_step": detail or "",
        })
    return rows


def _first_failed_place(record: Mapping[str, Any]) -> str:
    """The reason of the earliest failed activity of any robot, or empty."""
    best: tuple[float, str] | None = None
    for acts in (record.get("activity_log") or {}).values():
        for a in acts:
            if a.get("ok") is False and a.get("reason"):
                if best is None or a["t0"] < best[0]:
                    best = (float(a["t0"]), f"{a.get('kind')} {a.get('detail')}: {a['reason']}")
    return "" if best is None else best[1]


def derive_blueprints(records: Sequence[Mapping[str, Any]], out: str | os.PathLike[str], command: str) -> list[Path]:
    """The sweep's table from its records: ``out/sweep-blueprints.md`` and ``.csv``."""
    out = Path(out)
    rows = _rows(records)
    fields = list(rows[0]) if rows else ["trial"]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=fields, lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    csv_path = write_text_atomic(out / f"{EXPERIMENT}.csv", buf.getvalue())
    n = len(rows)
    ok = sum(1 for r in rows if r["success"])
    done = sum(1 for r in records if completed(r))
    planning = sum(1 for r in rows if r["class"] == "planning")
    md = [
        "# Sweep: generated blueprints", "", f"Made by `{command}`.", "",
        f"{ok} of {n} trials succeeded ({100.0 * ok / n:.0f} %), {done} placed every part; "
        f"{planning} failed for a planning reason, {sum(1 for r in rows if r['class'] == 'time')} at the time limit, "
        f"{sum(1 for r in rows if r['class'] == 'physical')} for another."
        if n else "No records yet.", "",
        _md_table(["trial", "kind", "parts", "team", "success", "placed", "runtime [s]", "CPU [s]", "x real time",
                   "failure"],
                  [[r["trial"], r["kind"], r["parts"], r["team"], "yes" if r["success"] else "no",
                    f"{r['placed']}/{r['parts']}", _f(r["runtime_s"]), _f(r["cpu_s"]), _f(r["real_time_factor"]),
                    _reason(r)] for r in rows]),
        "", "Team: assembly + delivery robots. Failure: the trial's reason, and for a stall the first failed step;",
        "classed *planning* when it names an obstacle, a missing path or an unreachable pose, *time* when the time limit ended it.", "",
    ]
    return [write_text_atomic(out / f"{EXPERIMENT}.md", "\n".join(md)), csv_path]


def _reason(row: Mapping[str, Any]) -> str:
    if row["success"]:
        return "-"
    text = row["failure"]
    if row["first_failed_step"]:
        text += f" (first: {row['first_failed_step']})"
    text = " ".join(text.split()).replace("|", "/")
    return (f"[{row['class']}] " + (text[:240] + "..." if len(text) > 240 else text)) if row["class"] else text


def run_blueprint_sweep(count: int, seed: int, out: str | os.PathLike[str], *, calibration: Sequence[tuple[str, str]] = (),
                        big: bool = True, max_time: float | None = MAX_TIME, jobs: int | None = None,
                        executor: str = "local", ray_address: str | None = None, progress: bool = True,
                        force: bool = False, report_only: bool = False, command: str = "",
                        states: bool = True) -> tuple[Any, list[Path]]:
    """Generate, run and tabulate (module docstring). Returns (the run summary or None, the table files)."""
    from youbotsim.experiments.pool import run_trials

    specs = blueprint_specs(count, seed, out, calibration, big=big, max_time=max_time)
    specs[0].trial_config()  # the calibration and the first file are valid before anything runs
    records_dir = Path(out) / "records"
    summary = None
    if not report_only:
        summary = run_trials(specs, records_dir, jobs=jobs, executor=executor, ray_address=ray_address,
                             progress=progress, desc="sweep blueprints", force=force, states=states)
    records = load_records(records_dir, EXPERIMENT, specs)
    return summary, derive_blueprints(records, out, command or f"youbotsim sweep blueprints --count {count} --seed {seed}")
