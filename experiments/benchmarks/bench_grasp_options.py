"""Which physics options hold a friction grasp? Slip of a beam in the youBot gripper while the
base accelerates at its top rate, and the cost per step of each setting (one core).

The rig is the real youBot model (models/youbot/youbot.xml) with the arm bent so the gripper
points down, holding a foam beam (models/parts/beam.xml) by its grip area in the air: friction
alone holds it (no weld, no equality). After 0.5 s of settling the base is commanded from 0 to
0.8 m/s and back to 0 along x; the force-limited base actuator makes that a 1.25 m/s^2
acceleration and deceleration (its forcerange = robot mass x 1.25 m/s^2). Slip is the largest
displacement of the beam's grasp_site relative to the pinch_site, in the gripper palm frame,
after settling; pivot is the largest rotation of the beam relative to the palm.

The cost per step is measured on the team scene with four robots and the tower's 12 beams
stacked at their blueprint poses with sleeping off (the contact-heavy case), arms at home,
pinned to one CPU and timed by the process's CPU time.

Writes raw records to ``out/bench/grasp_options.json`` first, then prints a Markdown table.

    .venv/bin/python experiments/benchmarks/bench_grasp_options.py [--quick]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time
from dataclasses import asdict, replace
from pathlib import Path

import mujoco
import numpy as np

from youbotsim import assets
from youbotsim import constants as C
from youbotsim.blueprint import load_blueprint
from youbotsim.physics import robot as youbot
from youbotsim.physics.cache import PARTS_DIR
from youbotsim.physics.options import PhysicsOptions
from youbotsim.physics.robot_geometry import default_robot
from youbotsim.physics.scene import TeamConfig, build_team_scene

ARM_POSE = (0.0, 0.55, 1.05, 1.5416, 0.0)  #: J2 + J3 + J4 = pi: tool straight down
SETTINGS: list[tuple[str, dict]] = [
    ("pyramidal, impratio 1", dict(cone="pyramidal", impratio=1.0)),
    ("elliptic, impratio 1", dict(impratio=1.0)),
    ("elliptic, impratio 10", dict(impratio=10.0)),
    ("elliptic, impratio 10, noslip 3", dict(impratio=10.0, noslip_iterations=3)),
    ("elliptic, impratio 30", dict(impratio=30.0)),
    ("elliptic, impratio 100", dict(impratio=100.0)),
    ("elliptic, impratio 10, timestep 1 ms", dict(impratio=10.0, timestep=0.001, solref_timeconst=0.01)),
    ("elliptic, impratio 10, timestep 4 ms", dict(impratio=10.0, timestep=0.004, solref_timeconst=0.01)),
]


#: (key, grip force [N], base axis, grasp offset along the beam [m])
SCENARIOS = [
    ("along", 10.0, 0, 0.0),
    ("across", 10.0, 1, 0.0),
    ("offset", 10.0, 0, 0.04),
    ("weak", 0.3, 0, 0.0),
]


def _apply_options(spec: mujoco.MjSpec, p: PhysicsOptions) -> None:
    o = spec.option
    o.timestep = p.timestep
    o.cone = mujoco.mjtCone.mjCONE_ELLIPTIC if p.cone == "elliptic" else mujoco.mjtCone.mjCONE_PYRAMIDAL
    o.impratio = p.impratio
    o.noslip_iterations = p.noslip_iterations
    o.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST


def build_rig(p: PhysicsOptions, grip_force: float, offset: float = 0.0) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The youBot holding a beam in the air, arm at ARM_POSE, fingers on the grip faces,
    ``offset`` [m] off the beam's centre along the beam."""
    robot = default_robot()
    # forward kinematics of the robot alone for the pinch site and the finger direction
    m0 = robot.make_spec(0.024).compile()
    d0 = mujoco.MjData(m0)
    for name, q in zip(C.ARM_JOINTS, ARM_POSE):
        d0.qpos[m0.jnt_qposadr[mujoco.mj_name2id(m0, mujoco.mjtObj.mjOBJ_JOINT, name)]] = q
    mujoco.mj_forward(m0, d0)
    sid = mujoco.mj_name2id(m0, mujoco.mjtObj.mjOBJ_SITE, C.PINCH_SITE)
    p_pinch = d0.site_xpos[sid].copy()
    R_palm = d0.xmat[mujoco.mj_name2id(m0, mujoco.mjtObj.mjOBJ_BODY, C.GRIPPER_PALM_BODY)].reshape(3, 3)
    y = R_palm[:, 1]  # fingers close along the palm's y
    z = np.array([0.0, 0.0, 1.0])
    x = np.cross(y, z)
    R_part = np.column_stack([x, y, z])
    q_part = np.zeros(4)
    mujoco.mju_mat2Quat(q_part, R_part.flatten())
    p_part = p_pinch - R_part @ np.array([offset, 0.0, 0.008])  # grasp_site at the pinch site

    spec = mujoco.MjSpec()
    _apply_options(spec, p)
    rs = robot.make_spec(0.024)
    youbot.set_grip_force(rs, grip_force)
    spec.attach(rs, prefix="r/", frame=spec.worldbody.add_frame())
    beam = mujoco.MjSpec.from_file(str(PARTS_DIR / "beam.xml"))
    for g in beam.geoms:
        if g.contype or g.conaffinity:
            g.solref = [p.solref_timeconst, 1.0]
    spec.attach(beam, prefix="b/", frame=spec.worldbody.add_frame(pos=p_part.tolist(), quat=q_part.tolist()))
    m = spec.compile()
    d = mujoco.MjData(m)
    for name, q in zip(C.ARM_JOINTS, ARM_POSE):
        d.qpos[m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "r/" + name)]] = q
        d.ctrl[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, "r/" + name)] = q
    # fingers on the grip faces: the pads are 0.010 apart at joint 0, the grip area 0.024 wide
    for name in C.FINGER_JOINTS:
        d.qpos[m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "r/" + name)]] = 0.007
    d.ctrl[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, "r/" + C.GRIPPER_ACTUATOR)] = 0.0
    mujoco.mj_forward(m, d)
    return m, d


