"""Physics-cost candidates measured on the states of a real trial (none is applied here).

Runs the tower 2 + 2 trial once (seed 0, no video), copies its ``MjData`` every
``--snapshot-period`` simulated seconds, then times bare ``mj_step`` (one C call of
``--steps`` steps from each copy, controls held) on the trial's own model and on edited copies:
solver options, collision filtering, cone and contact dimension, and two lower bounds (robots
that touch nothing, no contacts at all). Every variant starts from the same states, so the
difference is what the option would buy inside a trial, where robots carry beams and grasp
contacts dominate; the home keyframe (every beam asleep) would flatter all of them.

CPU time of this process (``time.process_time``); each variant is timed ``--repeats`` times
and the fastest run kept (the least disturbed on a shared machine). The raw figures go to
``out/bench/physics_options.json`` first, then a Markdown table is printed.

    .venv/bin/python experiments/benchmarks/bench_physics_options.py [--steps 200] [--repeats 3]
"""

from __future__ import annotations

import argparse
import copy
import itertools
import json
import sys
import time
from pathlib import Path
from typing import Any, Callable

import mujoco

from youbotsim import assets

ROOT = Path(__file__).resolve().parents[2]

#: the robot's bodies (for the self-collision variant)
_ROBOT_BODIES = ("base_link", "arm_link_0", "arm_link_1", "arm_link_2", "arm_link_3", "arm_link_4",
                 "arm_link_5", "gripper_palm_link", "gripper_finger_link_l", "gripper_finger_link_r")


def _geoms(model: mujoco.MjModel, pred: Callable[[str], bool]) -> list[int]:
    return [g for g in range(model.ngeom) if pred(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or "")]


def _copy_gripper_settings(src: mujoco.MjModel, dst: mujoco.MjModel) -> None:
    """The grip force the trial set on its model (``World.set_grip_force``) onto a recompiled one."""
    dst.actuator_forcerange[:] = src.actuator_forcerange
    dst.actuator_gainprm[:] = src.actuator_gainprm
    dst.actuator_biasprm[:] = src.actuator_biasprm
    dst.dof_damping[:] = src.dof_damping


def variants(scene: Any, model: mujoco.MjModel) -> dict[str, Callable[[], mujoco.MjModel]]:
    """Name -> builder of the edited model (a copy; the trial's model is never changed)."""

    def opt(**kw: Any) -> Callable[[], mujoco.MjModel]:
        def make() -> mujoco.MjModel:
            m = copy.copy(model)
            for k, v in kw.items():
                setattr(m.opt, k, v)
            return m
        return make

    def flags(disable: int = 0, enable_off: int = 0) -> Callable[[], mujoco.MjModel]:
        def make() -> mujoco.MjModel:
            m = copy.copy(model)
            m.opt.disableflags |= disable
            m.opt.enableflags &= ~enable_off
            return m
        return make

    def no_self_collision() -> mujoco.MjModel:
        spec = scene.spec.copy()
        for p in scene.robot_prefixes:
            for a, b in itertools.combinations(_ROBOT_BODIES, 2):
                spec.add_exclude(bodyname1=p + a, bodyname2=p + b)
        m = spec.compile()
        _copy_gripper_settings(model, m)
        return m

    def arm_off_floor() -> mujoco.MjModel:
        m = copy.copy(model)
        for g in _geoms(m, lambda n: any(n.endswith(f"arm_link_{k}_collision") for k in range(4))):
            m.geom_contype[g] = m.geom_conaffinity[g] = 1
        return m

    def pads_condim3() -> mujoco.MjModel:
        m = copy.copy(model)
        for g in _geoms(m, lambda n: n.endswith(("finger_pad_l", "finger_pad_r"))):
            m.geom_condim[g] = 3
        return m

    def pyramidal() -> mujoco.MjModel:
        m = copy.copy(model)
        m.opt.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
        m.opt.impratio = 1.0
        return m

    def robots_touch_nothing() -> mujoco.MjModel:
        m = copy.copy(model)
        for g in _geoms(m, lambda n: n.startswith("youbot")):
            m.geom_contype[g] = m.geom_conaffinity[g] = 0
        return m

    D = mujoco.mjtDisableBit
    return {
        "the trial's model (PhysicsOptions defaults)": lambda: copy.copy(model),
        "solver tolerance 1e-6 (default 1e-8)": opt(tolerance=1e-6),
        "iterations 20, ls_iterations 10 (100, 50)": opt(iterations=20, ls_iterations=10),
        "dense Jacobian (default: sparse at this nv)": opt(jacobian=int(mujoco.mjtJacobian.mjJAC_DENSE)),
        "CG solver (default Newton)": opt(solver=int(mujoco.mjtSolver.mjSOL_CG)),
        "Euler integrator (implicitfast)": opt(integrator=int(mujoco.mjtIntegrator.mjINT_EULER)),
        "exclude every robot-internal body pair": no_self_collision,
        "arm links 0-3 without the floor bit": arm_off_floor,
        "finger pads condim 3 (4: torsional friction)": pads_condim3,
        "pyramidal cones, impratio 1 (grasps slip: notes)": pyramidal,
        "no warm start": flags(disable=int(D.mjDSBL_WARMSTART)),
        "sleep off": flags(enable_off=int(mujoco.mjtEnableBit.mjENBL_SLEEP)),
        "bound: robots touch nothing (no grasps)": robots_touch_nothing,
        "bound: no contacts at all": flags(disable=int(D.mjDSBL_CONTACT)),
    }


