"""The parts a generated blueprint is made of, and a part before it has an id and edges.

The part types are the shipped part models (``models/parts/``): the log-cabin foam beam and
the 40 mm styrofoam cubes, with the sizes, durations and grip widths their README gives. The
beam's support spacing (where a crossing beam rests on it) is read from ``beam.xml`` itself, so
the log cabins follow the model, not a blueprint.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import cache

from youbotsim.assets import parts_dir
from youbotsim.blueprint import PartType
from youbotsim.errors import ConfigError

#: the part types of the shipped models (sizes and grip widths: models/parts/README.md;
#: durations as in the paper's experiments: beams 30 s, cubes 20 s)
BEAM = PartType("beam", "beam.xml", (0.32, 0.07, 0.04), 30.0, 0, 0.024, "log-cabin foam beam")
BLUE_CUBE = PartType("blue_cube", "cube_blue.xml", (0.04, 0.04, 0.04), 20.0, 0, 0.04, "foundation cube")
RED_CUBE = PartType("red_cube", "cube_red.xml", (0.04, 0.04, 0.04), 20.0, 0, 0.04, "finished top cube")
PART_TYPES: dict[str, PartType] = {t.name: t for t in (BEAM, BLUE_CUBE, RED_CUBE)}


@dataclass(frozen=True)
class Piece:
    """A part of a generated shape before it is named and linked.

    Attributes:
        name: name within its structure (unique there), e.g. ``l3_a``.
        type: a key of :data:`PART_TYPES`.
        position: centre of its collision box [m] (the shape's frame, or the site's once placed).
        yaw: rotation about z [rad].
    """

    name: str
    type: str
    position: tuple[float, float, float]
    yaw: float = 0.0

    def moved(self, yaw: float, offset: tuple[float, float]) -> "Piece":
        """This piece turned by ``yaw`` [rad] about the frame's origin, then shifted by
        ``offset`` (x, y) [m]."""
        c, s = math.cos(yaw), math.sin(yaw)
        x, y, z = self.position
        return Piece(self.name, self.type, (c * x - s * y + offset[0], s * x + c * y + offset[1], z),
                     _wrap(self.yaw + yaw))


def _wrap(a: float) -> float:
    """``a`` wrapped to [-pi, pi) [rad]."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@cache
def beam_support_offset() -> float:
    """Distance of the beam's end supports from its centre along its length [m], read from
    ``models/parts/beam.xml`` (geom ``support_pos``)."""
    path = parts_dir() / BEAM.model
    root = ET.parse(path).getroot()
    for geom in root.iter("geom"):
        if geom.get("name") == "support_pos":
            return abs(float(geom.get("pos", "0 0 0").split()[0]))
    raise ConfigError(str(path), "support_pos", "the beam model has no end support geom")


def cube_size() -> float:
    """Edge of a cube [m]."""
    return BLUE_CUBE.size[0]
