"""``youbotsim sweep NAME``: parameter sweeps the paper could not do.

- ``handoff-tolerance --values V [V ...] --trials N``: one handoff scenario per trial
  (:func:`~youbotsim.skills.scenario.run_handoff`) at each value of the handoff position
  tolerance (``--parameter``: any skill parameter); success rate (Wilson interval) and mean
  handoff time against the value.
- ``team --assembly 1..4 --delivery 1..4 --blueprint tower``: full trials for every
  assembly:delivery ratio; runtime, success and utilization per ratio.
- ``failures``: one robot of a 2 + 2 tower team stops dead at a random (seeded) time; what it
  costs in runtime against baseline trials without a failure.

Defaults come from ``experiments/sweeps.yaml``; the calibration fitted on Table I applies.
Records go to ``DIR/records/sweep-<NAME>/<trial>.json`` (resumable, as for ``reproduce``); the
table ``DIR/sweep-<NAME>.md``, ``.csv`` and the plot ``.png`` are derived from them (a
handoff-tolerance sweep of another ``--parameter`` P: ``DIR/sweep-handoff-tolerance-P.*``; a team
or failures sweep of blueprint B: ``DIR/sweep-team-B.*``, ``DIR/sweep-failures-B.*``), so sweeps
into one folder keep each table.

Examples::

    youbotsim sweep handoff-tolerance --values 0.001 0.004 0.016 --trials 10 --out out/sweep
    youbotsim sweep team --assembly 1..4 --delivery 1..4 --blueprint tower --out out/sweep
    youbotsim sweep failures --trials 6 --out out/sweep --jobs 2
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path
from typing import Any, Mapping, Sequence

from youbotsim.cli import sweep_blueprints
from youbotsim.cli.args import (bounded_int, check_trial_overrides, help_with_bound, integer, parse_int_range,
                                path_text)
from youbotsim.errors import ConfigError
from youbotsim.limits import BOUNDS, SIM_TIME_MAX, SWEEP_VALUES_MAX

SWEEPS = ("handoff-tolerance", "team", "failures", "blueprints")


def parse_range(text: str, flag: str) -> list[int]:
    """``"1..4"`` -> [1, 2, 3, 4]; ``"1,3"`` -> [1, 3]; ``"2"`` -> [2]: robots per role, from 1
    to :data:`~youbotsim.limits.ROBOTS_PER_ROLE_MAX`.

    Raises:
        ConfigError: anything else.
    """
    return parse_int_range(text, flag, "robots_per_role")


def _floats(values: Sequence[str], flag: str, most: int = SWEEP_VALUES_MAX) -> list[float]:
    """Finite numbers from ``values`` (each may hold several, comma-separated), at most ``most``."""
    out = []
    for v in values:
        for part in str(v).split(","):
            if not part.strip():
                continue
            shown = part if len(part) <= 40 else part[:37] + "..."
            try:
                f = float(part) if len(part) < 100 else math.nan
            except ValueError:
                raise ConfigError(flag, shown, "expected a number") from None
            if not math.isfinite(f):
                raise ConfigError(flag, shown, "expected a finite number")
            out.append(f)
            if len(out) > most:
                raise ConfigError(flag, None, f"takes at most {most} values")
    if not out:
        raise ConfigError(flag, None, "needs at least one value")
    return out


def _count(value: Any, key: str, flag: str) -> int:
    """A count from a flag or from ``experiments/sweeps.yaml``, within ``BOUNDS[key]``."""
    bound = BOUNDS[key]
    if isinstance(value, bool) or not isinstance(value, int) or not bound.low <= value <= bound.high:
        raise ConfigError(flag, None, f"must be an integer from {bound.text()} ({bound.what}), got {value!r}")
    return value


def sweep_defaults(folder: str | os.PathLike[str] | None = None,
                   protocol: str | None = None) -> tuple[dict[str, Any], tuple[tuple[str, str], ...]]:
    """``experiments/sweeps.yaml``: (defaults per sweep, the calibration's ``set`` pairs for
    the delivery ``protocol``; None: the calibration file's default)."""
    from youbotsim.experiments.config import load_calibration, read_yaml
    from youbotsim.experiments.paths import EXPERIMENTS_DIR

    d = Path(folder) if folder is not None else EXPERIMENTS_DIR
    path = d / "sweeps.yaml"
    data = read_yaml(path)
    bad = sorted(set(data) - set(SWEEPS) - {"calibration"})
    if bad:
        raise ConfigError(str(path), bad[0], f"unknown key; known: calibration, {', '.join(SWEEPS)}")
    cal: tuple[tuple[str, str], ...] = ()
    if data.get("calibration"):
        cal = load_calibration(d / str(data["calibration"]), protocol)
    for k in SWEEPS:
        if not isinstance(data.get(k, {}), dict):
            raise ConfigError(str(path), k, "must be a mapping")
    return data, cal


def _blueprint(text: str) -> str:
    """A blueprint name (``tower``) or path -> the path relative to the repository."""
    from youbotsim.experiments.paths import REPO, repo_relative

    p = Path(text)
    for cand in (p, REPO / p, REPO / "blueprints" / f"{text}.yaml", REPO / "experiments" / p):
        if cand.is_file():
            return repo_relative(cand)
    raise ConfigError("--blueprint", text, "no such blueprint (a name in blueprints/ or a path)")


# ============================================================================ specs
def handoff_specs(parameter: str, values: Sequence[float], trials: int, seed: int,
                  calibration: Sequence[tuple[str, str]]) -> list[Any]:
    """One handoff scenario trial per (value, i); point k's trial i gets seed + 1000 k + i."""
    from youbotsim.experiments.specs import GROUP_SEED_STRIDE, TrialSpec

    specs = []
    for k, v in enumerate(values):
        for i in range(trials):
            specs.append(TrialSpec(
                experiment="sweep-handoff-tolerance", trial=f"{parameter}={v:g}-{i:02d}", kind="handoff",
                seed=seed + GROUP_SEED_STRIDE * k + i, overrides=tuple(calibration) + ((parameter, repr(float(v))),),
                group=f"{v:g}", index=i, tags=(("parameter", parameter), ("value", float(v))),
            ))
    return specs


def team_specs(blueprint: str, assembly: Sequence[int], delivery: Sequence[int], trials: int, seed: int,
               calibration: Sequence[tuple[str, str]]) -> list[Any]:
    """Full trials per (assembly, delivery) pair."""
    from youbotsim.experiments.specs import GROUP_SEED_STRIDE, TrialSpec

    specs = []
    k = 0
    for a in assembly:
        for d in delivery:
            for i in range(trials):
                specs.append(TrialSpec(
                    experiment="sweep-team", trial=f"{Path(blueprint).stem}-a{a}d{d}-{i:02d}", blueprint=blueprint,
                    n_assembly=a, n_delivery=d, seed=seed + GROUP_SEED_STRIDE * k + i, overrides=tuple(calibration),
                    group=f"a{a}d{d}", index=i, tags=(("assembly", a), ("delivery", d)),
                ))
            k += 1
    return specs


def failure_specs(blueprint: str, n_a: int, n_d: int, trials: int, baseline: int, window: Sequence[float],
                  roles: Sequence[str], seed: int, calibration: Sequence[tuple[str, str]]) -> list[Any]:
    """Baseline trials, then trials where one robot (role and robot drawn at random, seeded)
    stops dead at a time drawn uniformly in ``window`` [s]."""
    import numpy as np

    from youbotsim.experiments.specs import GROUP_SEED_STRIDE, TrialSpec

    if len(window) != 2 or not 0 <= window[0] < window[1]:
        raise ConfigError("--window", None, f"expected T0,T1 with 0 <= T0 < T1, got {list(window)}")
    for r in roles:
        if r not in ("assembly", "delivery"):
            raise ConfigError("--roles", r, "expected assembly and/or delivery")
    specs = []
    for i in range(baseline):
        specs.append(TrialSpec(experiment="sweep-failures", trial=f"baseline-{i:02d}", blueprint=blueprint,
                               n_assembly=n_a, n_delivery=n_d, seed=seed + i, overrides=tuple(calibration),
                               group="baseline", index=i, tags=(("role", "none"),)))
    for i in range(trials):
        rng = np.random.default_rng([seed, i])
        role = str(roles[int(rng.integers(len(roles)))])
        names = [f"youbot{j}" for j in range(n_a)] if role == "assembly" else \
                [f"youbot{j}" for j in range(n_a, n_a + n_d)]
        robot = names[int(rng.integers(len(names)))]
        t_kill = round(float(rng.uniform(window[0], window[1])), 1)
        specs.append(TrialSpec(experiment="sweep-failures", trial=f"fail-{i:02d}", blueprint=blueprint,
                               n_assembly=n_a, n_delivery=n_d, seed=seed + GROUP_SEED_STRIDE + i,
                               fail=(f"{robot}@{t_kill:g}",), overrides=tuple(calibration), group="fail", index=i,
                               tags=(("robot", robot), ("role", role), ("t_kill", t_kill))))
    return specs


# ============================================================================ tables
def _write_csv(path: Path, fields: Sequence[str], rows: Sequence[Mapping[str, Any]]) -> Path:
    import csv
    import io

    from youbotsim.experiments.records import write_text_atomic

    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(fields), extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if v is None or (isinstance(v, float) and not math.isfinite(v)) else
                        (f"{v:.6g}" if isinstance(v, float) else v)) for k, v in r.items()})
    return write_text_atomic(path, buf.getvalue())


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