def time_variant(model: mujoco.MjModel, snapshots: list[mujoco.MjData], steps: int, repeats: int) -> dict[str, float]:
    """Fastest of ``repeats``: CPU per step [s] over all snapshots; mean contacts and rows at the end."""
    best = float("inf")
    ncon = nefc = 0.0
    for _ in range(repeats):
        total = 0.0
        ncon = nefc = 0.0
        for snap in snapshots:
            d = copy.copy(snap)
            t0 = time.process_time()
            mujoco.mj_step(model, d, steps)
            total += time.process_time() - t0
            ncon += d.ncon
            nefc += d.nefc
        best = min(best, total / (steps * len(snapshots)))
    return {"cpu_per_step_s": best, "ncon": ncon / len(snapshots), "nefc": nefc / len(snapshots)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--snapshot-period", type=float, default=10.0, help="simulated s between state copies")
    ap.add_argument("--steps", type=int, default=200, help="bare steps from each copy")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default=str(ROOT / "out" / "bench" / "physics_options.json"))
    args = ap.parse_args()

    from youbotsim.trial.runner import TrialConfig, run_trial

    snapshots: list[mujoco.MjData] = []
    held: dict[str, Any] = {}
    next_t = [1.0]

    def on_step(ex: Any) -> None:
        w = ex.world
        held.setdefault("world", w)
        if w.t >= next_t[0]:
            next_t[0] += args.snapshot_period
            snapshots.append(copy.copy(w.data))

    rec = run_trial(TrialConfig(str(assets.blueprint_path("tower")), 2, 2, args.seed), on_step=on_step)
    world = held["world"]
    rows = []
    for name, make in variants(world.scene, world.model).items():
        rows.append({"variant": name, **time_variant(make(), snapshots, args.steps, args.repeats)})
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"trial": {"success": rec["success"], "runtime_s": rec["runtime_s"], "seed": args.seed},
                               "snapshots": len(snapshots), "steps": args.steps, "rows": rows}, indent=1))
    base = rows[0]["cpu_per_step_s"]
    w = sys.stdout.write
    w(f"tower 2+2 seed {args.seed} ({'success' if rec['success'] else 'failure'}): {len(snapshots)} states, "
      f"{args.steps} bare steps each, fastest of {args.repeats}\n\n")
    w("| variant | us/step | vs trial's model | contacts | constraint rows |\n|---|---|---|---|---|\n")
    for r in rows:
        us = 1e6 * r["cpu_per_step_s"]
        w(f"| {r['variant']} | {us:.1f} | {100 * (r['cpu_per_step_s'] / base - 1):+.0f} % | {r['ncon']:.1f} | {r['nefc']:.1f} |\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
