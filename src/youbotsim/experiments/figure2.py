"""The paper's Fig. 2 on the abstract simulator (no physics).

The airplane blueprint with 6 assembly and 6 delivery robots; the fuselage panels are
extinguished at t = 20 and replenished at t = 80. ``runs`` seeded runs use the original
(supply-unaware) algorithm and as many the supply-aware one (Algorithms 2 and 3). Run k of both
algorithms uses seed ``seed + k``. :func:`run_figure2` runs them and derives the averaged curves
and the paper's claims; :func:`write_figure2` writes:

- ``DIR/figure2.json``: every run's completion time and utilization, and the paper's three
  claims checked against our numbers (``claims``);
- ``DIR/figure2_raw.json``: every run's demanding-mass and available-work samples (the raw
  records the CSV and the plot are derived from);
- ``DIR/figure2.csv``: average demanding mass (eq. (2), what the assembly robots broadcast)
  and average available work (Σ τ of the placeable parts) over time per algorithm;
- ``DIR/figure2.png``: the plot like Fig. 2 (demanding mass, top) with the two vertical lines,
  and the available work below it.

Time unit: the paper's abstract time step. Placement of a part takes its blueprint τ (1 step for
frame members, 1.5 for seats and fins, 2 for skin panels); robots drive at 3 m per step; a
fetch and a handoff take 0.5 step each. The cache is 1 m beyond the airplane's -y wing tip, so a
delivery round trip is 2-4 steps, of the order of a placement, and the non-panel work cannot be
finished during the outage (as in the paper's Fig. 1b).
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from youbotsim.blueprint import Blueprint
from youbotsim.errors import ConfigError
from youbotsim.scheduling.ordering import resolve_priority
from youbotsim.sim.abstract import AbstractSim, SimResult, SupplyEvent, Timing
from youbotsim.team.agent import AgentConfig

#: the shipped blueprint of Fig. 2
BLUEPRINT = "airplane"
#: the part type that runs out
PANEL = "fuselage_panel"
#: the panels are extinguished at T_OUT and replenished at T_BACK [steps]
T_OUT, T_BACK = 20.0, 80.0
N_ASSEMBLY = N_DELIVERY = 6
#: period of the demanding-mass samples and of the averaged curves [steps]
SAMPLE_DT = 1.0
#: (name, supply_aware) of the two algorithms compared
ALGORITHMS = (("original", False), ("supply_aware", True))
#: the CSV's columns and the curves they hold
_CSV_COLUMNS = (
    ("original", "original:demanding_mass"),
    ("supply_aware", "supply_aware:demanding_mass"),
    ("original_work", "original:available_work"),
    ("supply_aware_work", "supply_aware:available_work"),
)


@dataclass
class Figure2:
    """The runs of Fig. 2 and what is derived from them.

    Attributes:
        blueprint: the blueprint run.
        runs: runs per algorithm; seed: seed of the first run; priority: f of eq. (2).
        records: one per run (algorithm, seed, completion, utilization, sampled curves).
        summary: per algorithm, completion time mean, sd and list [steps].
        curves: ``"<algorithm>:<metric>"`` -> the mean over runs at t = 0, 1, ... [steps].
        claims: the paper's three claims, measured (:func:`check_claims`).
    """

    blueprint: Blueprint
    runs: int
    seed: int
    priority: str
    records: list[dict[str, Any]]
    summary: dict[str, Any]
    curves: dict[str, list[float]]
    claims: dict[str, dict[str, Any]]


def simulate(bp: Blueprint, supply_aware: bool, seed: int, priority: str = "direct") -> SimResult:
    """One Fig. 2 run: returns the :class:`~youbotsim.sim.abstract.SimResult`."""
    n_panels = sum(1 for p in bp.parts if p.type == PANEL)
    events = [SupplyEvent(T_OUT, PANEL, 0), SupplyEvent(T_BACK, PANEL, n_panels)]
    sim = AbstractSim(
        bp,
        N_ASSEMBLY,
        N_DELIVERY,
        seed,
        config=AgentConfig(supply_aware=supply_aware, priority=priority),
        timing=Timing(speed=3.0, fetch=0.5, handoff=0.5, tau_scale=1.0, jitter=0.1),
        supply_events=events,
        sample_dt=SAMPLE_DT,
        t_max=2000.0,
    )
    return sim.run()


def run_record(bp: Blueprint, algorithm: str, supply_aware: bool, seed: int, priority: str) -> dict[str, Any]:
    """One run of ``algorithm`` as a record (the mean utilization per role in [0, 1])."""
    r = simulate(bp, supply_aware, seed, priority)
    util = r.utilization()
    asm = [u for n, u in util.items() if n.startswith("asm")]
    dlv = [u for n, u in util.items() if n.startswith("del")]
    return {
        "algorithm": algorithm,
        "seed": seed,
        "completed": r.completed,
        "completion_time": r.completion_time,
        "violations": len(r.violations),
        "conflicts": len(r.conflicts),
        "assembly_utilization": sum(asm) / len(asm),
        "delivery_utilization": sum(dlv) / len(dlv),
        "demanding_mass": [[t, m] for t, m in r.samples],
        "available_work": [[t, m] for t, m in r.work_samples],
    }


def run_figure2(bp: Blueprint, runs: int, seed: int = 0, priority: str = "direct",
                progress: bool = True) -> Figure2:
    """``runs`` runs of each algorithm on ``bp``, their summary, curves and claims.

    Args:
        bp: a blueprint with a part type :data:`PANEL` (the shipped airplane).
        runs: runs per algorithm (>= 1); run k uses seed ``seed + k``.
        priority: f of eq. (2): a built-in (:data:`~youbotsim.scheduling.ordering.PRIORITIES`) or a
            policy of one's own (:func:`~youbotsim.scheduling.ordering.register_priority`).
        progress: show a tqdm progress bar (on stderr).

    Raises:
        ConfigError: bad ``runs`` or ``priority``, or no :data:`PANEL` type in ``bp``.
    """
    from tqdm import tqdm

    from youbotsim.outputs import bar_width

    if runs < 1:
        raise ConfigError("figure2", "runs", f"must be >= 1, got {runs}")
    try:
        resolve_priority(priority)
    except ConfigError as exc:
        raise ConfigError("figure2", "priority", f"{priority!r}: {exc.message}") from None
    if PANEL not in bp.part_types:
        raise ConfigError(str(bp.source), PANEL, "the Fig. 2 blueprint needs a part type named fuselage_panel")
    records: list[dict[str, Any]] = []
    with tqdm(total=2 * runs, desc="figure2", unit="run", leave=False, disable=not progress, **bar_width()) as bar:
        for name, aware in ALGORITHMS:
            for k in range(runs):
                records.append(run_record(bp, name, aware, seed + k, priority))
                bar.update(1)
    summary = summarize(records)
    curves = average_curves(records)
    return Figure2(bp, runs, seed, priority, records, summary, curves, check_claims(curves, summary))


def summarize(records: list[dict[str, Any]]) -> dict[str, Any]:
    """Per algorithm: completion time mean, sample standard deviation and list [steps]."""
    summary: dict[str, Any] = {}
    for name, _ in ALGORITHMS:
        ts = [rec["completion_time"] for rec in records if rec["algorithm"] == name]
        mean = sum(ts) / len(ts)
        sd = math.sqrt(sum((t - mean) ** 2 for t in ts) / (len(ts) - 1)) if len(ts) > 1 else 0.0
        summary[name] = {"completion_time_mean": mean, "completion_time_sd": sd, "completion_times": ts}
    return summary


def average_curves(records: list[dict[str, Any]]) -> dict[str, list[float]]:
    """``"<algorithm>:<metric>"`` -> the mean over its runs, sampled up to the last completion."""
    t_end = max(rec["completion_time"] for rec in records)
    curves: dict[str, list[float]] = {}
    for name, _ in ALGORITHMS:
        for metric in ("demanding_mass", "available_work"):
            rs = [_resample(rec[metric], t_end) for rec in records if rec["algorithm"] == name]
            curves[f"{name}:{metric}"] = [sum(c[i] for c in rs) / len(rs) for i in range(len(rs[0]))]
    return curves


def _resample(samples: list[list[float]], t_end: float) -> list[float]:
    """Demanding mass at t = 0, 1, ..., t_end (zero after the run ended)."""
    out = []
    j = 0
    for k in range(int(math.floor(t_end)) + 1):
        t = k * SAMPLE_DT
        while j + 1 < len(samples) and samples[j + 1][0] <= t:
            j += 1
        last_t = samples[-1][0]
        out.append(samples[j][1] if t <= last_t else 0.0)
    return out


def _mean(xs: list[float]) -> float:
    return sum(xs) / len(xs) if xs else 0.0


def check_claims(curves: dict[str, list[float]], summary: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """The paper's three Fig. 2 claims, measured on the averaged curves.

    - similar until t = 80: mean |original - supply-aware| over 0 <= t < 80, relative to the
      mean of both curves there (holds below 25 %);
    - larger spike at t = 80 for the original: the jump from t = 79 to the maximum over
      80 <= t <= 85, of the demanding mass and, separately, of the available work;
    - supply-aware finishes sooner: mean completion times.
    """
    i80 = int(T_BACK / SAMPLE_DT)
    out: dict[str, dict[str, Any]] = {}
    o, a = curves["original:demanding_mass"], curves["supply_aware:demanding_mass"]
    diff = _mean([abs(x - y) for x, y in zip(o[:i80], a[:i80])])
    level = _mean([0.5 * (x + y) for x, y in zip(o[:i80], a[:i80])])
    rel = diff / level if level > 0 else 0.0
    out["similar_until_80"] = {
        "claim": "both algorithms perform roughly the same until t = 80",
        "ours": f"mean |difference| of the demanding-mass curves before t = 80 is {100 * rel:.0f} % of their mean",
        "relative_difference": rel,
        "holds": rel < 0.25,
    }
    for metric in ("demanding_mass", "available_work"):
        jumps = {}
        for name, _ in ALGORITHMS:
            c = curves[f"{name}:{metric}"]
            jumps[name] = max(c[i80 : i80 + 6]) - c[i80 - 1]
        out[f"spike_at_80_{metric}"] = {
            "claim": f"the original has the larger spike at t = 80 ({metric.replace('_', ' ')})",
            "ours": f"jump at t = 80: original {jumps['original']:+.1f}, supply-aware {jumps['supply_aware']:+.1f}",
            "jump": jumps,
            "holds": jumps["original"] > jumps["supply_aware"],
        }
    mo, ma = summary["original"]["completion_time_mean"], summary["supply_aware"]["completion_time_mean"]
    out["supply_aware_finishes_sooner"] = {
        "claim": "the supply-aware algorithm finishes sooner (paper: at t = 102)",
        "ours": f"mean completion original {mo:.1f}, supply-aware {ma:.1f} steps",
        "holds": ma < mo,
    }
    return out


def write_figure2(fig: Figure2, out: str | Path) -> list[Path]:
    """Write the raw records, the summary, the CSV and the plot into ``out``; the files written
    (CSV, plot, summary: the ones a reader opens)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    doc = {
        "blueprint": str(fig.blueprint.source),
        "robots": {"assembly": N_ASSEMBLY, "delivery": N_DELIVERY},
        "outage": {"part_type": PANEL, "extinguished_at": T_OUT, "replenished_at": T_BACK},
        "priority": fig.priority,
        "seed": fig.seed,
        "runs": [{k: v for k, v in rec.items() if k != "demanding_mass"} for rec in fig.records],
        "summary": fig.summary,
        "claims": fig.claims,
    }
    (out / "figure2_raw.json").write_text(
        json.dumps([{k: rec[k] for k in ("algorithm", "seed", "demanding_mass", "available_work")}
                    for rec in fig.records])
        + "\n"
    )
    (out / "figure2.json").write_text(json.dumps(doc, indent=1) + "\n")
    keys = [k for _, k in _CSV_COLUMNS]
    with open(out / "figure2.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t"] + [c for c, _ in _CSV_COLUMNS])
        for i in range(len(fig.curves[keys[0]])):
            w.writerow([f"{i * SAMPLE_DT:g}"] + [f"{fig.curves[k][i]:.6g}" for k in keys])
    plot_figure2(fig, out / "figure2.png")
    return [out / "figure2.csv", out / "figure2.png", out / "figure2.json"]


