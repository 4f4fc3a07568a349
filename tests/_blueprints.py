"""Blueprint objects built in code for the scheduler tests (no YAML, no geometry checks)."""

from __future__ import annotations

from typing import Mapping, Sequence

from youbotsim.blueprint import Blueprint, Part, PartType, Pose


def make_blueprint(
    parts: Sequence[tuple[str, str, Sequence[str], Sequence[str]]],
    types: Mapping[str, float],
    supply: Mapping[str, int] | None = None,
    positions: Mapping[str, tuple[float, float, float]] | None = None,
    name: str = "test",
) -> Blueprint:
    """A blueprint from ``(id, type, depends_on, reach_first)`` tuples and ``{type: tau}``.

    Parts are laid out on a line 0.1 m apart unless ``positions`` says otherwise; each type's
    initial supply is its part count unless ``supply`` says otherwise.
    """
    count = {t: sum(1 for p in parts if p[1] == t) for t in types}
    pts = {
        t: PartType(t, f"{t}.xml", (0.04, 0.04, 0.04), float(tau), int((supply or count).get(t, count[t])), 0.04)
        for t, tau in types.items()
    }
    out = []
    for i, (pid, t, dep, reach) in enumerate(parts):
        pos = (positions or {}).get(pid, (0.1 * i, 0.0, 0.02))
        out.append(Part(pid, t, Pose(pos), tuple(dep), tuple(reach)))
    return Blueprint(name, "<code>", pts, tuple(out))
