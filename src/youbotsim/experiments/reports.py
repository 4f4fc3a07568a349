"""Tables and plots of the experiments, derived from the trial records only.

Each ``derive_*`` function takes the experiment, its records (:func:`youbotsim.experiments.records.load_records`)
and the paper's figures, and returns a :class:`Report`: the Markdown page (per-trial table,
then the paper's figure beside ours with means, standard deviations and our 95 % intervals,
and whether each target below is met) and the CSV rows of the comparison.
:func:`write_report` writes ``DIR/NAME.md`` and ``DIR/NAME.csv``. Nothing here runs a trial,
so a table can be rebuilt from the records at any time.

Targets: mean runtime within ±15 % of the paper's, utilizations within ±6
percentage points, success rates in 80-100 %, handoff success 95-99.5 % over >= 100 attempts.
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

from youbotsim.experiments import stats
from youbotsim.errors import ConfigError
from youbotsim.experiments.config import Experiment
from youbotsim.experiments.records import completed, robots_by_role

RUNTIME_TOLERANCE = 0.15      # relative
UTIL_TOLERANCE = 6.0          # percentage points
SUCCESS_RANGE = (0.80, 1.00)
HANDOFF_RANGE = (0.95, 0.995)
HANDOFF_MIN_ATTEMPTS = 100

CSV_FIELDS = ("metric", "group", "paper_mean", "paper_std", "paper_n", "ours_mean", "ours_std",
              "ours_ci_low", "ours_ci_high", "ours_n", "target", "met")


@dataclass
class Report:
    """A derived table.

    Attributes:
        name: the experiment.
        markdown: the page.
        rows: CSV rows (keys :data:`CSV_FIELDS`).
        files: other files written (plots).
    """

    name: str
    markdown: str
    rows: list[dict[str, Any]] = field(default_factory=list)
    files: list[str] = field(default_factory=list)


def write_report(report: Report, out_dir: str | os.PathLike[str]) -> tuple[Path, Path]:
    """Write ``out_dir/NAME.md`` and ``out_dir/NAME.csv``; return their paths."""
    from youbotsim.experiments.records import write_text_atomic

    import io

    d = Path(out_dir)
    md = write_text_atomic(d / f"{report.name}.md", report.markdown)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=CSV_FIELDS, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for row in report.rows:
        w.writerow({k: _csv_value(row.get(k)) for k in CSV_FIELDS})
    cs = write_text_atomic(d / f"{report.name}.csv", buf.getvalue())
    return md, cs


def _csv_value(v: Any) -> Any:
    if isinstance(v, float):
        return "" if not math.isfinite(v) else f"{v:.6g}"
    if v is None:
        return ""
    return v


# ============================================================================ formatting
def _f(v: float | None, nd: int = 1) -> str:
    if v is None or not math.isfinite(v):
        return "-"
    return f"{v:.{nd}f}"


def _pct(v: float | None) -> str:
    return _f(None if v is None else 100.0 * v, 1)


def _md_table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    for r in rows:
        out.append("| " + " | ".join(str(c) for c in r) + " |")
    return "\n".join(out)


def _met(v: bool | None) -> str:
    return "-" if v is None else ("yes" if v else "**no**")


# ============================================================================ metric rows
def _row(metric: str, group: str, paper: Sequence[float], ours: Sequence[float | None], target: str,
         met: bool | None, scale: float = 1.0) -> dict[str, Any]:
    p = stats.summarize(paper)
    o = stats.summarize([None if v is None else v * scale for v in ours])
    return {"metric": metric, "group": group, "paper_mean": p.mean, "paper_std": p.std, "paper_n": p.n,
            "ours_mean": o.mean, "ours_std": o.std, "ours_ci_low": o.ci_low, "ours_ci_high": o.ci_high,
            "ours_n": o.n, "target": target, "met": "" if met is None else ("yes" if met else "no")}


def runtime_row(group: str, paper_s: Sequence[float], records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Mean runtime of the trials that placed every part vs the paper's (all its trials)."""
    ours = [r["runtime_s"] for r in records if completed(r) and r.get("runtime_s") is not None]
    pm = stats.summarize(paper_s).mean
    om = stats.summarize(ours).mean
    met = None if not ours else abs(om - pm) <= RUNTIME_TOLERANCE * pm
    return _row("runtime_s", group, paper_s, ours, f"within ±{100 * RUNTIME_TOLERANCE:.0f} % of {pm:.0f} s", met)


