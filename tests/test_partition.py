"""Tests of the equal-mass partition."""

from __future__ import annotations

import pytest
from _blueprints import make_blueprint

from conftest import blueprint_file
from youbotsim.blueprint import load_blueprint
from youbotsim.errors import ConfigError
from youbotsim.scheduling.partition import partition


def _grid(nx: int = 8, ny: int = 5):
    parts = [(f"p{i}_{j}", "a" if (i + j) % 2 else "b", (), ()) for i in range(nx) for j in range(ny)]
    pos = {f"p{i}_{j}": (0.5 * i, 0.5 * j, 0.0) for i in range(nx) for j in range(ny)}
    return make_blueprint(parts, {"a": 1.0, "b": 2.0}, positions=pos)


@pytest.mark.parametrize("k", [1, 2, 3, 4, 6, 12])
def test_cells_cover_the_parts_with_nearly_equal_mass(k):
    bp = _grid()
    pa = partition(bp, [f"r{i}" for i in range(k)])
    ids = [p for c in pa.cells.values() for p in c]
    assert sorted(ids) == sorted(bp.ids)
    masses = [pa.mass(r) for r in pa.cells]
    assert max(masses) - min(masses) <= 2 * 2.0  # within two of the heaviest part
    assert pa == partition(bp, [f"r{i}" for i in reversed(range(k))])  # deterministic, order-free


def test_cells_are_spatially_compact():
    bp = _grid()
    pa = partition(bp, ["r0", "r1", "r2", "r3"])
    # Cells' bounding boxes overlap at most along a cut line (zero area): cuts are axis-aligned.
    boxes = []
    for c in pa.cells.values():
        xs = [bp.part(p).pose.position[0] for p in c]
        ys = [bp.part(p).pose.position[1] for p in c]
        boxes.append((min(xs), max(xs), min(ys), max(ys)))
    for i, a in enumerate(boxes):
        for b in boxes[i + 1 :]:
            dx = min(a[1], b[1]) - max(a[0], b[0])
            dy = min(a[3], b[3]) - max(a[2], b[2])
            assert dx <= 0 or dy <= 0


def test_task_location_is_the_cell_centroid():
    bp = _grid(2, 1)
    pa = partition(bp, ["r0"])
    assert pa.task_locations["r0"] == pytest.approx(((0.0 * 2 + 0.5 * 1) / 3, 0.0))


def test_a_dead_robots_cell_is_taken_over_by_the_survivors():
    bp = load_blueprint(blueprint_file("airplane"))
    names = [f"a{i}" for i in range(6)]
    pa = partition(bp, names)
    after = pa.without(["a2"])
    assert "a2" not in after.cells
    assert sorted(p for c in after.cells.values() for p in c) == sorted(bp.ids)
    for r in names:
        if r != "a2":
            assert set(pa.cells[r]) <= set(after.cells[r])  # survivors keep their own cells
    assert after.without(["a4"]) == pa.without(["a4", "a2"])  # depends only on the dead set
    with pytest.raises(ConfigError):
        partition(bp, ["x"]).without(["x"])
