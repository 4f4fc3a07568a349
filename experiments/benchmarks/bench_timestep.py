"""Benchmark: the timestep study (issue #13 point 1): which physics timestep keeps the physics.

For each timestep (divisors of the 20 ms control period) the physical checks of the test suite
are run with that timestep as the :class:`~youbotsim.physics.options.PhysicsOptions` default,
each in its own process, and their margins are printed side by side:

- **beam slip**: the beam picked top-down, lifted 0.3 m and carried at the base's top
  acceleration (``tests/test_gripper_grasp.py``; tolerance 2 mm and 1 deg, the carry's peak
  acceleration within 5 % of 1.25 m/s^2, the beam falls > 0.2 m when the fingers open);
- **cube on cube**: a cube picked from the cache and placed on another
  (``tests/test_skills_pick_place.py``; 5 mm, 3 deg, the bottom cube moved < 2 mm);
- **tower standing**: the tower at its blueprint poses, sleeping off, 10 s
  (``tests/test_scene.py``; largest part displacement < 1 mm);
- **handoffs**: the 20 seeded nominal beam handoffs (``tests/test_skills_handoff.py``; >= 19 of 20);
- **tower trial**: tower 2 + 2 seed 0 (success, the largest placement error at the end, the
  trial's CPU time and real-time factor).

The finger pads' and the finger coupling's ``solref`` time constant (4 ms in the model) is raised
to two timesteps above a 2 ms step (:func:`youbotsim.physics.robot.set_min_timeconst`; MuJoCo
would do the same at run time); the parts' (10 ms) stays >= 2 timesteps up to 5 ms.

Usage::

    .venv/bin/python experiments/benchmarks/bench_timestep.py [--timesteps 0.002 0.0025 0.004 0.005]
        [--checks slip cube standing handoffs trial]

Figures are in ``experiments/benchmarks/README.md`` (Timestep study).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CHECKS = ("slip", "cube", "standing", "handoffs", "trial")


def set_default_timestep(ts: float) -> None:
    """Make ``ts`` the default timestep of :class:`PhysicsOptions` in this process."""
    from dataclasses import fields

    from youbotsim.physics.options import PhysicsOptions

    names = [f.name for f in fields(PhysicsOptions)]
    defaults = list(PhysicsOptions.__init__.__defaults__)
    defaults[names.index("timestep")] = ts
    PhysicsOptions.__init__.__defaults__ = tuple(defaults)
    assert PhysicsOptions().timestep == ts


def check_slip(ts: float) -> dict:
    import test_gripper_grasp as G

    from youbotsim.physics import robot as R

    def tune(spec) -> None:
        spec.option.timestep = ts
        R.set_min_timeconst(spec, 2.0 * ts)

    run = G.grasp_lift_carry(tune=tune)
    ok = (run.slip_max < 0.002 and run.rot_max < math.radians(1.0)
          and abs(run.base_peak_accel / R.BASE_MAX_ACCELERATION - 1.0) <= 0.05
          and run.dropped_when_opened > 0.2 and abs(run.lift_height - G.LIFT) <= 0.005)
    return {"ok": ok, "slip_mm": 1e3 * run.slip_max, "rot_deg": math.degrees(run.rot_max),
            "accel": run.base_peak_accel, "dropped_m": run.dropped_when_opened}


def check_cube(ts: float) -> dict:
    import test_skills_pick_place as P

    buf = io.StringIO()
    ok, err = True, ""
    with contextlib.redirect_stdout(buf):
        try:
            P.test_place_a_cube_on_another_cube()
        except AssertionError as e:  # the test's own tolerances
            ok, err = False, str(e)[:200]
    return {"ok": ok, "line": buf.getvalue().strip(), "error": err}


def check_standing(ts: float) -> dict:
    import test_scene as S

    sc = S.scene("tower", 1, sleep=False)
    names = list(sc.place_blueprint(sc.make_data()).values())
    drift, _ = S._drift(sc, names, 10.0, placed=True)
    return {"ok": drift < 1e-3, "drift_mm": 1e3 * drift}


def check_handoffs(ts: float) -> dict:
    import test_skills_handoff as H

    rate, results = H._rate(range(20))
    errs = [r.pose_error for r in results if r.success]
    return {"ok": rate >= 19 / 20, "successes": sum(r.success for r in results), "n": len(results),
            "reasons": sorted({r.reason for r in results if r.reason}),
            "pose_err_max_mm": 1e3 * max(errs) if errs else float("nan")}


def check_trial(ts: float) -> dict:
    import youbotsim as ys

    c0 = time.process_time()
    rec = ys.make("tower", assembly=2, delivery=2, seed=0).run().to_dict()
    cpu = time.process_time() - c0
    assert rec["parameters"]["timestep"] == ts
    sim = rec["runtime_s"] + (rec["parameters"]["trial"]["settle_time"] if rec["success"] else 0.0)
    errs = [p["position_error_m"] for p in rec["parts"] if p["position_error_m"] is not None]
    at_place = [p["error_at_place_m"] for p in rec["parts"] if p["error_at_place_m"] is not None]
    return {"ok": bool(rec["success"]), "runtime_s": rec["runtime_s"], "cpu_s": cpu, "rtf": sim / cpu,
            "err_max_mm": 1e3 * max(errs) if errs else float("nan"),
            "err_at_place_max_mm": 1e3 * max(at_place) if at_place else float("nan"),
            "handoffs": f"{rec['handoffs']['successes']}/{rec['handoffs']['attempts']}",
            "failure": rec["failure"]}


def run_one(ts: float, checks: list[str]) -> dict:
    sys.path.insert(0, str(ROOT / "tests"))
    set_default_timestep(ts)
    out = {}
    for name in checks:
        t0 = time.process_time()
        out[name] = globals()["check_" + name](ts)
        out[name]["check_cpu_s"] = time.process_time() - t0
        print(f"  {ts * 1e3:g} ms {name}: {out[name]}", file=sys.stderr, flush=True)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--timesteps", type=float, nargs="+", default=[0.002, 0.0025, 0.004, 0.005])
    ap.add_argument("--checks", nargs="+", default=list(CHECKS), choices=CHECKS)
    ap.add_argument("--one", type=float, help=argparse.SUPPRESS)
    ap.add_argument("--json", type=Path, help="also write the results here")
    args = ap.parse_args()
    if args.one is not None:
        print(json.dumps(run_one(args.one, args.checks)))
        return 0
    results = {}
    for ts in args.timesteps:  # one process per timestep: nothing cached across them
        p = subprocess.run([sys.executable, __file__, "--one", repr(ts), "--checks", *args.checks],
                           stdout=subprocess.PIPE, text=True, check=True)
        results[ts] = json.loads(p.stdout.strip().splitlines()[-1])
    if args.json:
        args.json.write_text(json.dumps({repr(k): v for k, v in results.items()}, indent=1))
    print("| timestep | " + " | ".join(args.checks) + " |")
    print("|---" * (len(args.checks) + 1) + "|")
    for ts, r in results.items():
        print(f"| {ts * 1e3:g} ms | " + " | ".join(_cell(n, r[n]) for n in args.checks) + " |")
    return 0


def _cell(name: str, r: dict) -> str:
    mark = "ok" if r["ok"] else "**FAIL**"
    if name == "slip":
        return f"{mark} {r['slip_mm']:.2f} mm, {r['rot_deg']:.2f} deg, {r['accel']:.3f} m/s2"
    if name == "cube":
        return f"{mark} {r['line'].removeprefix('cube on cube: ')}"
    if name == "standing":
        return f"{mark} {r['drift_mm']:.3f} mm"
    if name == "handoffs":
        return f"{mark} {r['successes']}/{r['n']}, grip error max {r['pose_err_max_mm']:.1f} mm"
    return (f"{mark} {r['runtime_s']:.0f} s, err max {r['err_max_mm']:.1f} mm, "
            f"CPU {r['cpu_s']:.1f} s = {r['rtf']:.1f}x")


if __name__ == "__main__":
    sys.exit(main())