def util_row(metric: str, group: str, paper_pct: Sequence[float], ours_frac: Sequence[float | None]) -> dict[str, Any]:
    """A utilization [%] vs the paper's."""
    pm = stats.summarize(paper_pct).mean
    om = stats.summarize(ours_frac).mean * 100.0
    met = None if not math.isfinite(om) else abs(om - pm) <= UTIL_TOLERANCE
    return _row(metric, group, paper_pct, ours_frac, f"within ±{UTIL_TOLERANCE:.0f} pp of {pm:.1f} %", met, scale=100.0)


def success_row(group: str, paper_success: Sequence[bool], records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Success rate with the Wilson interval vs the paper's."""
    n = len(records)
    k = sum(1 for r in records if r.get("success"))
    w = stats.wilson_interval(k, n)
    pk = sum(1 for s in paper_success if s)
    pn = len(paper_success)
    met = None if n == 0 else SUCCESS_RANGE[0] <= w.rate <= SUCCESS_RANGE[1]
    return {"metric": "success_rate_pct", "group": group,
            "paper_mean": 100.0 * pk / pn if pn else math.nan, "paper_std": math.nan, "paper_n": pn,
            "ours_mean": 100.0 * w.rate, "ours_std": math.nan, "ours_ci_low": 100.0 * w.ci_low,
            "ours_ci_high": 100.0 * w.ci_high, "ours_n": n,
            "target": f"{100 * SUCCESS_RANGE[0]:.0f}-{100 * SUCCESS_RANGE[1]:.0f} %",
            "met": "" if met is None else ("yes" if met else "no")}


def _comparison_md(rows: Sequence[Mapping[str, Any]], with_group: bool = False) -> str:
    header = (["group"] if with_group else []) + ["metric", "paper mean", "paper sd", "ours mean", "ours sd",
                                                 "ours 95 % CI", "n (paper / ours)", "target", "met"]
    out = []
    for r in rows:
        rt = r["metric"] == "runtime_s"
        fmt = (lambda v: stats.format_mss(v)) if rt else (lambda v: _f(v))
        sd = (lambda v: _f(v, 1) + " s") if rt else (lambda v: _f(v))
        ci = "-" if not math.isfinite(r["ours_ci_low"]) else f"{fmt(r['ours_ci_low'])} … {fmt(r['ours_ci_high'])}"
        met = "-" if r["met"] == "" else ("yes" if r["met"] == "yes" else "**no**")
        out.append(([r["group"]] if with_group else []) + [
            r["metric"], fmt(r["paper_mean"]), sd(r["paper_std"]) if math.isfinite(r["paper_std"]) else "-",
            fmt(r["ours_mean"]), sd(r["ours_std"]) if math.isfinite(r["ours_std"]) else "-", ci,
            f"{r['paper_n']} / {r['ours_n']}", r["target"], met])
    return _md_table(header, out)


def _trial_rows(records: Sequence[Mapping[str, Any]], n_a: int, n_d: int) -> tuple[list[str], list[list[Any]]]:
    header = ["trial", "seed", "runtime (M:SS)"] + [f"assm. {i + 1} util. %" for i in range(n_a)] + \
             [f"del. {i + 1} util. %" for i in range(n_d)] + ["handoffs", "order", "success", "failure"]
    rows = []
    for r in records:
        a = robots_by_role(r, "assembly")
        d = robots_by_role(r, "delivery")
        h = r.get("handoffs", {})
        rows.append([r["spec"]["trial"], r["spec"]["seed"],
                     stats.format_mss(r["runtime_s"]) if r.get("runtime_s") is not None else "-"]
                    + [_pct(a[i]["utilization"]) if i < len(a) else "-" for i in range(n_a)]
                    + [_pct(d[i]["utilization"]) if i < len(d) else "-" for i in range(n_d)]
                    + [f"{h.get('successes', 0)}/{h.get('attempts', 0)}", placement_order(r),
                       "Y" if r.get("success") else "N", (r.get("failure") or "").replace("|", "/")])
    return header, rows


def placement_order(record: Mapping[str, Any]) -> str:
    """Initials of the placed parts' types in placement order (``B`` blue, ``R`` red, ``b`` beam...)."""
    placed = [p for p in record.get("parts", []) if p.get("placed_at") is not None]
    placed.sort(key=lambda p: p["placed_at"])
    short = {"blue_cube": "B", "red_cube": "R", "beam": "b"}
    return "".join(short.get(p["type"], p["type"][:1]) for p in placed)


def _util_values(records: Sequence[Mapping[str, Any]], role: str, index: int | None) -> list[float | None]:
    out: list[float | None] = []
    for r in records:
        rs = robots_by_role(r, role)
        if index is None:
            out.extend(x["utilization"] for x in rs)
        elif index < len(rs):
            out.append(rs[index]["utilization"])
    return out


def _paper_list(v: Any, index: int | None) -> list[float]:
    """Values of the paper's per-trial utilization ``v`` (a number or a list per robot)."""
    if isinstance(v, list):
        return [float(x) for x in v] if index is None else [float(v[index])]
    return [float(v)]


def _header(exp: Experiment, records: Sequence[Mapping[str, Any]], command: str) -> list[str]:
    lines = [f"# {exp.title}", "", f"Made by `{command}` from {len(records)} trial records "
             f"(`records/{exp.name}/`); blueprint `{exp.blueprint}`, team {exp.n_assembly} + {exp.n_delivery}."]
    if exp.protocol:
        lines.append(f"Delivery protocol `{exp.protocol}`.")
    if exp.calibration:
        sets = ", ".join(f"`{k}={v}`" for k, v in exp.overrides) or "none"
        which = f" for `{exp.protocol}`" if exp.protocol else ""
        lines.append(f"Calibration `{exp.calibration}`{which} (fitted on Table I only): {sets}.")
    versions = sorted({f"{(r.get('provenance') or {}).get('commit')}"
                       + (" + uncommitted changes" if (r.get("provenance") or {}).get("modified") else "")
                       for r in records if r.get("provenance")})
    if versions:
        lines.append(f"Code: {', '.join(versions)}.")
    crashed = [r["spec"]["trial"] for r in records if r.get("crashed")]
    if crashed:
        lines.append(f"Crashed trials (counted as failures): {', '.join(crashed)}.")
    lines.append("")
    return lines


# ============================================================================ Tables I and II
def derive_team_table(exp: Experiment, records: Sequence[Mapping[str, Any]], paper: Mapping[str, Any],
                      command: str) -> Report:
    """Table I or II: per-trial runtimes and utilizations, the paper's beside ours."""
    p_trials = paper.get("trials", [])
    n_a, n_d = exp.n_assembly, exp.n_delivery
    lines = _header(exp, records, command)
    header, rows = _trial_rows(records, n_a, n_d)
    lines += ["## Our trials", "", _md_table(header, rows), ""]
    cmp_rows = [runtime_row("", [stats.parse_mss(t["runtime"]) for t in p_trials], records)]
    done = [r for r in records if completed(r)]  # a stalled trial's utilization means nothing
    for role, key, n in (("assembly", "assembly_util", n_a), ("delivery", "delivery_util", n_d)):
        if n > 1:
            for i in range(n):
                cmp_rows.append(util_row(f"{role}_{i + 1}_util_pct", "",
                                         [x for t in p_trials for x in _paper_list(t[key], i)],
                                         _util_values(done, role, i)))
        cmp_rows.append(util_row(f"{role}_util_pct", "", [x for t in p_trials for x in _paper_list(t[key], None)],
                                 _util_values(done, role, None)))
    cmp_rows.append(success_row("", [bool(t.get("success", True)) for t in p_trials], records))
    lines += ["## The paper beside ours", "", _comparison_md(cmp_rows), ""]
    lines += _notes(records)
    return Report(exp.name, "\n".join(lines) + "\n", cmp_rows)


def _notes(records: Sequence[Mapping[str, Any]]) -> list[str]:
    n_done = sum(1 for r in records if completed(r))
    a = sum(r.get("handoffs", {}).get("attempts", 0) for r in records)
    k = sum(r.get("handoffs", {}).get("successes", 0) for r in records)
    wall = [r.get("wall", {}).get("wall_time_s") for r in records]
    ws = stats.summarize(wall)
    out = [f"Runtime and utilizations over the {n_done} trials that placed every part (the paper's means are over "
           f"all its trials; a stalled trial has neither a runtime nor a meaningful utilization). Runtime: simulated "
           f"seconds from deployment to the last placement. Utilization: share of the runtime a robot was busy with "
           f"a task rather than waiting, as the paper defines it. "
           f"Handoffs: {k}/{a} succeeded (ground truth).", ""]
    if ws.n:
        out += [f"Wall time per trial: mean {ws.mean:.1f} s (n = {ws.n}).", ""]
    return out


# ============================================================================ Table III
TABLE3_METRICS = (("runtime_s", None), ("assembly_util_pct", "assembly"), ("delivery_util_pct", "delivery"))


def derive_table3(exp: Experiment, records: Sequence[Mapping[str, Any]], paper: Mapping[str, Any],
                  command: str) -> Report:
    """Table III: control vs outage, the paper's beside ours, Welch's t-test of each metric."""
    groups = [g.name for g in exp.groups]
    if len(groups) != 2:
        raise ConfigError(exp.file, "groups", f"Table III needs exactly two groups (control, outage), got {groups}")
    paper_groups = {"control": paper.get("control", []), "outage": paper.get("experiment", [])}
    by_group = {g: [r for r in records if r["spec"]["group"] == g] for g in groups}
    lines = _header(exp, records, command)
    header, rows = _trial_rows(records, exp.n_assembly, exp.n_delivery)
    lines += ["## Our trials", "", _md_table(["group"] + header, [[r0.split("-")[0]] + r0_row for r0, r0_row in
                                                                   zip((x[0] for x in rows), rows)]), ""]
    cmp_rows = []
    for g in groups:
        pt = paper_groups.get(g, [])
        recs = by_group[g]
        cmp_rows.append(runtime_row(g, [stats.parse_mss(t["runtime"]) for t in pt], recs))
        done = [r for r in recs if completed(r)]
        cmp_rows.append(util_row("assembly_util_pct", g, [t["assembly_util"] for t in pt], _util_values(done, "assembly", None)))
        cmp_rows.append(util_row("delivery_util_pct", g, [t["delivery_util"] for t in pt], _util_values(done, "delivery", None)))
        cmp_rows.append(success_row(g, [True] * len(pt), recs))
    lines += ["## The paper beside ours", "", _comparison_md(cmp_rows, with_group=True), ""]

    def values(recs: Sequence[Mapping[str, Any]], metric: str) -> list[float]:
        if metric == "runtime_s":
            return [r["runtime_s"] for r in recs if completed(r)]
        role = "assembly" if metric.startswith("assembly") else "delivery"
        return [100.0 * u for u in _util_values([r for r in recs if completed(r)], role, None) if u is not None]

    def paper_values(g: str, metric: str) -> list[float]:
        pt = paper_groups.get(g, [])
        if metric == "runtime_s":
            return [stats.parse_mss(t["runtime"]) for t in pt]
        return [float(t["assembly_util" if metric.startswith("assembly") else "delivery_util"]) for t in pt]

    test_rows = []
    a, b = groups
    for metric, _ in TABLE3_METRICS:
        for who, va, vb in (("paper", paper_values(a, metric), paper_values(b, metric)),
                            ("ours", values(by_group[a], metric), values(by_group[b], metric))):
            try:
                w = stats.welch_test(vb, va)
            except ConfigError:
                test_rows.append([metric, who, "-", "-", "-", "-", "too few trials"])
                cmp_rows.append({"metric": f"welch_p_{metric}", "group": who, "target": "p >= 0.05", "met": "",
                                 "paper_mean": math.nan, "paper_std": math.nan, "paper_n": len(va),
                                 "ours_mean": math.nan, "ours_std": math.nan, "ours_ci_low": math.nan,
                                 "ours_ci_high": math.nan, "ours_n": len(vb)})
                continue
            verdict = "significant" if w.significant() else "no significant difference"
            test_rows.append([metric, who, _f(w.diff, 1), f"{_f(w.ci_low, 1)} … {_f(w.ci_high, 1)}", _f(w.t, 2),
                              _f(w.df, 1), f"{w.p:.3f} ({verdict})"])
            cmp_rows.append({"metric": f"welch_p_{metric}", "group": who, "paper_mean": math.nan, "paper_std": math.nan,
                             "paper_n": len(va), "ours_mean": w.p, "ours_std": math.nan, "ours_ci_low": w.ci_low,
                             "ours_ci_high": w.ci_high, "ours_n": len(vb), "target": "p >= 0.05 (paper's claim)",
                             "met": "yes" if not w.significant() else "no"})
    lines += [f"## The claim: no significant difference between {a} and {b}", "",
              f"Welch's unequal-variance t-test, two-sided, alpha = 0.05; difference = {b} minus {a} "
              "(runtime in s, utilizations in percentage points), over trials that placed every part.", "",
              _md_table(["metric", "data", "difference", "95 % CI", "t", "df", "p"], test_rows), "",
              "With 3 trials per group the test has little power: 'no significant difference' is weak evidence "
              "of no difference, for the paper's trials as for ours.", ""]
    order = [(r["spec"]["trial"], placement_order(r)) for r in by_group[b]]
    if order:
        lines += [f"Placement order in the {b} trials (B blue, R red): " + ", ".join(f"{t} {o}" for t, o in order)
                  + ". Algorithms 2 and 3: with the reds out, every blue is placed before the remaining reds.", ""]
    lines += _notes(records)
    return Report(exp.name, "\n".join(lines) + "\n", cmp_rows)


# ============================================================================ handoffs
def derive_handoffs(exp: Experiment, records_by_exp: Mapping[str, Sequence[Mapping[str, Any]]],
                    paper: Mapping[str, Any], command: str) -> Report:
    """Section X: handoff attempts and successes over the source experiments."""
    rows = []
    total_a = total_k = 0
    reasons: dict[str, int] = {}
    floor_a = floor_k = 0
    for name, recs in records_by_exp.items():
        # the paper counts handoffs "of the log cabin parts" (in the air); cubes handed over on
        # the floor are counted apart
        a = k = fa = fk = 0
        for r in recs:
            hl = r.get("handoffs", {}).get("list")
            if hl is None:  # a record without the list: its totals
                a += r.get("handoffs", {}).get("attempts", 0)
                k += r.get("handoffs", {}).get("successes", 0)
                continue
            for h in hl:
                if h.get("success") is None:
                    continue
                if h.get("on_floor"):
                    fa, fk = fa + 1, fk + bool(h["success"])
                else:
                    a, k = a + 1, k + bool(h["success"])
        floor_a, floor_k = floor_a + fa, floor_k + fk
        for r in recs:
            for h in r.get("handoffs", {}).get("list", []):
                if h.get("success") is False and not h.get("on_floor"):
                    why = h.get("truth_reason") or h.get("receiver_reason") or h.get("giver_reason") or "unknown"
                    why = str(why).split(":")[0]
                    reasons[why] = reasons.get(why, 0) + 1
        total_a += a
        total_k += k
        w = stats.wilson_interval(k, a)
        rows.append([name, len(recs), a, k, _pct(w.rate), f"{_pct(w.ci_low)} … {_pct(w.ci_high)}"])
    w = stats.wilson_interval(total_k, total_a)
    rows.append(["**all**", sum(len(v) for v in records_by_exp.values()), total_a, total_k, _pct(w.rate),
                 f"{_pct(w.ci_low)} … {_pct(w.ci_high)}"])
    pa, pk = int(paper.get("attempts", 0)), int(paper.get("successes", 0))
    pw = stats.wilson_interval(pk, pa) if pa else stats.wilson_interval(0, 0)
    met = None if total_a == 0 else (HANDOFF_RANGE[0] <= w.rate <= HANDOFF_RANGE[1] and total_a >= HANDOFF_MIN_ATTEMPTS)
    lines = [f"# {exp.title}", "", f"Made by `{command}` from the records of {', '.join(records_by_exp)}.", "",
             _md_table(["experiment", "trials", "attempts", "successes", "rate %", "95 % Wilson CI %"], rows), ""]
    cmp = {"metric": "handoff_success_pct", "group": "", "paper_mean": 100.0 * pw.rate, "paper_std": math.nan,
           "paper_n": pa, "ours_mean": 100.0 * w.rate, "ours_std": math.nan, "ours_ci_low": 100.0 * w.ci_low,
           "ours_ci_high": 100.0 * w.ci_high, "ours_n": total_a,
           "target": f"{100 * HANDOFF_RANGE[0]:.1f}-{100 * HANDOFF_RANGE[1]:.1f} % over >= {HANDOFF_MIN_ATTEMPTS} attempts",
           "met": "" if met is None else ("yes" if met else "no")}
    tower = {"metric": "p_tower_12_handoffs_pct", "group": "", "paper_mean": 100.0 * pw.rate ** 12 if pa else math.nan,
             "paper_std": math.nan, "paper_n": pa, "ours_mean": 100.0 * w.rate ** 12 if total_a else math.nan,
             "ours_std": math.nan, "ours_ci_low": 100.0 * w.ci_low ** 12 if total_a else math.nan,
             "ours_ci_high": 100.0 * w.ci_high ** 12 if total_a else math.nan, "ours_n": total_a,
             "target": "", "met": ""}
    lines += ["## The paper beside ours", "",
              _md_table(["metric", "paper", "paper 95 % CI", "ours", "ours 95 % CI", "attempts (paper / ours)", "target", "met"],
                        [[r["metric"], _f(r["paper_mean"]), f"{_pct(pw.ci_low)} … {_pct(pw.ci_high)}" if r is cmp else "-",
                          _f(r["ours_mean"]), f"{_f(r['ours_ci_low'])} … {_f(r['ours_ci_high'])}",
                          f"{pa} / {total_a}", r["target"] or "-", _met(None if r["met"] == "" else r["met"] == "yes")]
                         for r in (cmp, tower)]), "",
              "`p_tower_12_handoffs_pct`: the chance that all 12 handoffs of a tower succeed at that rate "
              "(the paper quotes 83.8 %, which is (112/114)^10; a 12-beam tower has 12 handoffs: 80.9 %).", ""]
    if floor_a:
        lines += [f"Not counted above: {floor_k} of {floor_a} cubes handed over on the floor succeeded (a 40 mm cube "
                  "has room for one gripper; the paper's Section X counts the log-cabin beams).", ""]
    if reasons:
        lines += ["Failed handoffs by reason: " + "; ".join(f"{k}: {v}" for k, v in sorted(reasons.items())) + ".", ""]
    return Report(exp.name, "\n".join(lines) + "\n", [cmp, tower])


# ============================================================================ Fig. 6
def busy_intervals(record: Mapping[str, Any], robot: str) -> list[tuple[float, float, str]]:
    """``(t0, t1, kind)`` of the robot's busy time: its activities minus their waiting phases."""
    try:
        from youbotsim.executor.team import WAIT_PHASES
    except ImportError:  # pragma: no cover
        WAIT_PHASES = ("wait_offer",)
    end = record.get("runtime_s") or 0.0
    out = []
    for a in record.get("activity_log", {}).get(robot, []):
        t0 = float(a["t0"])
        t1 = float(a["t1"]) if a.get("t1") is not None else end
        kind = str(a.get("kind", "")).split(":")[0]
        waits = sorted((float(p[1]), float(p[2])) for p in a.get("phases", []) if p[0] in WAIT_PHASES)
        cur = t0
        for w0, w1 in waits:
            if w0 > cur:
                out.append((cur, min(w0, t1), kind))
            cur = max(cur, w1)
        if t1 > cur:
            out.append((cur, t1, kind))
    return [(a, min(b, end), k) for a, b, k in out if min(b, end) > a]


KIND_COLOURS = {"travel": "#4c72b0", "fetch": "#55a868", "handoff": "#c44e52", "place": "#8172b2",
                "withdraw": "#ccb974", "recover": "#64b5cd"}


def activity_chart(record: Mapping[str, Any], path: str | os.PathLike[str], title: str = "") -> Path:
    """A PNG like the paper's Fig. 6: one row per robot, a bar wherever it was busy with a task."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    robots = list(record.get("robots", []))
    fig, ax = plt.subplots(figsize=(10.0, 1.3 + 0.6 * max(1, len(robots))), dpi=120)
    used = set()
    for i, r in enumerate(robots):
        for t0, t1, kind in busy_intervals(record, r["name"]):
            used.add(kind)
            ax.broken_barh([(t0, t1 - t0)], (i - 0.35, 0.7), facecolors=KIND_COLOURS.get(kind, "#777777"))
    ax.set_yticks(range(len(robots)))
    ax.set_yticklabels([f"{r['name']} ({r['role']}, {100 * r['utilization']:.1f} %)" for r in robots])
    ax.invert_yaxis()
    ax.set_xlabel("simulated time [s]")
    ax.set_xlim(0, max(1.0, float(record.get("runtime_s") or 0.0)))
    ax.set_title(title or "robot activity over time (bars: busy with a task; gaps: waiting)")
    ax.legend(handles=[Patch(color=KIND_COLOURS.get(k, "#777777"), label=k) for k in sorted(used)],
              loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    plt.close(fig)
    return out


def derive_fig6(exp: Experiment, record: Mapping[str, Any], paper: Mapping[str, Any], out_dir: str | os.PathLike[str],
                command: str) -> Report:
    """Fig. 6: the activity chart of one trial (PNG) and its utilizations beside the paper's trial."""
    png = activity_chart(record, Path(out_dir) / f"{exp.name}.png", exp.title)
    idx = exp.trial
    pt = paper.get("trials", [])
    p = pt[idx] if idx < len(pt) else {}
    rows = []
    lines = [f"# {exp.title}", "", f"Made by `{command}` from `records/{exp.of[0]}/{record['spec']['trial']}.json` "
             f"(seed {record['spec']['seed']}).", "", f"![activity chart]({png.name})", ""]
    for role, key in (("assembly", "assembly_util"), ("delivery", "delivery_util")):
        for i, r in enumerate(robots_by_role(record, role)):
            pv = _paper_list(p.get(key), i if isinstance(p.get(key), list) else None) if key in p else []
            rows.append({"metric": f"{role}_{i + 1}_util_pct", "group": "", "paper_mean": pv[0] if pv else math.nan,
                         "paper_std": math.nan, "paper_n": len(pv), "ours_mean": 100.0 * r["utilization"],
                         "ours_std": math.nan, "ours_ci_low": math.nan, "ours_ci_high": math.nan, "ours_n": 1,
                         "target": "", "met": ""})
    rows.insert(0, {"metric": "runtime_s", "group": "", "paper_mean": stats.parse_mss(p["runtime"]) if p else math.nan,
                    "paper_std": math.nan, "paper_n": 1 if p else 0, "ours_mean": record.get("runtime_s") or math.nan,
                    "ours_std": math.nan, "ours_ci_low": math.nan, "ours_ci_high": math.nan, "ours_n": 1,
                    "target": "", "met": ""})
    lines += [_md_table(["metric", f"paper (trial {idx + 1})", "ours"],
                        [[r["metric"], stats.format_mss(r["paper_mean"]) if r["metric"] == "runtime_s" else _f(r["paper_mean"]),
                          stats.format_mss(r["ours_mean"]) if r["metric"] == "runtime_s" else _f(r["ours_mean"])]
                         for r in rows]), "",
              f"Success: {'yes' if record.get('success') else 'no (' + str(record.get('failure')) + ')'}.", ""]
    return Report(exp.name, "\n".join(lines) + "\n", rows, [str(png)])


def _chart_not_measured(exp: Experiment, trial: str, records_dir: Path, out_dir: Path, command: str) -> Report:
    """A chart's page when its trial has no usable record (not run yet, or crashed): "not
    measured", as a table without records says; an older chart beside it is removed."""
    (out_dir / f"{exp.name}.png").unlink(missing_ok=True)
    nan = math.nan
    rows = [{"metric": "runtime_s", "group": "", "paper_mean": nan, "paper_std": nan, "paper_n": 0, "ours_mean": nan,
             "ours_std": nan, "ours_ci_low": nan, "ours_ci_high": nan, "ours_n": 0, "target": "", "met": ""}]
    lines = [f"# {exp.title}", "", f"Made by `{command}`.", "",
             f"Not measured: no usable record of `{trial}` under `{records_dir}` (the chart is drawn from it; "
             f"run `youbotsim reproduce {exp.name} --out {out_dir}` to make it).", ""]
    return Report(exp.name, "\n".join(lines) + "\n", rows, [])


# ============================================================================ dispatch
def build_report(name: str, out_dir: str | os.PathLike[str], *, trials: int | None = None, command: str = "",
                 folder: str | os.PathLike[str] | None = None, write: bool = True,
                 protocol: str | None = None) -> Report:
    """Derive experiment ``name``'s table from the records under ``out_dir/records`` and write
    ``out_dir/NAME.md`` and ``out_dir/NAME.csv`` (and the PNG of a chart).

    Args:
        trials: the ``--trials`` the records were made with (selects the same specs).
        folder: the folder of the experiment configs (default ``experiments/``).
        protocol: the delivery protocol the records were made with (None: the calibration's
            default; see :func:`~youbotsim.experiments.config.load_experiment`).

    Raises:
        ConfigError: an unknown experiment.
    """
    from youbotsim.experiments.config import experiment_path, load_experiment, load_paper_results
    from youbotsim.experiments.records import load_records
    from youbotsim.experiments.specs import trial_specs

    root = Path(out_dir)
    records_dir = root / "records"
    exp = load_experiment(experiment_path(name, folder), protocol=protocol)
    paper_all = load_paper_results(Path(folder) / "paper_results.yaml" if folder is not None else None)
    paper = paper_all.get(exp.paper, {}) if exp.paper else {}
    command = command or f"youbotsim reproduce {name} --out {root}"
    if exp.kind == "trials":
        recs = load_records(records_dir, exp.name, trial_specs(exp, trials))
        from youbotsim.experiments.outage import derive_outage_sweep, is_outage_sweep

        if is_outage_sweep(exp):
            report = derive_outage_sweep(exp, recs, command)
        elif exp.name == "table3" or len(exp.groups) == 2:
            report = derive_table3(exp, recs, paper, command)
        else:
            report = derive_team_table(exp, recs, paper, command)
    elif exp.kind == "aggregate":
        by_exp = {}
        for src in exp.of:
            sexp = load_experiment(experiment_path(src, folder), protocol=protocol)
            by_exp[src] = load_records(records_dir, src, trial_specs(sexp, trials))
        report = derive_handoffs(exp, by_exp, paper, command)
    else:
        sexp = load_experiment(experiment_path(exp.of[0], folder), protocol=protocol)
        spec = trial_specs(sexp)[exp.trial]
        recs = load_records(records_dir, sexp.name, [spec])
        if not recs or recs[0].get("crashed"):
            report = _chart_not_measured(exp, f"{sexp.name}/{spec.trial}", records_dir, root, command)
        else:
            report = derive_fig6(exp, recs[0], paper, root, command)
    if write:
        write_report(report, root)
    return report