#: the parameter a handoff-tolerance sweep varies unless ``--parameter`` says otherwise
DEFAULT_HANDOFF_PARAMETER = "handoff_position_tolerance"


def handoff_table_stem(parameter: str) -> str:
    """File stem of a handoff-tolerance sweep's table, CSV and plot: the parameter's own for a
    parameter other than the default, so sweeps of two parameters into one folder keep both."""
    return "sweep-handoff-tolerance" if parameter == DEFAULT_HANDOFF_PARAMETER else f"sweep-handoff-tolerance-{parameter}"


def derive_handoff_tolerance(records: Sequence[Mapping[str, Any]], out: Path, command: str) -> list[Path]:
    """Success rate and mean handoff time per value; table, CSV and plot
    (:func:`handoff_table_stem`)."""
    from youbotsim.experiments import stats
    from youbotsim.experiments.records import write_text_atomic
    from youbotsim.experiments.reports import _f, _md_table

    by: dict[float, list[Mapping[str, Any]]] = {}
    for r in records:
        by.setdefault(float(r["spec"]["tags"]["value"]), []).append(r)
    param = records[0]["spec"]["tags"]["parameter"] if records else DEFAULT_HANDOFF_PARAMETER
    stem = handoff_table_stem(param)
    rows = []
    for v in sorted(by):
        rs = by[v]
        k = sum(1 for r in rs if r.get("success"))
        w = stats.wilson_interval(k, len(rs))
        dur = stats.summarize([r.get("handoff_duration_s") for r in rs if r.get("success")])
        rows.append({"value": v, "trials": len(rs), "successes": k, "rate_pct": 100 * w.rate,
                     "rate_ci_low_pct": 100 * w.ci_low, "rate_ci_high_pct": 100 * w.ci_high,
                     "handoff_time_s": dur.mean, "handoff_time_std_s": dur.std,
                     "handoff_time_ci_low_s": dur.ci_low, "handoff_time_ci_high_s": dur.ci_high,
                     "crashed": sum(1 for r in rs if r.get("crashed"))})
    fields = list(rows[0]) if rows else ["value"]
    csv_path = _write_csv(out / f"{stem}.csv", fields, rows)
    png = out / f"{stem}.png"
    from youbotsim.skills.params import param_unit

    unit = param_unit(param)  # the table in the parameter's unit, the plot in mm for lengths
    scale, axis = (1000.0, f"{param} [mm]") if unit == "m" else (1.0, f"{param} [{unit}]" if unit else param)
    if rows:
        plt = _plt()
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.4), dpi=120)
        x = [r["value"] * scale for r in rows]
        a1.errorbar(x, [r["rate_pct"] for r in rows],
                    yerr=[[r["rate_pct"] - r["rate_ci_low_pct"] for r in rows],
                          [r["rate_ci_high_pct"] - r["rate_pct"] for r in rows]], marker="o", capsize=3)
        a1.set_xscale("log")
        a1.set_xlabel(axis)
        a1.set_ylabel("handoff success [%] (95 % Wilson)")
        a1.set_ylim(0, 105)
        ok = [r for r in rows if math.isfinite(r["handoff_time_s"])]
        a2.errorbar([r["value"] * scale for r in ok], [r["handoff_time_s"] for r in ok],
                    yerr=[(r["handoff_time_ci_high_s"] - r["handoff_time_s"]) if math.isfinite(r["handoff_time_ci_high_s"]) else 0
                          for r in ok], marker="o", capsize=3, color="C1")
        a2.set_xscale("log")
        a2.set_xlabel(axis)
        a2.set_ylabel("mean handoff time [s] (successes)")
        fig.tight_layout()
        fig.savefig(png)
        plt.close(fig)
    md = [f"# Sweep: {param}", "", f"Made by `{command}`: one handoff scenario (pick from the cache, hand over, "
          "judged from ground truth) per trial.", "",
          _md_table([f"{param} [{unit}]" if unit else param, "trials", "successes", "rate %", "95 % Wilson CI %", "handoff time [s]", "sd [s]"],
                    [[f"{r['value']:g}", r["trials"], r["successes"], _f(r["rate_pct"]),
                      f"{_f(r['rate_ci_low_pct'])} … {_f(r['rate_ci_high_pct'])}", _f(r["handoff_time_s"]),
                      _f(r["handoff_time_std_s"])] for r in rows]), "",
          "Handoff time: from the giver's first offer to the receiver lifting away with the part.", "",
          f"![plot]({png.name})", ""]
    return [write_text_atomic(out / f"{stem}.md", "\n".join(md)), csv_path, png]


