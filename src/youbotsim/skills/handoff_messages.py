"""The messages of the handoff (paper §VI-C), sent over the simulated network.

The giver broadcasts :class:`HandoffOffer` (where the part is and where to grasp it, as it
computes it) until the receiver reports :class:`HandoffGrasped` (reported again while offers
sent after the report keep coming: it was lost); it then opens and reports
:class:`HandoffReleased`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from youbotsim.motion.planar import angle_distance
from youbotsim.skills.arm import planar_yaw

FloatArray = NDArray[np.float64]


#: the receiver's label of a part whose name has not reached it (yet): the giver's word of
#: it (its Arrived, every offer) was lost on the network
UNKNOWN_PART = "unknown/"


@dataclass(frozen=True)
class HandoffOffer:
    """Giver -> receiver: where the part is and where to grasp it, as the giver computes it.

    Attributes:
        giver: sender.
        seq: increasing number of the offer.
        stamp: capture time of the base fix the computation used [s].
        T_world_part: the part's pose (4x4) from the giver's fix, encoders and FK.
        p_part_grasp: where the receiver should grasp, in the part frame [m].
        on_floor: the part rests on the floor (a floor handoff: ``stamp`` is then the time
            of the release, and the pose is the one computed then).
        part: the part's name as the giver knows it (``""``: not given); every offer carries
            it, so a receiver whose word of the part was lost learns it from any offer.
    """

    giver: str
    seq: int
    stamp: float
    T_world_part: FloatArray
    p_part_grasp: tuple[float, float, float]
    on_floor: bool = False
    part: str = ""


@dataclass(frozen=True)
class HandoffGrasped:
    """Receiver -> giver: my fingers are closed on the part (from my encoders)."""

    receiver: str
    offer_seq: int


@dataclass(frozen=True)
class HandoffReleased:
    """Giver -> receiver: my gripper is open."""

    giver: str


def offer_difference(a: HandoffOffer, b: HandoffOffer) -> tuple[float, float]:
    """(distance between the two offered grasp points [m], yaw difference of the part [rad])."""
    pa = a.T_world_part[:3, :3] @ np.asarray(a.p_part_grasp) + a.T_world_part[:3, 3]
    pb = b.T_world_part[:3, :3] @ np.asarray(b.p_part_grasp) + b.T_world_part[:3, 3]
    dyaw = angle_distance(planar_yaw(a.T_world_part), planar_yaw(b.T_world_part))
    return float(np.linalg.norm(pa - pb)), float(dyaw)
