"""Benchmark: finger-pad geometry with fewer contact points (issue #13 point 3).

The finger pads are boxes (``models/youbot/youbot.xml``, ``finger_pad_l/r``): a box pressed on a
part's face makes 4-8 contact points, a grasp 8-12, and the solver pays for each. This script
builds each pad variant as a patched copy of the checkout (the model file is the only change),
then, in that copy and one process each:

- the physical checks of the timestep study at 4 ms (``bench_timestep.py --timesteps 0.004``:
  beam slip at the base's top acceleration, cube on cube, the tower standing 10 s, the 20 seeded
  handoffs, the tower 2 + 2 trial);
- the whole-trial benchmark (``bench_trial.py``: the trial's CPU, its own ``mj_step`` calls,
  bare ``mj_step`` from copies of its states), ``--rounds`` times, the variants in turn.

Variants (each pad's surface touches the finger's inner face plane at the pad centre, as the
box's face does, and stays inside the finger's collision box):

- ``box``: the model as it is (0.019 x 0.002 x 0.024 m);
- ``sphere``: a 8 mm sphere, one contact per pad;
- ``ellipsoid``: semi-axes 9.5 x 4 x 12 mm (the box's face), one contact per pad;
- ``capsule``: radius 4 mm, half-length 8 mm along the tool axis, two contacts per pad.

``--replay``: instead, the cost alone from the same states: the tower 2 + 2 trial (box pads)
with a snapshot every 2 s, each snapshot stepped 100 times bare with the box model and with
each variant's pads written into a copy of the compiled model (type, size, position, bounding
sphere and box, solimp), the variants in turn, ``--rounds`` times.

The single-contact variants carry the squeeze on one point, which a box spreads over four or
more: at the pads' solimp (dmax 0.99) a cube then sinks 3.2 mm into each pad (0.93 mm with the
box), so the patched pads use dmax 0.997 (1.0 mm, 0.86 mm for the capsule).

    .venv/bin/python experiments/benchmarks/bench_pads.py [--variants box sphere capsule] [--rounds 1] [--replay]

Figures are in ``experiments/benchmarks/README.md`` (Finger pads with fewer contacts).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

#: per variant: (geom attributes of the class, left pad size and y, right pad y, solimp dmax)
VARIANTS: dict[str, tuple[str, str, str, str, str] | None] = {
    "box": None,
    "sphere": ('type="sphere"', "0.008", "0.008", "-0.008", "0.997"),
    "ellipsoid": ('type="ellipsoid"', "0.0095 0.004 0.012", "0.004", "-0.004", "0.997"),
    "capsule": ('type="capsule"', "0.004 0.008", "0.004", "-0.004", "0.997"),
}


def patch_model(xml: str, variant: str) -> str:
    """The youBot model text with the pads of ``variant``."""
    v = VARIANTS[variant]
    if v is None:
        return xml
    kind, size, y_l, y_r, dmax = v
    out, n = re.subn(r'(<default class="finger_pad">\s*<geom) priority="1"', rf'\1 {kind} priority="1"', xml)
    assert n == 1, "finger_pad default not found"
    out, n = re.subn(r'solimp="0\.95 0\.99 0\.001 0\.5 2"', f'solimp="0.95 {dmax} 0.001 0.5 2"', out)
    assert n == 1, "finger_pad solimp not found"
    for side, y in (("l", y_l), ("r", y_r)):
        out, n = re.subn(rf'(<geom name="finger_pad_{side}" class="finger_pad") size="[^"]*"\s*pos="0 -?0\.001 0\.0875"',
                         rf'\1 size="{size}" pos="0 {y} 0.0875"', out)
        assert n == 1, f"finger_pad_{side} not found"
    return out


def make_tree(variant: str, base: Path) -> Path:
    """A copy of the checkout's sources, assets, tests and benchmarks with ``variant``'s pads."""
    tree = base / variant
    for sub in ("src", "models", "blueprints", "tests", "experiments"):
        shutil.copytree(ROOT / sub, tree / sub, ignore=shutil.ignore_patterns("__pycache__", "results", "*.egg-info"))
    xml = tree / "models" / "youbot" / "youbot.xml"
    xml.write_text(patch_model(xml.read_text(), variant))
    return tree


def run(tree: Path, args: list[str]) -> str:
    """Run a benchmark script of ``tree`` on ``tree``'s sources; its stdout."""
    env = dict(os.environ, PYTHONPATH=str(tree / "src"), MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    return subprocess.run([sys.executable, *args], cwd=tree, stdout=subprocess.PIPE, text=True, check=True,
                          env=env).stdout


def patch_compiled(m, variant: str):  # noqa: ANN001, ANN201 (mujoco types)
    """A copy of the compiled model ``m`` with ``variant``'s pads (as :func:`patch_model`)."""
    import copy

    import mujoco

    v = VARIANTS[variant]
    m2 = copy.deepcopy(m)
    if v is None:
        return m2
    kind, size, y_l, _y_r, dmax = v
    sizes = [float(x) for x in size.split()]
    gtype = {"sphere": mujoco.mjtGeom.mjGEOM_SPHERE, "ellipsoid": mujoco.mjtGeom.mjGEOM_ELLIPSOID,
             "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE}[kind.split('"')[1]]  # noqa: E501
    name_of = kind.split('"')[1]
    half = {"sphere": lambda: [sizes[0]] * 3, "ellipsoid": lambda: sizes,
            "capsule": lambda: [sizes[0], sizes[0], sizes[0] + sizes[1]]}[name_of]()
    for g in range(m2.ngeom):
        name = mujoco.mj_id2name(m2, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
        if not name.endswith(("finger_pad_l", "finger_pad_r")):
            continue
        sign = 1.0 if m2.geom_pos[g][1] > 0 else -1.0
        h = half
        m2.geom_type[g] = gtype
        m2.geom_size[g] = (sizes + [0.0, 0.0])[:3]
        m2.geom_pos[g][1] = sign * abs(float(y_l))
        m2.geom_rbound[g] = max(h)
        m2.geom_aabb[g] = [0.0, 0.0, 0.0, *h]
        m2.geom_solimp[g][1] = float(dmax)
    return m2


def replay(args: argparse.Namespace) -> int:
    """The cost of each variant's pads from the same tower states (``--replay``)."""
    import copy
    import time

    import mujoco
    import numpy as np

    import youbotsim as ys

    snaps: list = []
    model: list = []
    nxt = [1.0]

    def on_step(ex) -> None:  # noqa: ANN001
        if ex.world.t >= nxt[0]:
            nxt[0] += 2.0
            snaps.append(copy.copy(ex.world.data))
            model.append(ex.world.model)

    ys.make("tower", assembly=2, delivery=2, seed=0, on_step=on_step).run()
    models = {v: patch_compiled(model[0], v) for v in args.variants}
    pads = {g for g in range(model[0].ngeom)
            if "finger_pad" in (mujoco.mj_id2name(model[0], mujoco.mjtObj.mjOBJ_GEOM, g) or "")}
    rows: dict[str, list[tuple[float, float, float]]] = {v: [] for v in args.variants}
    for _ in range(args.rounds):
        for v, m in models.items():
            cost, ncon, npad = [], [], []
            for d0 in snaps:
                d = copy.copy(d0)
                for _k in range(5):  # the variant's contacts form
                    mujoco.mj_step(m, d)
                t0 = time.process_time()
                for _k in range(100):
                    mujoco.mj_step(m, d)
                cost.append((time.process_time() - t0) / 100)
                ncon.append(d.ncon)
                npad.append(sum(1 for c in d.contact[: d.ncon] if c.geom1 in pads or c.geom2 in pads))
            rows[v].append((float(np.mean(cost)), float(np.mean(ncon)), float(np.mean(npad))))
    print(f"tower 2 + 2 seed 0 (box pads): {len(snaps)} snapshots, 100 bare steps each, {args.rounds} round(s)")
    print("| pads | us per step (each round) | ncon | pad contacts |")
    print("|---|---|---|---|")
    for v, rs in rows.items():
        print(f"| {v} | " + "; ".join(f"{1e6 * r[0]:.1f}" for r in rs) + f" | {rs[0][1]:.1f} | {rs[0][2]:.1f} |")
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--variants", nargs="+", default=["box", "sphere", "capsule"], choices=list(VARIANTS))
    ap.add_argument("--rounds", type=int, default=1, help="bench_trial runs per variant, in turn")
    ap.add_argument("--json", type=Path, help="also write the results here")
    ap.add_argument("--replay", action="store_true", help="the cost alone, from the same tower states")
    args = ap.parse_args()
    if args.replay:
        return replay(args)
    res: dict[str, dict] = {v: {"trial": []} for v in args.variants}
    with tempfile.TemporaryDirectory(prefix="bench_pads_") as tmp:
        trees = {v: make_tree(v, Path(tmp)) for v in args.variants}
        for v, tree in trees.items():
            out = tree / "ts.json"
            run(tree, ["experiments/benchmarks/bench_timestep.py", "--timesteps", "0.004", "--json", str(out)])
            res[v]["checks"] = next(iter(json.loads(out.read_text()).values()))
            sys.stderr.write(f"{v}: checks done\n")
        for _ in range(args.rounds):
            for v, tree in trees.items():
                f = json.loads(run(tree, ["experiments/benchmarks/bench_trial.py", "--json-out"]).strip().splitlines()[-1])
                res[v]["trial"].append(f)
                sys.stderr.write(f"{v}: RTF {f['sim_total'] / f['cpu']:.1f}x\n")
    if args.json:
        args.json.write_text(json.dumps(res, indent=1))
    print("| pads | beam slip | cube on cube | handoffs | tower trial | in-trial physics | bare mj_step from its states | trial RTF |")
    print("|---|---|---|---|---|---|---|---|")
    for v, r in res.items():
        c = r["checks"]
        s, cu, h, t = c["slip"], c["cube"], c["handoffs"], c["trial"]
        ts = r["trial"]
        print(f"| {v} | {s['slip_mm']:.2f} mm, {s['rot_deg']:.2f} deg | {cu['line'].removeprefix('cube on cube: ')} | "
              f"{h['successes']}/{h['n']}, grip error max {h['pose_err_max_mm']:.1f} mm | "
              f"{'success' if t['ok'] else 'FAIL'} {t['runtime_s']:.0f} s, err max {t['err_max_mm']:.1f} mm | "
              + "; ".join(f"{1e6 * f['physics'] / f['n_steps']:.0f}" for f in ts) + " us/step | "
              + "; ".join(f"{1e6 * f['per_step_replayed']:.0f}" for f in ts) + " us/step | "
              + "; ".join(f"{f['sim_total'] / f['cpu']:.1f}x" for f in ts) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