def _blueprint_stem(records: Sequence[Mapping[str, Any]]) -> str:
    """The swept blueprint's file stem (``tower``), which names a team or failures sweep's
    table, CSV and plot, so sweeps of two blueprints into one folder keep both."""
    return Path(str(records[0]["spec"]["blueprint"])).stem if records else "none"


def derive_team(records: Sequence[Mapping[str, Any]], out: Path, command: str) -> list[Path]:
    """Runtime, success and utilization per assembly:delivery ratio."""
    from youbotsim.experiments import stats
    from youbotsim.experiments.records import completed, write_text_atomic
    from youbotsim.experiments.reports import _f, _md_table

    by: dict[tuple[int, int], list[Mapping[str, Any]]] = {}
    for r in records:
        t = r["spec"]["tags"]
        by.setdefault((int(t["assembly"]), int(t["delivery"])), []).append(r)
    rows = []
    for (a, d) in sorted(by):
        rs = by[(a, d)]
        done = [r for r in rs if completed(r)]
        rt = stats.summarize([r["runtime_s"] for r in done])
        ua = stats.summarize([x["utilization"] for r in done for x in r["robots"] if x["role"] == "assembly"])
        ud = stats.summarize([x["utilization"] for r in done for x in r["robots"] if x["role"] == "delivery"])
        rows.append({"assembly": a, "delivery": d, "trials": len(rs), "successes": sum(1 for r in rs if r.get("success")),
                     "completed": len(done), "runtime_s": rt.mean, "runtime_std_s": rt.std,
                     "assembly_util_pct": 100 * ua.mean, "delivery_util_pct": 100 * ud.mean,
                     "overall_util_pct": 100 * stats.summarize([x["utilization"] for r in done for x in r["robots"]]).mean,
                     "robot_seconds": rt.mean * (a + d),
                     "failures": "; ".join(sorted({str(r.get("failure")).split(" (")[0] for r in rs if not r.get("success")}))})
    fields = list(rows[0]) if rows else ["assembly"]
    name = _blueprint_stem(records)
    csv_path = _write_csv(out / f"sweep-team-{name}.csv", fields, rows)
    png = out / f"sweep-team-{name}.png"
    if rows:
        import numpy as np

        plt = _plt()
        A = sorted({r["assembly"] for r in rows})
        D = sorted({r["delivery"] for r in rows})
        grid = np.full((len(A), len(D)), np.nan)
        for r in rows:
            grid[A.index(r["assembly"]), D.index(r["delivery"])] = r["runtime_s"]
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.8), dpi=120)
        im = a1.imshow(grid, origin="lower", cmap="viridis_r")
        a1.set_xticks(range(len(D)), [str(d) for d in D])
        a1.set_yticks(range(len(A)), [str(a) for a in A])
        a1.set_xlabel("delivery robots")
        a1.set_ylabel("assembly robots")
        a1.set_title("mean runtime [s] (completed trials)")
        lo, hi = np.nanmin(grid), np.nanmax(grid)
        for i in range(len(A)):
            for j in range(len(D)):
                if math.isfinite(grid[i, j]):
                    light = hi > lo and (grid[i, j] - lo) / (hi - lo) < 0.5  # viridis_r: low = yellow
                    a1.text(j, i, f"{grid[i, j]:.0f}", ha="center", va="center", color="k" if light else "w", fontsize=8)
                else:
                    a1.text(j, i, "not\ncompleted", ha="center", va="center", color="0.4", fontsize=7)
        fig.colorbar(im, ax=a1)
        for a in A:
            sel = [r for r in rows if r["assembly"] == a]
            a2.plot([r["delivery"] for r in sel], [r["assembly_util_pct"] for r in sel], "o-", label=f"{a} assm.: assembly util.")
            a2.plot([r["delivery"] for r in sel], [r["delivery_util_pct"] for r in sel], "s--", label=f"{a} assm.: delivery util.")
        a2.set_xlabel("delivery robots")
        a2.set_xticks(D)
        a2.set_ylabel("utilization [%]")
        a2.legend(fontsize=6, ncol=2)
        fig.tight_layout()
        fig.savefig(png)
        plt.close(fig)
    md = [f"# Sweep: team ratio, {name}", "", f"Made by `{command}`.", "",
          _md_table(["assembly", "delivery", "trials", "successes", "runtime [s]", "sd [s]", "assembly util. %",
                     "delivery util. %", "overall util. %", "robot-seconds", "failures"],
                    [[r["assembly"], r["delivery"], r["trials"], r["successes"], _f(r["runtime_s"]), _f(r["runtime_std_s"]),
                      _f(r["assembly_util_pct"]), _f(r["delivery_util_pct"]), _f(r["overall_util_pct"]),
                      _f(r["robot_seconds"], 0), r["failures"] or "-"] for r in rows]), "",
          "Runtime and utilizations over the trials that placed every part; robot-seconds = runtime x team size "
          "(the cost of the team).", "", f"![plot]({png.name})", ""]
    return [write_text_atomic(out / f"sweep-team-{name}.md", "\n".join(md)), csv_path, png]


