"""Every MJCF name used from Python, in one place.

Robot names are local to ``models/youbot/youbot.xml``; in a team scene each robot is attached
with the prefix :func:`robot_prefix` (``youbot0/``, ``youbot1/``, ...), so the full name of a
robot element is ``robot_prefix(i) + NAME``.
"""

from __future__ import annotations

# --- robot (models/youbot/youbot.xml) -----------------------------------------------------
ROBOT_ROOT_BODY = "base_footprint"  #: body carrying the three planar base joints, at floor level
BASE_BODY = "base_link"
BASE_JOINTS = ("base_x", "base_y", "base_yaw")  #: slide x, slide y, hinge z (world frame)
BASE_ACTUATORS = ("base_x", "base_y", "base_yaw")  #: velocity actuators on BASE_JOINTS
ARM_BODIES = tuple(f"arm_link_{i}" for i in range(6))
ARM_JOINTS = tuple(f"arm_joint_{i}" for i in range(1, 6))
ARM_ACTUATORS = ARM_JOINTS  #: position actuators, named after their joints
GRIPPER_PALM_BODY = "gripper_palm_link"
FINGER_BODIES = ("gripper_finger_link_l", "gripper_finger_link_r")
FINGER_JOINTS = ("gripper_finger_joint_l", "gripper_finger_joint_r")
FINGER_PAD_GEOMS = ("finger_pad_l", "finger_pad_r")
GRIPPER_ACTUATOR = "gripper"  #: one force-limited actuator driving both coupled fingers
GRIPPER_TENDON = "gripper_split"
PINCH_SITE = "pinch_site"  #: tool point between the finger pads
BASE_MARKER_SITE = "base_marker"  #: what localization tracks for the base
ARM_MARKER_SITE = "arm_marker"  #: what localization tracks for the arm (on the gripper palm)
HOME_KEYFRAME = "home"


def robot_prefix(index: int) -> str:
    """Prefix of robot ``index`` in a team scene, e.g. ``youbot0/``."""
    return f"youbot{index}/"


# --- parts (models/parts/) -----------------------------------------------------------------
GRASP_SITE = "grasp_site"  #: on every part, at the centre of its grip area
PART_BODY = "part"  #: the free body of every part model (models/parts/*.xml)
PART_JOINT = "part_free"  #: its free joint


def part_prefix(type_name: str, index: int) -> str:
    """Prefix of the ``index``-th part of ``type_name`` in a team scene, e.g. ``beam_03/``."""
    return f"{type_name}_{index:02d}/"


# --- team scene ----------------------------------------------------------------------------
FLOOR_GEOM = "floor"
BUILD_AREA_SITE = "build_area"  #: at the blueprint origin
CACHE_SITE = "cache"  #: origin of the part cache
OVERVIEW_CAMERA = "overview"
