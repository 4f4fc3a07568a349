"""Blueprints: the target structure, its part types and its two constraint graphs.

A blueprint is a YAML file (format in ``blueprints/README.md``) loaded into frozen dataclasses.
Coordinates are in the build-area frame; an edge ``(u, v)`` of G_p (``depends_on``) or G_r
(``reach_first``) means *u must be placed before v*.

Loading (:func:`load_blueprint`, :func:`parse_blueprint`) validates fully and raises
:class:`~youbotsim.errors.BlueprintError` naming the file, the part and the field at fault.
:func:`validate_blueprint` runs the same structural and geometric checks on a
:class:`Blueprint` built in code.

Modules:

- :mod:`~youbotsim.blueprint.model`: :class:`Pose`, :class:`PartType`, :class:`Part`,
  :class:`Blueprint`.
- :mod:`~youbotsim.blueprint.load`: files and YAML text to a validated blueprint.
- :mod:`~youbotsim.blueprint.yaml_source`: YAML reading that keeps line numbers.
- :mod:`~youbotsim.blueprint.validate`: the checks, in the order they run.
- :mod:`~youbotsim.blueprint.graphs`: cycle search and topological order.
- :mod:`~youbotsim.blueprint.geometry`: collision boxes, overlap and support.
- :mod:`~youbotsim.blueprint.physical`: what the physics can hold (``validate --physical``).
"""

from youbotsim.blueprint.geometry import (
    TOLERANCE,
    UPRIGHT_ANGLE,
    Box,
    box_penetration,
    candidate_pairs,
    footprint_penetration,
    part_box,
    part_boxes,
    support_relations,
)
from youbotsim.blueprint.graphs import find_cycle, topological_order
from youbotsim.blueprint.load import (
    MAX_FILE_BYTES,
    MAX_YAW,
    NAME_PATTERN,
    PART_KEYS,
    QUATERNION_NORM_TOLERANCE,
    TOP_KEYS,
    TYPE_KEYS,
    load_blueprint,
    parse_blueprint,
)
from youbotsim.blueprint.model import Blueprint, Part, PartType, Pose, SiteSpec
from youbotsim.blueprint.physical import check_physical
from youbotsim.blueprint.validate import (
    MAX_COORDINATE,
    MAX_SIZE,
    MAX_SUPPLY,
    MAX_TAU,
    MIN_SIZE,
    validate_blueprint,
)
from youbotsim.blueprint.yaml_source import describe
from youbotsim.errors import BlueprintError

__all__ = [
    "MAX_COORDINATE",
    "MAX_FILE_BYTES",
    "MAX_SIZE",
    "MAX_SUPPLY",
    "MAX_TAU",
    "MAX_YAW",
    "MIN_SIZE",
    "NAME_PATTERN",
    "PART_KEYS",
    "QUATERNION_NORM_TOLERANCE",
    "TOLERANCE",
    "TOP_KEYS",
    "TYPE_KEYS",
    "UPRIGHT_ANGLE",
    "Blueprint",
    "BlueprintError",
    "Box",
    "Part",
    "PartType",
    "Pose",
    "SiteSpec",
    "box_penetration",
    "candidate_pairs",
    "check_physical",
    "describe",
    "find_cycle",
    "footprint_penetration",
    "load_blueprint",
    "parse_blueprint",
    "part_box",
    "part_boxes",
    "support_relations",
    "topological_order",
    "validate_blueprint",
]