def derive_failures(records: Sequence[Mapping[str, Any]], out: Path, command: str) -> list[Path]:
    """Per failure trial: who stopped when, and the runtime it cost against the baseline."""
    from youbotsim.experiments import stats
    from youbotsim.experiments.records import completed, write_text_atomic
    from youbotsim.experiments.reports import _f, _md_table

    base = [r for r in records if r["spec"]["group"] == "baseline"]
    fails = [r for r in records if r["spec"]["group"] == "fail"]
    b = stats.summarize([r["runtime_s"] for r in base if completed(r)])
    rows = []
    for r in fails:
        t = r["spec"]["tags"]
        done = completed(r)
        rows.append({"trial": r["spec"]["trial"], "seed": r["spec"]["seed"], "robot": t["robot"], "role": t["role"],
                     "t_kill_s": float(t["t_kill"]), "success": bool(r.get("success")),
                     "runtime_s": r["runtime_s"] if done else math.nan,
                     "cost_s": (r["runtime_s"] - b.mean) if done and math.isfinite(b.mean) else math.nan,
                     "failure": r.get("failure") or ""})
    fields = ["trial", "seed", "robot", "role", "t_kill_s", "success", "runtime_s", "cost_s", "failure"]
    name = _blueprint_stem(records)
    csv_path = _write_csv(out / f"sweep-failures-{name}.csv", fields, rows)
    png = out / f"sweep-failures-{name}.png"
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 3.6), dpi=120)
    for role, mk in (("delivery", "o"), ("assembly", "s")):
        sel = [r for r in rows if r["role"] == role]
        ax.scatter([r["t_kill_s"] for r in sel if r["success"]], [r["cost_s"] for r in sel if r["success"]],
                   marker=mk, label=f"{role} robot killed")
        ax.scatter([r["t_kill_s"] for r in sel if not r["success"]], [0.0 for r in sel if not r["success"]],
                   marker="x", color="k", label=f"{role}: not completed" if any(not r["success"] for r in sel) else None)
    ax.axhline(0, color="0.6", lw=0.8)
    ax.set_xlabel("time the robot stopped [s]")
    ax.set_ylabel("extra runtime vs baseline [s]")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(png)
    plt.close(fig)
    summary = []
    for role in ("delivery", "assembly"):
        sel = [r for r in rows if r["role"] == role]
        if sel:
            c = stats.summarize([r["cost_s"] for r in sel if r["success"]])
            k = sum(1 for r in sel if r["success"])
            summary.append([role, len(sel), k, _f(c.mean), _f(c.std),
                            "-" if not math.isfinite(c.ci_low) else f"{_f(c.ci_low)} … {_f(c.ci_high)}"])
    md = [f"# Sweep: a robot killed at a random time, {name}", "", f"Made by `{command}`.", "",
          f"Baseline (no failure): {b.n} completed of {len(base)}, runtime {_f(b.mean)} s (sd {_f(b.std)}).", "",
          _md_table(["role killed", "trials", "completed", "extra runtime [s]", "sd [s]", "95 % CI [s]"], summary), "",
          _md_table(["trial", "seed", "robot", "role", "stopped at [s]", "success", "runtime [s]", "extra [s]", "failure"],
                    [[r["trial"], r["seed"], r["robot"], r["role"], _f(r["t_kill_s"]), "Y" if r["success"] else "N",
                      _f(r["runtime_s"]), _f(r["cost_s"]), r["failure"].replace("|", "/")] for r in rows]), "",
          f"![plot]({png.name})", ""]
    return [write_text_atomic(out / f"sweep-failures-{name}.md", "\n".join(md)), csv_path, png]


