"""Blueprint generator: log cabins, cube walls, rows, pyramids and stairs, beams and cubes
mixed, and sites of several structures, turned and shifted, every one validated.

It sits above the robot model (the G_r edges and the placement stations come from the youBot's
measured geometry), so it is not part of :mod:`youbotsim.blueprint`, which stays free of physics.

Modules:

- :mod:`~youbotsim.generate.parts`: the part types of the shipped models; :class:`Piece`.
- :mod:`~youbotsim.generate.shapes`: one structure's shape in its own frame, per kind.
- :mod:`~youbotsim.generate.reach`: the reach rule (G_r edges, free placement stations).
- :mod:`~youbotsim.generate.generate`: :func:`generate` and :func:`to_yaml`.
"""

from youbotsim.generate.generate import KINDS, ONE_MOUNT_KINDS, PHYSICS_KINDS, SITE_KINDS, grip_widths, Generated, Placed, generate, site_gap, to_yaml
from youbotsim.generate.parts import PART_TYPES, Piece
from youbotsim.generate.shapes import BUILDERS, Shape

__all__ = ["BUILDERS", "KINDS", "ONE_MOUNT_KINDS", "PHYSICS_KINDS", "grip_widths", "PART_TYPES", "SITE_KINDS", "Generated", "Piece", "Placed", "Shape", "generate",
           "site_gap", "to_yaml"]
