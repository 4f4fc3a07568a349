"""A fake trial function for the experiment tests: records shaped like ``youbotsim run``'s,
derived from the spec alone (no physics), so tables can be checked by hand."""

from __future__ import annotations

from typing import Any

import numpy as np

from youbotsim.blueprint import load_blueprint
from youbotsim.experiments.runner import TrialSpec, resolve_path


def fake_record(spec: TrialSpec) -> dict[str, Any]:
    """Runtime 360 + 10 * index s (+ 30 s in an outage); assembly utilization 0.85, delivery
    0.65 (+ 0.01 * index); 4 handoffs per robot pair per 4 parts, the one of trial index 1 failed;
    trial index 2 of each group fails (structure not standing)."""
    rng = np.random.default_rng(spec.seed)
    if spec.kind == "handoff":  # one handoff scenario: succeeds from a 2 mm tolerance on
        v = float(dict(spec.tags)["value"])
        ok = v >= 0.002 or spec.index % 2 == 0
        return {"schema": "youbotsim.handoff/1", "seed": spec.seed, "success": ok, "failure": None if ok else "missed",
                "runtime_s": 60.0, "handoff_duration_s": 10.0 + 1000.0 * v + spec.index,
                "handoffs": {"attempts": 1, "successes": int(ok), "list": []}, "wall": {"wall_time_s": 0.1}}
    bp = load_blueprint(resolve_path(spec.blueprint))
    runtime = 360.0 + 10.0 * spec.index + (30.0 if spec.supply else 0.0) + (20.0 if spec.fail else 0.0)
    runtime -= 5.0 * (spec.n_assembly + spec.n_delivery - 2)
    names = [f"youbot{i}" for i in range(spec.n_assembly + spec.n_delivery)]
    robots = []
    log: dict[str, list[dict[str, Any]]] = {}
    for i, n in enumerate(names):
        role = "assembly" if i < spec.n_assembly else "delivery"
        u = (0.85 if role == "assembly" else 0.65) + 0.01 * spec.index
        robots.append({"name": n, "role": role, "utilization": u, "busy_s": u * runtime, "failed_at": None})
        log[n] = [
            {"t0": 0.0, "t1": 0.5 * runtime, "kind": "handoff:take" if role == "assembly" else "fetch", "detail": "",
             "ok": True, "reason": None, "wait_s": 10.0, "phases": [["wait_offer", 5.0, 15.0, "succeeded"]]},
            {"t0": 0.6 * runtime, "t1": runtime, "kind": "place" if role == "assembly" else "travel:cache",
             "detail": "", "ok": True, "reason": None, "wait_s": 0.0, "phases": []},
        ]
    parts = []
    order = sorted(bp, key=lambda p: (p.type == "red_cube", p.id)) if spec.supply else list(bp)
    for k, p in enumerate(order):
        parts.append({"id": p.id, "type": p.type, "placed_at": runtime * (k + 1) / len(order), "placed_by": names[0],
                      "standing": spec.index != 2})
    n_h = len(parts)
    hl = [{"success": not (spec.index == 1 and j == 0), "truth_reason": "part dropped" if (spec.index == 1 and j == 0) else None}
          for j in range(n_h)]
    return {"schema": "youbotsim.trial/1", "seed": spec.seed, "runtime_s": runtime, "success": spec.index != 2,
            "failure": None if spec.index != 2 else "structure not standing: x out of tolerance",
            "robots": robots, "activity_log": log, "parts": parts,
            "handoffs": {"attempts": n_h, "successes": sum(h["success"] for h in hl), "list": hl},
            "wall": {"wall_time_s": float(rng.uniform(1, 2))}}