# ============================================================================ CLI
def add_arguments(p: argparse.ArgumentParser) -> None:
    from youbotsim.cli.reproduce import add_executor_arguments

    p.add_argument("name", choices=SWEEPS, metavar="NAME", help="one of " + ", ".join(SWEEPS))
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (records/ and the tables)")
    p.add_argument("--trials", type=bounded_int("trials"), default=None, metavar="N",
                   help=help_with_bound("trials per point", "trials"))
    p.add_argument("--seed", type=integer, default=None, metavar="S",
                   help=help_with_bound("seed of the first trial", "seed"))
    p.add_argument("--values", nargs="+", default=None, metavar="V",
                   help=help_with_bound("handoff-tolerance: the values [m]; how many", "sweep_values"))
    p.add_argument("--parameter", default=None, metavar="NAME",
                   help="handoff-tolerance: the skill parameter swept (default handoff_position_tolerance)")
    p.add_argument("--blueprint", type=path_text, default=None, metavar="BP", help="team, failures: blueprint name or path")
    p.add_argument("--assembly", default=None, metavar="RANGE",
                   help=help_with_bound("team: e.g. 1..4; failures: a number; robots", "robots_per_role"))
    p.add_argument("--delivery", default=None, metavar="RANGE",
                   help=help_with_bound("team: e.g. 1..4; failures: a number; robots", "robots_per_role"))
    p.add_argument("--baseline", type=integer, default=None, metavar="N",
                   help=help_with_bound("failures: trials without a failure", "baseline"))
    p.add_argument("--window", default=None, metavar="T0,T1",
                   help=f"failures: kill times drawn in [T0, T1] s (0 <= T0 < T1 <= {SIM_TIME_MAX:g})")
    p.add_argument("--roles", default=None, metavar="ROLES", help="failures: roles to kill, e.g. delivery,assembly")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", dest="overrides",
                   help="fixed parameter for every trial, after the calibration (e.g. "
                        "localization.position_noise_m=0.005; agent.delivery=P also picks P's calibration); "
                        "repeatable")
    p.add_argument("--report-only", action="store_true", help="only derive the table from existing records")
    add_executor_arguments(p)
    sweep_blueprints.add_arguments(p)


