"""The physical world: the MuJoCo team scene, the one loop that steps it, and the robots' senses.

- :mod:`.scene`: :func:`~.scene.build_team_scene` and the :class:`~.scene.TeamScene` it
  returns, combining :mod:`.arena` (floor, light, markings, camera), :mod:`.robot_geometry` (the
  robot as the builder sees it), :mod:`.cache` (the part cache's slots and stations) and
  :mod:`.layout` (start poses, the clearance checks), configured by :mod:`.team_config` and
  :mod:`.options` (solver options).
- :mod:`.robot`: the youBot model's spec edits, name index and control conversions.
- :mod:`.world`: steps the physics, applies commands, hands out observations, ground truth.
- :mod:`.localization` (the Vicon stand-in) and :mod:`.network` (the WiFi stand-in).
"""
