"""Benchmark and figures of the youBot model (models/youbot/), one core.

Writes the raw record to ``--out`` (JSON) first, then prints a summary:
- mj_step rate of scene.xml (one robot at home, holding still) and of the grasp scene (robot
  carrying a beam, base accelerating), steps/s and real-time factor;
- candle height above the mount, horizontal reach, max arm tracking error per joint at 90 deg/s,
  base velocity error, beam and cube slip (the scenarios of tests/test_youbot_model.py and
  tests/test_gripper_grasp.py, imported from there so the figures are the tested ones).

Usage: ``.venv/bin/python experiments/benchmarks/bench_robot.py [--out out/bench_robot.json]``
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

from youbotsim.physics import robot as R

ROOT = Path(__file__).resolve().parents[2]


def _load_test_module(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "tests" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def step_rate(model: mujoco.MjModel, data: mujoco.MjData, seconds: float, ctrl_fn=None) -> float:
    """Steps per second of wall time over ``seconds`` of simulated time."""
    n = int(round(seconds / model.opt.timestep))
    t0 = time.perf_counter()
    for _ in range(n):
        if ctrl_fn is not None:
            ctrl_fn(data)
        mujoco.mj_step(model, data)
    return n / (time.perf_counter() - t0)


def _step_rates(tg, scene: mujoco.MjModel) -> dict[str, float]:
    """mj_step rates of scene.xml at home and of the grasp scene with the base shuttling."""
    data = mujoco.MjData(scene)
    mujoco.mj_resetDataKeyframe(scene, data, 0)
    rates = {"scene_steps_per_s": step_rate(scene, data, 20.0)}
    model, x_part = tg.build_grasp_scene(tg.BEAM_XML, 0.040, 0.024)
    rig = tg.GraspRig(model, x_part)
    rig.set_arm(R.arm_ik_planar(tg.PICK_REACH, 0.028, math.pi, q5=math.pi / 2))
    rig.d.ctrl[rig.ix.gripper_ctrl] = 0.0
    rig.step(300)

    def shuttle(d: mujoco.MjData) -> None:  # saturated base commands back and forth
        d.ctrl[rig.ix.base_ctrl] = (0.8 if (d.time % 2.0) < 1.0 else -0.8, 0.0, 0.0)

    rates["grasp_scene_steps_per_s"] = step_rate(model, rig.d, 10.0, shuttle)
    return rates


def _arm_figures(tm, scene: mujoco.MjModel) -> dict[str, object]:
    """Candle height and reach of youbot.xml, and the tracking error per joint at 90 deg/s."""
    m = mujoco.MjModel.from_xml_path(str(R.YOUBOT_XML))
    d = mujoco.MjData(m)
    ix = R.RobotIndex(m)
    mujoco.mj_forward(m, d)
    rec: dict[str, object] = {}
    rec["candle_height_above_mount_m"] = float(d.site_xpos[ix.pinch_site][2] - d.xpos[m.body("arm_link_0").id][2])
    d.qpos[ix.arm_qpos] = (0.0, math.pi / 2, 0.0, 0.0, 0.0)
    mujoco.mj_forward(m, d)
    rec["reach_from_j1_axis_m"] = float(math.hypot(d.site_xpos[ix.pinch_site][0] - R.J1_AXIS_X,
                                                   d.site_xpos[ix.pinch_site][1]))
    rec["tracking_error_deg"] = {
        f"arm_joint_{j + 1}": math.degrees(tm._track_joint(scene, j, np.array(start), goal))
        for j, start, goal in tm.TRACKING_MOVES
    }
    return rec


def _base_velocity_errors(scene: mujoco.MjModel) -> dict[str, dict]:
    """Steady-state base velocity error for a few body-frame commands."""
    errors = {}
    for v_body in ((0.5, 0.0, 0.0), (0.8, 0.0, 0.0), (0.3, -0.4, 0.0), (0.0, 0.0, 1.2), (0.0, 0.0, 1.6)):
        dd = mujoco.MjData(scene)
        mujoco.mj_resetDataKeyframe(scene, dd, 0)
        vs = []
        for k in range(1250):
            dd.ctrl[:3] = R.base_velocity_world_from_body(v_body, float(dd.qpos[2]))
            mujoco.mj_step(scene, dd)
            if k >= 1000:
                vs.append(R.base_velocity_body_from_world(dd.qvel[:3], float(dd.qpos[2])))
        v = np.mean(vs, axis=0)
        cmd = np.asarray(v_body)
        lin = float(np.linalg.norm(cmd[:2]))
        errors[str(v_body)] = {
            "linear_rel": float(np.linalg.norm(v[:2] - cmd[:2]) / lin) if lin else None,
            "linear_abs_m_s": float(np.linalg.norm(v[:2] - cmd[:2])),
            "yaw_rel": float(abs(v[2] - cmd[2]) / abs(cmd[2])) if cmd[2] else None,
        }
    return errors


def _grasps(tg) -> dict[str, dict]:
    """Beam and cube grasp-lift-carry runs with scene.xml's options."""
    rec = {}
    for name, kwargs in (("beam", {}), ("cube", dict(part_xml=tg.CUBE_XML, grip_width=0.040, grip_height=0.020))):
        run = tg.grasp_lift_carry(**kwargs)
        rec[f"{name}_grasp"] = {
            "slip_max_mm": run.slip_max * 1e3,
            "rot_max_deg": math.degrees(run.rot_max),
            "slip_after_lift_mm": run.slip_after_lift * 1e3,
            "slip_by_phase_mm": {k: v * 1e3 for k, v in run.slip_by_phase.items()},
            "lift_m": run.lift_height,
            "base_peak_accel_m_s2": run.base_peak_accel,
            "dropped_when_opened_m": run.dropped_when_opened,
        }
    return rec