#: the flags each sweep takes, besides ``--out``, ``--set``, ``--report-only`` and the executor's
SWEEP_FLAGS = {
    "handoff-tolerance": ("trials", "seed", "values", "parameter"),
    "team": ("trials", "seed", "blueprint", "assembly", "delivery"),
    "failures": ("trials", "seed", "blueprint", "assembly", "delivery", "baseline", "window", "roles"),
    "blueprints": ("seed", "count", "big", "max_time"),
}


def check_sweep_flags(args: argparse.Namespace) -> None:
    """Refuse a flag that the named sweep does not take (it would be ignored without a word,
    e.g. ``sweep team --count 5`` running the team sweep's default trials).

    Raises:
        ConfigError: the first such flag, naming the sweeps that take it.
    """
    takes = SWEEP_FLAGS[args.name]
    for dest in dict.fromkeys(d for flags in SWEEP_FLAGS.values() for d in flags):
        given = getattr(args, dest, None) is False if dest == "big" else getattr(args, dest, None) is not None
        if given and dest not in takes:
            flag = "--no-big" if dest == "big" else "--" + dest.replace("_", "-")
            others = [n for n, flags in SWEEP_FLAGS.items() if dest in flags]
            shown = ", ".join("--no-big" if d == "big" else "--" + d.replace("_", "-") for d in takes)
            raise ConfigError(flag, None, f"is not a flag of sweep {args.name} (only sweep {' and '.join(others)} "
                                          f"{'takes' if len(others) == 1 else 'take'} it); sweep {args.name} takes {shown}")


