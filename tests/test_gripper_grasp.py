"""Friction grasps with the youBot gripper (models/youbot/ + models/parts/).

The part is held by friction alone: the model has no weld and no equality to the part (checked),
opening the fingers drops it (checked). The beam is picked from the floor top-down at its grip
area, lifted 0.3 m and carried with the base at its top acceleration (forward, back, sideways and
a turn); its slip is its displacement in the ``pinch_site`` frame after the fingers closed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import mujoco
import numpy as np
import pytest
from ruckig import InputParameter, Result, Ruckig, Trajectory

from youbotsim import assets
from youbotsim import constants as C
from youbotsim.physics import robot as R

PARTS_DIR = assets.parts_dir()
BEAM_XML = PARTS_DIR / "beam.xml"
CUBE_XML = PARTS_DIR / "cube_blue.xml"
PART_PREFIX = "part0/"

#: Grasp point ahead of the J1 axis [m]: the beam (laid across the arm plane) clears the base front.
PICK_REACH = 0.183
#: Lifted pose: 0.3 m above the grasp, tool pitched 45 deg up from straight down (a 5-DoF arm
#: cannot hold the tool vertical that high: joint 4 would leave its range).
LIFT = 0.3
LIFT_PITCH = math.radians(135.0)


def build_grasp_scene(part_xml: Path, part_height: float, grip_width: float,
                      grip_force: float = R.DEFAULT_GRIP_FORCE,
                      tune: Callable[[mujoco.MjSpec], None] | None = None,
                      ) -> tuple[mujoco.MjModel, float]:
    """scene.xml with one part on the floor ahead of the arm, across the arm plane.

    ``tune`` may edit the spec (e.g. physics options) before compile. Returns the compiled
    model and the world x of the part.
    """
    spec = R.load_robot_spec(R.SCENE_XML)
    if tune is not None:
        tune(spec)
    R.set_grip_width(spec, grip_width)
    R.set_grip_force(spec, grip_force)
    part = mujoco.MjSpec.from_file(str(part_xml))
    x_part = R.J1_AXIS_X + PICK_REACH
    yaw = math.pi / 2  # part x axis (its length) along world y; fingers close across world x
    frame = spec.worldbody.add_frame(pos=[x_part, 0.0, part_height / 2],
                                     quat=[math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])
    spec.attach(part, prefix=PART_PREFIX, frame=frame)
    return spec.compile(), x_part


@dataclass
class GraspRun:
    """What a grasp-lift-carry run measured. Lengths [m], angles [rad]."""

    slip_after_lift: float = 0.0
    slip_max: float = 0.0  #: max displacement in the pinch frame over lift and carry
    rot_max: float = 0.0  #: max rotation in the pinch frame over lift and carry
    slip_by_phase: dict[str, float] = field(default_factory=dict)
    lift_height: float = 0.0  #: rise of the grasp site from the floor pick
    part_contacts: set[str] = field(default_factory=set)  #: robot geoms touching the part
    base_peak_accel: float = 0.0  #: peak 0.2 s-mean linear base acceleration, carry [m/s^2]
    dropped_when_opened: float = 0.0  #: fall of the part after opening [m]


class GraspRig:
    """Steps one robot and one part, with the servo helpers of :mod:`youbotsim.physics.robot`."""

    def __init__(self, model: mujoco.MjModel, x_part: float) -> None:
        self.m = model
        self.d = mujoco.MjData(model)
        self.ix = R.RobotIndex(model)
        self.x_part = x_part
        self.grasp_site = model.site(PART_PREFIX + C.GRASP_SITE).id
        self.part_body = model.body(PART_PREFIX + C.PART_BODY).id
        self.p0 = np.zeros(3)
        self.R0 = np.eye(3)
        mujoco.mj_resetDataKeyframe(model, self.d, model.key(C.HOME_KEYFRAME).id)

    def step(self, n: int = 1) -> None:
        for _ in range(n):
            mujoco.mj_step(self.m, self.d)
        assert not np.any(self.d.warning.number), f"MuJoCo warnings {self.d.warning.number}"

    def part_in_pinch(self) -> tuple[np.ndarray, np.ndarray]:
        """Grasp-site position [m] and orientation in the pinch_site frame."""
        R_w_pinch = self.d.site_xmat[self.ix.pinch_site].reshape(3, 3)
        p = R_w_pinch.T @ (self.d.site_xpos[self.grasp_site] - self.d.site_xpos[self.ix.pinch_site])
        return p, R_w_pinch.T @ self.d.site_xmat[self.grasp_site].reshape(3, 3)

    def slip(self) -> tuple[float, float]:
        p, rot = self.part_in_pinch()
        cos = (np.trace(self.R0.T @ rot) - 1.0) / 2.0
        return float(np.linalg.norm(p - self.p0)), math.acos(min(1.0, max(-1.0, cos)))

    def set_arm(self, q: np.ndarray) -> None:
        self.d.qpos[self.ix.arm_qpos] = q
        self.d.ctrl[self.ix.arm_ctrl] = q
        mujoco.mj_forward(self.m, self.d)

    def tool_line(self, start: tuple[float, float, float], goal: tuple[float, float, float],
                  v_max: float, a_max: float, j_max: float, q5: float, on_step=None) -> None:
        """Move the tool on a straight line in the arm plane, (reach, height, pitch) to
        (reach, height, pitch), timed by a 1-DOF ruckig profile, through the planar IK."""
        start_v, goal_v = np.array(start), np.array(goal)
        length = float(np.linalg.norm(goal_v[:2] - start_v[:2]))
        inp = InputParameter(1)
        inp.current_position, inp.target_position = [0.0], [length]
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v_max], [a_max], [j_max]
        traj = Trajectory(1)
        assert Ruckig(1).calculate(inp, traj) in (Result.Working, Result.Finished)
        t0, h = self.d.time, 1e-4
        while self.d.time - t0 < traj.duration + 0.2:
            t = min(self.d.time - t0 + self.m.opt.timestep, traj.duration)
            s, sd, _ = traj.at_time(t)
            u, ud = s[0] / length, sd[0] / length
            pose = start_v + u * (goal_v - start_v)
            q = R.arm_ik_planar(*pose, q5=q5)
            qd = (R.arm_ik_planar(*(pose + h * ud * (goal_v - start_v)), q5=q5) - q) / h
            self.d.ctrl[self.ix.arm_ctrl] = R.arm_ctrl_from_reference(self.ix, q, qd)
            self.step()
            if on_step is not None:
                on_step()

    def base_run(self, v_world: tuple[float, float, float], duration: float, on_step=None) -> None:
        for _ in range(int(round(duration / self.m.opt.timestep))):
            self.d.ctrl[self.ix.base_ctrl] = v_world
            self.step()
            if on_step is not None:
                on_step()


#: The carry: each base velocity step is a saturated command, so the base accelerates and
#: brakes at its force-limited top rate (1.25 m/s^2, 1.6 rad/s^2).
CARRY = (
    ("forward", (0.8, 0.0, 0.0)), ("stop", (0.0, 0.0, 0.0)),
    ("back", (-0.8, 0.0, 0.0)), ("stop", (0.0, 0.0, 0.0)),
    ("left", (0.0, 0.8, 0.0)), ("stop", (0.0, 0.0, 0.0)),
    ("turn", (0.0, 0.0, 1.6)), ("stop", (0.0, 0.0, 0.0)),
)
CARRY_STEP_TIME = 1.2  # [s] per command


def grasp_lift_carry(part_xml: Path = BEAM_XML, part_height: float = 0.040,
                     grip_width: float = 0.024, grip_height: float = 0.028,
                     grip_force: float = R.DEFAULT_GRIP_FORCE,
                     tune: Callable[[mujoco.MjSpec], None] | None = None) -> GraspRun:
    """Pick a part from the floor top-down, lift it 0.3 m, carry it, open the fingers.

    Args:
        grip_height: height of the part's grasp site above the floor [m].
    """
    model, x_part = build_grasp_scene(part_xml, part_height, grip_width, grip_force, tune)
    rig = GraspRig(model, x_part)
    out = GraspRun()
    q5 = math.pi / 2  # fingers close along world x, across the part
    above = (PICK_REACH, grip_height + 0.06, math.pi)
    at = (PICK_REACH, grip_height, math.pi)
    lifted = (PICK_REACH, grip_height + LIFT, LIFT_PITCH)
    rig.set_arm(R.arm_ik_planar(*above, q5=q5))
    rig.step(150)
    rig.tool_line(above, at, v_max=0.1, a_max=0.3, j_max=2.0, q5=q5)
    rig.d.ctrl[rig.ix.gripper_ctrl] = R.GRIPPER_CLOSED_CTRL
    rig.step(400)
    rig.p0, rig.R0 = rig.part_in_pinch()
    z0 = float(rig.d.site_xpos[rig.grasp_site][2])

    def record() -> None:
        s, a = rig.slip()
        out.slip_max = max(out.slip_max, s)
        out.rot_max = max(out.rot_max, a)
        for k in range(rig.d.ncon):
            c = rig.d.contact[k]
            b1, b2 = model.geom_bodyid[c.geom1], model.geom_bodyid[c.geom2]
            if rig.part_body in (b1, b2):
                other = c.geom2 if b1 == rig.part_body else c.geom1
                if model.geom_bodyid[other] != 0:  # robot geoms only, not the floor
                    out.part_contacts.add(model.geom(other).name)

    rig.tool_line(at, lifted, v_max=0.3, a_max=1.0, j_max=5.0, q5=q5, on_step=record)
    rig.step(100)
    record()
    out.lift_height = float(rig.d.site_xpos[rig.grasp_site][2]) - z0
    out.slip_after_lift = rig.slip()[0]
    base_speed: list[float] = []

    def record_carry() -> None:
        record()
        base_speed.append(float(np.linalg.norm(rig.d.qvel[rig.ix.base_dof[:2]])))

    for name, v in CARRY:
        rig.base_run(v, CARRY_STEP_TIME, on_step=record_carry)
        out.slip_by_phase[f"{len(out.slip_by_phase)}:{name}"] = rig.slip()[0]
    window = int(round(0.2 / model.opt.timestep))  # mean acceleration over 0.2 s windows
    speed = np.asarray(base_speed)
    out.base_peak_accel = float(np.max(np.abs(speed[window:] - speed[:-window]))) / 0.2
    # open: the part must fall (nothing but friction held it)
    z_held = float(rig.d.xpos[rig.part_body][2])
    rig.d.ctrl[rig.ix.gripper_ctrl] = R.GRIPPER_OPEN_CTRL
    rig.step(400)
    out.dropped_when_opened = z_held - float(rig.d.xpos[rig.part_body][2])
    return out


def test_model_has_no_constraint_on_the_part() -> None:
    model, _ = build_grasp_scene(BEAM_XML, 0.040, 0.024)
    part = model.body(PART_PREFIX + C.PART_BODY).id
    for e in range(model.neq):
        assert model.eq_type[e] == mujoco.mjtEq.mjEQ_JOINT  # only the finger coupling
        for obj in model.eq_obj1id[e], model.eq_obj2id[e]:
            assert model.jnt_bodyid[obj] != part
    assert model.body_weldid[part] == part  # free body


@pytest.fixture(scope="module")
def beam_run() -> GraspRun:
    return grasp_lift_carry()


def test_beam_held_by_friction_slips_under_2_mm(beam_run: GraspRun) -> None:
    assert beam_run.lift_height == pytest.approx(LIFT, abs=0.005)
    assert beam_run.part_contacts <= set(C.FINGER_PAD_GEOMS), beam_run.part_contacts
    assert beam_run.part_contacts == set(C.FINGER_PAD_GEOMS)
    assert beam_run.slip_max < 0.002, beam_run
    assert beam_run.rot_max < math.radians(1.0), beam_run
    # the carry really was at the base's top acceleration
    assert beam_run.base_peak_accel == pytest.approx(R.BASE_MAX_ACCELERATION, rel=0.05)


def test_beam_falls_when_the_fingers_open(beam_run: GraspRun) -> None:
    assert beam_run.dropped_when_opened > 0.2


def test_cube_held_by_friction() -> None:
    run = grasp_lift_carry(CUBE_XML, part_height=0.040, grip_width=0.040, grip_height=0.020)
    assert run.lift_height == pytest.approx(LIFT, abs=0.005)
    assert run.part_contacts == set(C.FINGER_PAD_GEOMS)
    assert run.slip_max < 0.002, run
    assert run.dropped_when_opened > 0.2


def test_mount_gap_and_grip_force_edits() -> None:
    spec = R.load_robot_spec()
    R.set_grip_width(spec, 0.040)
    R.set_grip_force(spec, 4.0)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    pads = [model.geom(n).id for n in C.FINGER_PAD_GEOMS]
    y_palm = data.xmat[model.body(C.GRIPPER_PALM_BODY).id].reshape(3, 3)[:, 1]
    faces = [float(np.dot(data.geom_xpos[g], y_palm)) - s * model.geom_size[g][1]
             for g, s in zip(pads, (1.0, -1.0))]
    assert faces[0] - faces[1] == pytest.approx(0.040 - R.MOUNT_GAP_UNDERSIZE)
    act = model.actuator(C.GRIPPER_ACTUATOR)
    assert act.forcerange == pytest.approx((-4.0, 4.0))
    with pytest.raises(Exception):
        R.set_grip_width(spec, 0.010)
    with pytest.raises(Exception):
        R.set_grip_force(spec, -1.0)


def test_grip_below_the_friction_limit_cannot_lift_the_beam() -> None:
    """With 2 mu F below the beam's weight the pads slide off: the grasp is friction-limited."""
    model, _ = build_grasp_scene(BEAM_XML, 0.040, 0.024)
    part = model.body(PART_PREFIX + C.PART_BODY).id
    weight = float(model.body_subtreemass[part]) * float(np.linalg.norm(model.opt.gravity))
    mu = float(model.geom_friction[model.geom(C.FINGER_PAD_GEOMS[0]).id][0])
    run = grasp_lift_carry(grip_force=0.8 * weight / (2.0 * mu))
    assert run.lift_height < 0.01
