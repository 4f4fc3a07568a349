"""The outage sweep: Table III's claim over a range of return times (``experiments/outage_return.yaml``).

An experiment (``report: outage_sweep``) with a ``control`` group and outage groups (each with its own supply
rules, e.g. ``red_cube:out_after_first_placed,return+120``). For each outage group against the
control: the runtime difference [s] with its 95 % CI and Welch's unequal-variance t-test, the
utilizations, how long the reds were out and what the assembly robot placed meanwhile, and the
placement orders (``B`` blue, ``R`` red) with how often each occurred. Everything is derived
from the trial records.
"""

from __future__ import annotations

import math
from collections import Counter
from typing import Any, Mapping, Sequence

from youbotsim.errors import ConfigError
from youbotsim.experiments import stats
from youbotsim.experiments.config import Experiment
from youbotsim.experiments.records import completed, robots_by_role


def is_outage_sweep(exp: Experiment) -> bool:
    """The config asks for this report (``report: outage_sweep``)."""
    return exp.report == "outage_sweep"


def _util(recs: Sequence[Mapping[str, Any]], role: str) -> list[float]:
    return [100.0 * x["utilization"] for r in recs for x in robots_by_role(r, role) if x.get("utilization") is not None]


def outage_window(record: Mapping[str, Any]) -> tuple[float | None, float | None, str]:
    """When the record's first rule ran a type out and when it came back [s], and the types'
    initials of the parts placed in between."""
    log = record.get("supply_log") or []
    t_out = next((e["t"] for e in log if not e.get("available")), None)
    t_back = next((e["t"] for e in log if t_out is not None and e["t"] > t_out and e.get("available")), None)
    if t_out is None:
        return None, None, ""
    end = t_back if t_back is not None else math.inf
    short = {"blue_cube": "B", "red_cube": "R"}
    placed = sorted((p["placed_at"], short.get(p["type"], p["type"][:1])) for p in record.get("parts", [])
                    if p.get("placed_at") is not None and t_out < p["placed_at"] <= end)
    return t_out, t_back, "".join(s for _, s in placed)


def _orders(recs: Sequence[Mapping[str, Any]]) -> str:
    from youbotsim.experiments.reports import placement_order

    c = Counter(placement_order(r) for r in recs)
    return ", ".join(f"{o} ×{n}" for o, n in sorted(c.items(), key=lambda kv: (-kv[1], kv[0])))


def _csv(metric: str, group: str, mean: float, n: int, **kw: Any) -> dict[str, Any]:
    row = {"metric": metric, "group": group, "paper_mean": math.nan, "paper_std": math.nan, "paper_n": 0,
           "ours_mean": mean, "ours_std": math.nan, "ours_ci_low": math.nan, "ours_ci_high": math.nan,
           "ours_n": n, "target": "", "met": ""}
    row.update(kw)
    return row


def _group_row(g: str, rule: str, recs: Sequence[Mapping[str, Any]], ctrl_rt: list[float]) -> tuple[list[Any], list[dict[str, Any]]]:
    """One table row and the CSV rows of a group (against the control's runtimes)."""
    done = [r for r in recs if completed(r)]
    rt = [r["runtime_s"] for r in done]
    s = stats.summarize(rt) if rt else None
    ua, ud = _util(done, "assembly"), _util(done, "delivery")
    windows = [outage_window(r) for r in done]
    out_s = [b - a for a, b, _ in windows if a is not None and b is not None]
    during = Counter(w for a, _, w in windows if a is not None)
    mean_a = stats.summarize(ua).mean if ua else math.nan
    mean_d = stats.summarize(ud).mean if ud else math.nan
    csv = [_csv("runtime_s", g, s.mean if s else math.nan, len(rt), ours_std=s.std if s else math.nan),
           _csv("assembly_util_pct", g, mean_a, len(ua)), _csv("delivery_util_pct", g, mean_d, len(ud))]
    diff = ci = p = "-"
    if g != "control":
        try:
            w = stats.welch_test(rt, ctrl_rt)
            diff, ci = f"{w.diff:+.1f}", f"{w.ci_low:+.1f} … {w.ci_high:+.1f}"
            p = f"{w.p:.3f} ({'significant' if w.significant() else 'no significant difference'})"
            small = abs(w.diff) < 0.05 * stats.summarize(ctrl_rt).mean
            csv += [_csv("outage_minus_control_s", g, w.diff, len(rt), ours_ci_low=w.ci_low, ours_ci_high=w.ci_high,
                         target="under 5 % of the control's runtime", met="yes" if small else "no"),
                    _csv("welch_p_runtime_s", g, w.p, len(rt), target="p >= 0.05 (paper's claim)",
                         met="no" if w.significant() else "yes")]
        except ConfigError:
            p = "too few trials"
    row = [g, rule or "full supply", f"{len(done)}/{len(recs)}",
           (f"{stats.format_mss(s.mean)} ± {s.std:.1f} s" if math.isfinite(s.std) else f"{stats.format_mss(s.mean)} s")
           if s else "-", diff, ci, p,
           f"{mean_a:.1f} / {mean_d:.1f}" if ua and ud else "-",
           f"{stats.summarize(out_s).mean:.0f}" if out_s else "-",
           ", ".join(f"{k or '-'} ×{n}" for k, n in sorted(during.items())) or "-", _orders(recs)]
    return row, csv


def derive_outage_sweep(exp: Experiment, records: Sequence[Mapping[str, Any]], command: str) -> Any:
    """The report (:class:`~youbotsim.experiments.reports.Report`) of an outage sweep."""
    from youbotsim.experiments.reports import Report, _header, _md_table

    by_group = {g.name: [r for r in records if r["spec"]["group"] == g.name] for g in exp.groups}
    ctrl_rt = [r["runtime_s"] for r in by_group["control"] if completed(r)]
    rows, csv_rows = [], []
    for g in exp.groups:
        row, csv = _group_row(g.name, "; ".join(g.supply), by_group[g.name], ctrl_rt)
        rows.append(row)
        csv_rows += csv
    lines = _header(exp, records, command)
    lines += ["## Outage minus control, by return time", "",
              "Welch's unequal-variance t-test, two-sided, alpha = 0.05, on the runtimes of the trials that "
              "placed every part; difference = group minus control [s]. 'out [s]' is how long the type was "
              "out (from the first red placed to its return); 'placed while out' the parts placed in that "
              "window (B blue, R red), with how many trials did so.", "",
              _md_table(["group", "supply", "completed", "runtime (mean ± sd)", "difference [s]", "95 % CI [s]",
                         "p", "util. assembly / delivery %", "out [s]", "placed while out", "placement orders"], rows),
              ""]
    c = stats.summarize(ctrl_rt).mean if ctrl_rt else math.nan
    if ctrl_rt:
        lines += [f"The issue's target for the claim: difference under 5 % of the control's runtime, "
                  f"{0.05 * c:.1f} s here.", ""]
    return Report(exp.name, "\n".join(lines) + "\n", csv_rows)


__all__ = ["derive_outage_sweep", "is_outage_sweep", "outage_window"]
