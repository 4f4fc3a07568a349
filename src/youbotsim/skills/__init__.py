"""The youBot's skills on the physics (paper §VI): pick from the cache, place at a pose, and the
direct robot-to-robot handoff, as non-blocking state machines.

Each control period a skill gets the robot's :class:`~youbotsim.physics.world.RobotObservation` (its
joint encoders, its own noisy delayed localization fix, the other robots' fixes) and the network
messages delivered to it, and returns a :class:`~youbotsim.physics.world.RobotCommand`; the
:class:`~youbotsim.physics.world.World` applies it and steps MuJoCo (``world.tick({name: skill.step})``).
Skills never read ``MjData``; outcomes are judged from the world's ground truth.

Modules:

- :mod:`~youbotsim.skills.base`: the abstract :class:`~youbotsim.skills.base.Skill` (status
  RUNNING / SUCCEEDED / FAILED and a reason, start-up, phase and phase log), the robot's
  context (its own reduced-model mink IK, parameters, cost map, radio) and the primitives:
  navigate (planner + tracker + precision controller on the arm fix), move the arm on a
  ruckig trajectory sampled on the sim clock, open/close the force-limited gripper, localize
  (average fresh fixes), arm and base at once, chains of steps;
- :mod:`~youbotsim.skills.arm`: top-down tool targets in joint 1's plane, carry pose, stations;
- :mod:`~youbotsim.skills.pick`, :mod:`~youbotsim.skills.place`;
- :mod:`~youbotsim.skills.handoff`: the handoff protocol, its names re-exported from
  ``handoff_geometry`` (cells, the giver's grasp, the floor rule), ``handoff_messages``,
  ``handoff_giver``, ``handoff_receiver`` and ``handoff_outcome`` (the ground-truth judge);
- :mod:`~youbotsim.skills.params`: every tunable parameter, named and documented, settable with
  ``--set name=value`` (also ``localization.*`` and ``network.*``);
- :mod:`~youbotsim.skills.scenario`: the handoff trial behind ``youbotsim handoff``.

Where the constants' numbers come from: ``README.md`` in this folder.
"""
