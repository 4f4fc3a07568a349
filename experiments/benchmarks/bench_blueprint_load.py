#!/usr/bin/env python3
"""Benchmark: load and validate a generated 10,000-part blueprint.

Generates (in memory) a grid of six-layer log-cabin towers, 12 beams each, and times the
YAML parse, the conversion into dataclasses and the full validation (graphs and geometry).

    .venv/bin/python experiments/benchmarks/bench_blueprint_load.py [--parts 10000]
"""

from __future__ import annotations

import argparse
import math
import time

from youbotsim.blueprint.load import build_blueprint, parse_blueprint
from youbotsim.blueprint.validate import check_supports, validate_blueprint
from youbotsim.blueprint.yaml_source import load_yaml


def tower_grid_yaml(n_parts: int, spacing: float = 0.5) -> str:
    """YAML text of ceil(n_parts / 12) log-cabin towers on a square grid (``spacing`` [m])."""
    towers = math.ceil(n_parts / 12)
    side = math.ceil(math.sqrt(towers))
    lines = [
        "name: tower_grid",
        "part_types:",
        "  beam: {model: beam.xml, size: [0.32, 0.07, 0.04], tau: 30.0, supply: 100000, grip_width: 0.024}",
        "parts:",
    ]
    count = 0
    for t in range(towers):
        ox, oy = (t % side) * spacing, (t // side) * spacing
        prev: list[str] = []
        for k in range(6):
            z = 0.020 + 0.040 * k
            if k % 2 == 0:
                items = [(f"t{t}_l{k}s", ox, oy - 0.125, 0.0), (f"t{t}_l{k}n", ox, oy + 0.125, 0.0)]
            else:
                items = [(f"t{t}_l{k}w", ox - 0.125, oy, math.pi / 2), (f"t{t}_l{k}e", ox + 0.125, oy, math.pi / 2)]
            for pid, x, y, yaw in items:
                lines.append(f"  - {{id: {pid}, type: beam, position: [{x:.4f}, {y:.4f}, {z:.3f}], "
                             f"yaw: {yaw!r}, depends_on: [{', '.join(prev)}]}}")
                count += 1
            prev = [i[0] for i in items]
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--parts", type=int, default=10_000)
    args = ap.parse_args()
    text = tower_grid_yaml(args.parts)
    t0 = time.perf_counter()
    data = load_yaml(text, "<bench>")
    t1 = time.perf_counter()
    bp = build_blueprint(data, "<bench>")
    t2 = time.perf_counter()
    validate_blueprint(bp, check_geometry=False)
    t3 = time.perf_counter()
    check_supports(bp)
    t4 = time.perf_counter()
    full = time.perf_counter()
    parse_blueprint(text, "<bench>")
    full = time.perf_counter() - full
    print(f"{len(bp)} parts, {len(text) / 1e6:.2f} MB of YAML")
    print(f"  yaml parse       {t1 - t0:7.3f} s")
    print(f"  build            {t2 - t1:7.3f} s")
    print(f"  refs + cycles    {t3 - t2:7.3f} s")
    print(f"  geometry         {t4 - t3:7.3f} s")
    print(f"  parse_blueprint  {full:7.3f} s (all of the above)")


if __name__ == "__main__":
    main()
