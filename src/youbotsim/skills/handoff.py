"""Direct robot-to-robot handoff (paper §VI-C): the protocol, and every name of it in one place.

Protocol (messages go over the simulated network, :class:`~youbotsim.physics.network.Network`):

1. The giver (delivery robot) drives to its station in the cell, holding the part in the carry
   pose, fine-positions on its arm fix and presents the part.
2. From its own localized pose and kinematic model (encoders + forward kinematics) it computes
   where the part is and where the receiver must grasp it, and broadcasts that
   (:class:`HandoffOffer`) every ``handoff_offer_period``.
3. The receiver (assembly robot), its arm raised out of the way from the start, waits for an
   offer, drives to the matching station, localizes, aims its open gripper at the offered grasp
   point (re-aiming while the newest offer moves beyond the tolerances), descends top-down,
   closes and judges the grasp from its finger encoders (a miss: retry on the newest offer).
   Then it reports :class:`HandoffGrasped`, and again whenever an offer arrives that the
   giver sent too long after the report to have heard it (the offers are the report's
   implicit acknowledgement; :meth:`HandoffReceiver.report_unheard`).
4. The giver opens on that report, lifts its empty gripper clear of the part, reports
   :class:`HandoffReleased`, backs away and takes its carry pose. The receiver backs away with
   the part once the release report arrives (or ``release_timeout`` after its latest grasp
   report: a lost release costs that wait), lifts it and takes the carry pose.

A part whose grip area takes one gripper only (a 40 mm cube; :func:`handoff_on_floor`) is
handed over **on the floor**, as in the authors' prior work: same cell, same stations, same
messages; the giver sets it down at the cell centre before it offers it
(:attr:`HandoffOffer.on_floor`), and the receiver picks it up from there.

Modules:

- :mod:`~youbotsim.skills.handoff_geometry`: the cell (:class:`HandoffCell`,
  :func:`handoff_cell`, :func:`cell_facing`), the giver's grasp (:func:`giver_grasp_plan`) and
  the floor rule (:func:`handoff_on_floor`);
- :mod:`~youbotsim.skills.handoff_messages`: the messages and :func:`offer_difference`;
- :mod:`~youbotsim.skills.handoff_giver`: :class:`HandoffGiver`;
- :mod:`~youbotsim.skills.handoff_receiver`: :class:`HandoffReceiver`;
- :mod:`~youbotsim.skills.handoff_outcome`: :func:`handoff_outcome`, the ground-truth judge
  (the skills only report what they believe).
"""

from __future__ import annotations

from youbotsim.skills.handoff_geometry import (
    GRASP_SITE_Z,
    PALM_LENGTH,
    HandoffCell,
    cell_facing,
    giver_grasp_plan,
    handoff_cell,
    handoff_on_floor,
    present_part_pose,
)
from youbotsim.skills.handoff_giver import HandoffGiver, rest_height
from youbotsim.skills.handoff_messages import HandoffGrasped, HandoffOffer, HandoffReleased, offer_difference
from youbotsim.skills.handoff_outcome import HandoffOutcome, handoff_outcome
from youbotsim.skills.handoff_receiver import WAIT_ARM, HandoffReceiver

__all__ = [
    "GRASP_SITE_Z",
    "PALM_LENGTH",
    "WAIT_ARM",
    "HandoffCell",
    "HandoffGiver",
    "HandoffGrasped",
    "HandoffOffer",
    "HandoffOutcome",
    "HandoffReceiver",
    "HandoffReleased",
    "cell_facing",
    "giver_grasp_plan",
    "handoff_cell",
    "handoff_on_floor",
    "handoff_outcome",
    "offer_difference",
    "present_part_pose",
    "rest_height",
]