def measure_slip(p: PhysicsOptions, grip_force: float, axis: int = 0, offset: float = 0.0) -> dict:
    """Slip [mm] and pivot [deg] of the held beam over the acceleration run.

    Args:
        p: physics options.
        grip_force: the gripper actuator's force limit [N].
        axis: base axis driven, 0 = world x (along the beam), 1 = world y (across the pads).
        offset: grasp offset from the beam's centre along the beam [m].
    """
    m, d = build_rig(p, grip_force, offset)
    pinch = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "r/" + C.PINCH_SITE)
    grasp = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "b/" + C.GRASP_SITE)
    palm = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "r/" + C.GRIPPER_PALM_BODY)
    part = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "b/" + C.PART_BODY)
    ax = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, "r/" + C.BASE_ACTUATORS[axis])
    dof = m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "r/" + C.BASE_JOINTS[axis])]

    def rel() -> tuple[np.ndarray, np.ndarray]:
        R = d.xmat[palm].reshape(3, 3)
        dp = R.T @ (d.site_xpos[grasp] - d.site_xpos[pinch])
        Rrel = R.T @ d.xmat[part].reshape(3, 3)
        return dp, Rrel

    # timeline [s]: settle 0.5, accelerate (0 -> 0.8 m/s), cruise, decelerate, hold
    t_settle, t_go, t_stop, t_end = 0.5, 0.5, 1.9, 3.0
    n = int(round(t_end / m.opt.timestep))
    dp0 = R0 = None
    slip = pivot = 0.0
    vmax = amax = 0.0
    v_prev = 0.0
    failed = False
    for i in range(n):
        t = i * m.opt.timestep
        d.ctrl[ax] = 0.8 if t_go <= t < t_stop else 0.0
        mujoco.mj_step(m, d)
        if not np.all(np.isfinite(d.qpos)):
            failed = True
            break
        if t >= t_settle and dp0 is None:
            dp0, R0 = rel()
        if dp0 is not None:
            dp, Rr = rel()
            slip = max(slip, float(np.linalg.norm(dp - dp0)))
            cosang = (np.trace(R0.T @ Rr) - 1.0) / 2.0
            pivot = max(pivot, math.degrees(math.acos(min(1.0, max(-1.0, cosang)))))
            v = float(d.qvel[dof])
            amax = max(amax, abs(v - v_prev) / m.opt.timestep)
            vmax = max(vmax, abs(v))
            v_prev = v
    dropped = failed or slip > 0.02
    return dict(slip_mm=1e3 * slip, pivot_deg=pivot, dropped=dropped, base_vmax=vmax, base_amax=amax)


def measure_cost(p: PhysicsOptions, seconds: float) -> dict:
    """Wall time per mj_step [us] of the 4-robot tower scene with the tower stacked, sleep off."""
    scene = build_team_scene(
        load_blueprint(assets.blueprint_path("tower")),
        TeamConfig(n_robots=4, physics=replace(p, sleep=False)),
    )
    m = scene.model
    d = scene.make_data()
    scene.place_blueprint(d)
    n = int(round(seconds / m.opt.timestep))
    for _ in range(50):
        mujoco.mj_step(m, d)
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(n):
        mujoco.mj_step(m, d)
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0  # CPU time of this process: robust to other load
    return dict(
        us_per_step=1e6 * cpu / n,
        us_per_sim_second=1e6 * cpu / (n * m.opt.timestep),
        wall_us_per_step=1e6 * wall / n,
        ncon=int(d.ncon),
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="shorter cost runs")
    ap.add_argument("--out", default="out/bench/grasp_options.json")
    args = ap.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    records = []
    for label, kw in SETTINGS:
        p = replace(PhysicsOptions(), **kw)
        rec = dict(setting=label, options=asdict(p))
        for key, force, axis, offset in SCENARIOS:
            rec[key] = measure_slip(p, force, axis, offset)
        rec["cost"] = measure_cost(p, 1.0 if args.quick else 3.0)
        records.append(rec)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(dict(mujoco=mujoco.__version__, records=records), indent=1))
    lines = [
        "| setting | along beam: slip [mm] / pivot [deg] | across pads | 4 cm off centre | 0.3 N grip | step [us] | x real time |",
        "|---|---|---|---|---|---|---|",
    ]

    def fmt(x: dict) -> str:
        return "dropped" if x["dropped"] else f"{x['slip_mm']:.2f} / {x['pivot_deg']:.2f}"

    for r in records:
        c = r["cost"]
        cells = " | ".join(fmt(r[k]) for k, *_ in SCENARIOS)
        lines.append(
            f"| {r['setting']} | {cells} | {c['us_per_step']:.0f} | {1e6 / c['us_per_sim_second']:.1f} |"
        )
    print("\n".join(lines))  # the table is the script's result


if __name__ == "__main__":
    main()
