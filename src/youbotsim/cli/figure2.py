"""``youbotsim figure2``: the paper's Fig. 2 on the abstract simulator (no physics).

Runs ``blueprints/airplane.yaml`` with 6 assembly and 6 delivery robots; the fuselage panels are
extinguished at t = 20 and replenished at t = 80. ``--runs`` seeded runs use the original
(supply-unaware) algorithm and as many the supply-aware one (Algorithms 2 and 3). Run k of both
algorithms uses seed ``seed + k``. Writes:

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

import argparse
import csv
import json
import math
from pathlib import Path
from typing import Any

from youbotsim import assets
from youbotsim.errors import ConfigError

BLUEPRINT = "blueprints/airplane.yaml"
PANEL = "fuselage_panel"
T_OUT, T_BACK = 20.0, 80.0
N_ASSEMBLY = N_DELIVERY = 6
SAMPLE_DT = 1.0
ALGORITHMS = (("original", False), ("supply_aware", True))


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--runs", type=int, default=10, help="runs per algorithm (default: 10)")
    p.add_argument("--out", default="out/figure2", help="output folder (default: out/figure2)")
    p.add_argument("--seed", type=int, default=0, help="seed of the first run (default: 0)")
    p.add_argument("--priority", default="direct", help="f of eq. (2): direct or descendants (default: direct)")
    p.add_argument("--blueprint", default=None, help=f"blueprint file (default: {BLUEPRINT})")


def _blueprint_path(arg: str | None) -> Path:
    if arg:
        return Path(arg)
    return assets.blueprint_path(Path(BLUEPRINT).name)


def simulate(bp: Any, supply_aware: bool, seed: int, priority: str = "direct") -> Any:
    """One Fig. 2 run: returns the :class:`~youbotsim.sim.abstract.SimResult`."""
    from youbotsim.sim.abstract import AbstractSim, SupplyEvent, Timing
    from youbotsim.team.agents import AgentConfig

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


def run(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from tqdm import tqdm

    from youbotsim.blueprint import load_blueprint
    from youbotsim.scheduling.ordering import PRIORITIES

    runs = int(args.runs)
    if runs < 1:
        raise ConfigError("--runs", None, f"must be >= 1, got {runs}")
    seed = int(getattr(args, "seed", 0) or 0)
    priority = getattr(args, "priority", "direct") or "direct"
    if priority not in PRIORITIES:
        raise ConfigError("--priority", None, f"must be one of {', '.join(PRIORITIES)}, got {priority!r}")
    bp = load_blueprint(_blueprint_path(getattr(args, "blueprint", None)))
    if PANEL not in bp.part_types:
        raise ConfigError(str(bp.source), PANEL, "the Fig. 2 blueprint needs a part type named fuselage_panel")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    records: list[dict[str, Any]] = []
    with tqdm(total=2 * runs, desc="figure2", unit="run", leave=False) as bar:
        for name, aware in ALGORITHMS:
            for k in range(runs):
                r = simulate(bp, aware, seed + k, priority)
                util = r.utilization()
                asm = [u for n, u in util.items() if n.startswith("asm")]
                dlv = [u for n, u in util.items() if n.startswith("del")]
                records.append(
                    {
                        "algorithm": name,
                        "seed": seed + k,
                        "completed": r.completed,
                        "completion_time": r.completion_time,
                        "violations": len(r.violations),
                        "conflicts": len(r.conflicts),
                        "assembly_utilization": sum(asm) / len(asm),
                        "delivery_utilization": sum(dlv) / len(dlv),
                        "demanding_mass": [[t, m] for t, m in r.samples],
                        "available_work": [[t, m] for t, m in r.work_samples],
                    }
                )
                bar.update(1)

    summary: dict[str, Any] = {}
    for name, _ in ALGORITHMS:
        ts = [rec["completion_time"] for rec in records if rec["algorithm"] == name]
        mean = sum(ts) / len(ts)
        sd = math.sqrt(sum((t - mean) ** 2 for t in ts) / (len(ts) - 1)) if len(ts) > 1 else 0.0
        summary[name] = {"completion_time_mean": mean, "completion_time_sd": sd, "completion_times": ts}
    t_end = max(rec["completion_time"] for rec in records)
    curves: dict[str, list[float]] = {}
    for name, _ in ALGORITHMS:
        for metric in ("demanding_mass", "available_work"):
            rs = [_resample(rec[metric], t_end) for rec in records if rec["algorithm"] == name]
            curves[f"{name}:{metric}"] = [sum(c[i] for c in rs) / len(rs) for i in range(len(rs[0]))]
    claims = check_claims(curves, summary)
    doc = {
        "blueprint": str(bp.source),
        "robots": {"assembly": N_ASSEMBLY, "delivery": N_DELIVERY},
        "outage": {"part_type": PANEL, "extinguished_at": T_OUT, "replenished_at": T_BACK},
        "priority": priority,
        "seed": seed,
        "runs": [{k: v for k, v in rec.items() if k != "demanding_mass"} for rec in records],
        "summary": summary,
        "claims": claims,
    }
    (out / "figure2_raw.json").write_text(
        json.dumps([{k: rec[k] for k in ("algorithm", "seed", "demanding_mass", "available_work")} for rec in records])
        + "\n"
    )
    (out / "figure2.json").write_text(json.dumps(doc, indent=1) + "\n")

    cols = ["original", "supply_aware", "original_work", "supply_aware_work"]
    keys = ["original:demanding_mass", "supply_aware:demanding_mass", "original:available_work", "supply_aware:available_work"]
    with open(out / "figure2.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t"] + cols)
        for i in range(len(curves[keys[0]])):
            w.writerow([f"{i * SAMPLE_DT:g}"] + [f"{curves[k][i]:.6g}" for k in keys])

    fig, axes = plt.subplots(2, 1, figsize=(7, 6), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    ts = [i * SAMPLE_DT for i in range(len(curves[keys[0]]))]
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
        f"Airplane, {N_ASSEMBLY}+{N_DELIVERY} robots, {runs} runs each; panels out at t={T_OUT:g}, back at t={T_BACK:g}",
        fontsize=9,
    )
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "figure2.png", dpi=120)
    plt.close(fig)

    o, s = summary["original"], summary["supply_aware"]
    print(
        f"figure2: {runs} runs per algorithm; completion original {o['completion_time_mean']:.1f} ± {o['completion_time_sd']:.1f}, "
        f"supply-aware {s['completion_time_mean']:.1f} ± {s['completion_time_sd']:.1f} steps"
    )
    for c in claims.values():
        print(f"  {'yes' if c['holds'] else 'NO '}  {c['claim']}: {c['ours']}")
    for f in ("figure2.csv", "figure2.png", "figure2.json"):
        print(f"wrote {out / f}")
    return 0