def _slip_vs_options(tg) -> dict[str, dict]:
    """Beam slip against physics options and grip force; scene.xml has the team scene's options."""
    def options(impratio: float = 30.0, noslip: int = 0, timestep: float = 0.002, cone: int = 1):
        def tune(spec: mujoco.MjSpec) -> None:
            spec.option.impratio = impratio
            spec.option.noslip_iterations = noslip
            spec.option.timestep = timestep
            spec.option.cone = cone
        return tune

    variants = {
        "elliptic, impratio 30 (scene.xml)": {},
        "elliptic, impratio 10": dict(tune=options(10.0)),
        "elliptic, impratio 1": dict(tune=options(1.0)),
        "pyramidal, impratio 1": dict(tune=options(1.0, cone=int(mujoco.mjtCone.mjCONE_PYRAMIDAL))),
        "elliptic, impratio 100": dict(tune=options(100.0)),
        "elliptic, impratio 30, noslip 3": dict(tune=options(noslip=3)),
        "elliptic, impratio 30, timestep 1 ms": dict(tune=options(timestep=0.001)),
        "grip force 2 N": dict(grip_force=2.0),
        "grip force 20 N": dict(grip_force=20.0),
    }
    table = {}
    for name, kwargs in variants.items():
        run = tg.grasp_lift_carry(**kwargs)
        table[name] = {"slip_lift_and_linear_carry_mm": run.slip_by_phase["5:stop"] * 1e3,
                       "slip_max_with_turn_mm": run.slip_max * 1e3,
                       "rot_max_deg": math.degrees(run.rot_max)}
    return table


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/bench_robot.json")
    args = parser.parse_args()
    tm = _load_test_module("test_youbot_model")
    tg = _load_test_module("test_gripper_grasp")
    scene = mujoco.MjModel.from_xml_path(str(R.SCENE_XML))
    rec: dict[str, object] = {"mujoco": mujoco.__version__, "timestep": scene.opt.timestep}
    rec.update(_step_rates(tg, scene))
    rec.update(_arm_figures(tm, scene))
    rec["base_velocity_error"] = _base_velocity_errors(scene)
    rec.update(_grasps(tg))
    rec["beam_slip_vs_options"] = _slip_vs_options(tg)

    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(rec, indent=2))
    sys.stdout.write(json.dumps(rec, indent=2) + "\n")
    rate = rec["scene_steps_per_s"]
    sys.stdout.write(f"scene.xml: {rate:.0f} steps/s = {rate * scene.opt.timestep:.1f}x real time\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