def build_specs(args: argparse.Namespace) -> list[Any]:
    """The sweep's specs from the flags and ``experiments/sweeps.yaml``."""
    from youbotsim.skills.params import parse_set_pairs

    pairs = parse_set_pairs(getattr(args, "overrides", []) or [])
    check_trial_overrides(pairs)
    defaults, cal = sweep_defaults(protocol=pairs.get("agent.delivery"))  # that protocol's calibration
    cal = tuple(cal) + tuple(pairs.items())
    d = defaults.get(args.name, {}) or {}
    trials = _count(args.trials or d.get("trials", 1), "trials", "--trials")
    seed = _count(args.seed if args.seed is not None else d.get("seed", 0), "seed", "--seed")
    if args.name == "handoff-tolerance":
        from youbotsim.experiments.handoff import refuse_agent_keys

        refuse_agent_keys([k for k in pairs if k != "agent.delivery"])  # that one picks the calibration
        param = args.parameter or d.get("parameter", DEFAULT_HANDOFF_PARAMETER)
        values = _floats(args.values if args.values is not None else [str(v) for v in d.get("values", [])], "--values")
        seen = [f"{v:g}" for v in values]  # the trial ids name the value as %g
        dup = next((v for k, v in enumerate(seen) if v in seen[:k]), None)
        if dup is not None:
            raise ConfigError("--values", dup, "is given twice (each value is one point of the sweep)")
        specs = handoff_specs(param, values, trials, seed, cal)
        _check_values(param, values, cal)
    elif args.name == "team":
        bp = _blueprint(args.blueprint or d.get("blueprint", "tower"))
        a = parse_range(args.assembly if args.assembly is not None else ",".join(map(str, d.get("assembly", [1]))), "--assembly")
        dl = parse_range(args.delivery if args.delivery is not None else ",".join(map(str, d.get("delivery", [1]))), "--delivery")
        _check_physical(bp, max(a) + max(dl))
        specs = team_specs(bp, a, dl, trials, seed, cal)
    else:
        bp = _blueprint(args.blueprint or d.get("blueprint", "tower"))
        n_a = parse_range(str(args.assembly if args.assembly is not None else d.get("assembly", 2)), "--assembly")
        n_d = parse_range(str(args.delivery if args.delivery is not None else d.get("delivery", 2)), "--delivery")
        if len(n_a) != 1 or len(n_d) != 1:
            raise ConfigError("--assembly/--delivery", None, "failures takes one team size, e.g. --assembly 2 --delivery 2")
        window = _floats([args.window] if args.window else [str(x) for x in d.get("window", [30, 400])], "--window")
        if len(window) != 2 or not 0 <= window[0] < window[1] <= SIM_TIME_MAX:
            raise ConfigError("--window", None, f"expected T0,T1 with 0 <= T0 < T1 <= {SIM_TIME_MAX:g} s, got {window}")
        roles = [r.strip() for r in args.roles.split(",")] if args.roles is not None else list(d.get("roles", ["delivery"]))
        baseline = _count(args.baseline if args.baseline is not None else d.get("baseline", 1), "baseline", "--baseline")
        _check_physical(bp, n_a[0] + n_d[0])
        specs = failure_specs(bp, n_a[0], n_d[0], trials, baseline, window, roles, seed, cal)
    for s in specs[:1]:
        s.trial_config()  # validates the calibration and the team before anything runs
    return specs