def plot_figure2(fig: Figure2, path: str | Path) -> None:
    """The plot like the paper's Fig. 2: demanding mass (top) and available work (bottom) over
    time, with the outage's two vertical lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    curves, summary = fig.curves, fig.summary
    figure, axes = plt.subplots(2, 1, figsize=(7, 6), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    ts = [i * SAMPLE_DT for i in range(len(curves["original:demanding_mass"]))]
    for ax, metric, label in (
        (axes[0], "demanding_mass", "average demanding mass"),
        (axes[1], "available_work", "available work Σ τ"),
    ):
        for name, color, title in (("original", "tab:blue", "original"), ("supply_aware", "tab:red", "supply-aware")):
            m = summary[name]["completion_time_mean"]
            ax.plot(ts, curves[f"{name}:{metric}"], color=color, label=f"{title} (mean completion {m:.1f})")
        for x in (T_OUT, T_BACK):
            ax.axvline(x, color="k", linewidth=0.8)
        ax.set_ylabel(label)
    axes[1].set_xlabel("time [steps]")
    axes[0].set_title(
        f"Airplane, {N_ASSEMBLY}+{N_DELIVERY} robots, {fig.runs} runs each; "
        f"panels out at t={T_OUT:g}, back at t={T_BACK:g}",
        fontsize=9,
    )
    axes[0].legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


__all__ = [
    "ALGORITHMS",
    "BLUEPRINT",
    "Figure2",
    "N_ASSEMBLY",
    "N_DELIVERY",
    "PANEL",
    "SAMPLE_DT",
    "T_BACK",
    "T_OUT",
    "average_curves",
    "check_claims",
    "plot_figure2",
    "run_figure2",
    "run_record",
    "simulate",
    "summarize",
    "write_figure2",
]