def _check_values(parameter: str, values: Sequence[float], calibration: Sequence[tuple[str, str]]) -> None:
    """Every value of a handoff-tolerance sweep is one ``parameter`` takes: an error names
    ``--values`` and the value (not a ``--set`` the user never gave), before anything runs."""
    from youbotsim.experiments.handoff import handoff_parameters

    handoff_parameters(tuple(calibration))  # the calibration and --set alone: their own errors
    for v in values:
        try:
            handoff_parameters(tuple(calibration) + ((parameter, repr(float(v))),))
        except ConfigError as exc:
            if exc.message.startswith("unknown parameter"):
                raise ConfigError("--parameter", parameter, exc.message) from None
            raise ConfigError("--values", f"{parameter}={v:g}", exc.message) from None


def _check_physical(blueprint: str, robots: int) -> None:
    """The sweep's blueprint (repository-relative path) can be built for ``robots`` robots."""
    from youbotsim.blueprint import check_physical, load_blueprint
    from youbotsim.experiments.paths import REPO

    path = Path(blueprint)
    check_physical(load_blueprint(path if path.is_absolute() else REPO / path), robots)


def run(args: argparse.Namespace) -> int:
    import shlex
    import sys

    from youbotsim.cli.reproduce import check_executor
    from youbotsim.experiments.pool import run_trials
    from youbotsim.experiments.records import load_records
    from youbotsim.outputs import check_output_dir

    check_sweep_flags(args)
    if args.name == "blueprints":
        return sweep_blueprints.run(args)
    specs = build_specs(args)
    out = Path(args.out)
    records_dir = out / "records"
    if not args.report_only:
        check_executor(args)
    check_output_dir(args.out, "--out")  # records and tables: before any trial runs
    if not args.report_only:
        summary = run_trials(specs, records_dir, jobs=args.jobs, executor=args.executor, ray_address=args.ray_address,
                             progress=not args.quiet, desc=f"sweep {args.name}", force=args.force,
                             states=not args.no_states)
        sys.stdout.write(f"{len(summary.ran)} trials run, {len(summary.skipped)} reused, "
                         f"{len(summary.failed)} failed ({len(summary.crashed)} crashed) in {summary.wall_time:.1f} s\n")
    records = load_records(records_dir, specs[0].experiment, specs)
    command = "youbotsim sweep " + " ".join(shlex.quote(a) for a in sys.argv[2:]) if sys.argv[1:2] == ["sweep"] \
        else f"youbotsim sweep {args.name} --out {args.out}"
    derive = {"handoff-tolerance": derive_handoff_tolerance, "team": derive_team, "failures": derive_failures}[args.name]
    paths = derive(records, out, command)
    sys.stdout.write(f"sweep {args.name}: {', '.join(str(p) for p in paths)}\n")
    return 0
