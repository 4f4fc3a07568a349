#!/usr/bin/env python3
"""Generate ``blueprints/airplane.yaml``: the paper's Fig. 1/Fig. 2 airplane, built from boxes.

Deterministic: the same script writes the same file byte for byte. Run it from anywhere::

    python blueprints/make_airplane.py            # writes blueprints/airplane.yaml
    python blueprints/make_airplane.py --check    # exit 1 if the committed file is stale

The plane is abstract (the Fig. 2 simulator has no physics), but its geometry is consistent,
so it passes ``youbotsim validate`` including the overlap and support checks: every box stands
on the ground or on the boxes it lists in ``depends_on``. Units: metres, seconds.

Layout (x along the fuselage, nose at -x; y to the right wing; z up):

- Fuselage, 9 stations at x = -2.0 ... 2.0 (0.5 m apart), 8 bays between them.
  Wireframe: two ``fuselage_post`` columns per station (y = ±0.35), a ``fuselage_rib`` across
  their tops, three ``fuselage_stringer`` members per bay along the rib tops (y = -0.35, 0,
  +0.35). Interior: two ``cabin_seat`` blocks per bay on the cabin floor (z = 0).
  Skin (all of type ``fuselage_panel``, one 0.45 x 0.50 x 0.02 m panel): two side panels per
  bay, stood on edge between the posts (quaternion: 90° about x), and two roof panels per bay
  on the stringers (yaw 90°).
- Two wings (y > 0 and y < 0), each: ``wing_strut`` columns on the ground in two lines
  (front and rear spar, x = -0.4 and 0.1) at 5 span stations, ``wing_spar`` segments on the
  struts, ``wing_rib`` members across both spars at each station, ``wing_skin`` panels on
  the ribs.
- Tail, behind the fuselage at x = 2.3 ... 2.7: the same strut/spar/rib/skin build as a wing
  for the horizontal stabiliser, with a ``tail_fin`` of three stacked blocks on its centre.

Constraints:

- G_p (``depends_on``): what a part rests on (found and checked by the validator), plus the
  frame members a panel is carried by: a side panel stands on the floor but is fixed to the
  two posts beside it, so it lists them.
- G_r (``reach_first``): a seat is placed before the panels that close over it. Once the roof
  panel above it or the side panel beside it is in place, an arm working from outside the
  fuselage can no longer get a grasped seat into its bay (the roof blocks the top-down
  approach, the 0.5 m side wall the approach over the side), so each seat is a G_r
  predecessor of the side panel and the roof panel of its half of the bay.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Sequence

OUT = Path(__file__).resolve().with_name("airplane.yaml")

#: assembly durations of the abstract simulator [s]
TAU = {
    "fuselage_post": 1.0,
    "fuselage_rib": 1.0,
    "fuselage_stringer": 1.0,
    "fuselage_panel": 2.0,
    "cabin_seat": 1.5,
    "wing_strut": 1.0,
    "wing_spar": 1.0,
    "wing_rib": 1.0,
    "wing_skin": 2.0,
    "tail_strut": 1.0,
    "tail_spar": 1.0,
    "tail_rib": 1.0,
    "tail_skin": 2.0,
    "tail_fin": 1.5,
}

#: collision box (x, y, z) of each type [m]
SIZE = {
    "fuselage_post": (0.05, 0.05, 0.50),
    "fuselage_rib": (0.05, 0.75, 0.05),
    "fuselage_stringer": (0.50, 0.05, 0.05),
    "fuselage_panel": (0.45, 0.50, 0.02),
    "cabin_seat": (0.20, 0.20, 0.30),
    "wing_strut": (0.05, 0.05, 0.30),
    "wing_spar": (0.05, 0.50, 0.05),
    "wing_rib": (0.55, 0.05, 0.05),
    "wing_skin": (0.55, 0.50, 0.02),
    "tail_strut": (0.05, 0.05, 0.50),
    "tail_spar": (0.05, 0.40, 0.05),
    "tail_rib": (0.45, 0.05, 0.05),
    "tail_skin": (0.45, 0.40, 0.02),
    "tail_fin": (0.45, 0.04, 0.12),
}

DESCRIPTION = {
    "fuselage_post": "fuselage frame: vertical column, one per side per station",
    "fuselage_rib": "fuselage frame: transverse member across the tops of a station's posts",
    "fuselage_stringer": "fuselage frame: longitudinal member on the ribs, one bay long",
    "fuselage_panel": "fuselage skin panel (side panels stood on edge, roof panels flat)",
    "cabin_seat": "cabin interior: a seat block on the cabin floor",
    "wing_strut": "wing: ground column under a spar",
    "wing_spar": "wing: spanwise spar segment between two struts",
    "wing_rib": "wing: chordwise rib across both spars",
    "wing_skin": "wing: skin panel between two ribs",
    "tail_strut": "tail: ground column under a stabiliser spar",
    "tail_spar": "tail: spanwise stabiliser spar segment",
    "tail_rib": "tail: chordwise stabiliser rib",
    "tail_skin": "tail: stabiliser skin panel",
    "tail_fin": "tail: vertical fin block, stacked three high",
}

STATIONS = [-2.0 + 0.5 * i for i in range(9)]  # fuselage station x [m]
POST_Y = 0.35  # post / side-panel line [m]
POST_H = SIZE["fuselage_post"][2]
RIB_Z = POST_H + 0.025  # rib centre [m]
STRINGER_Z = POST_H + 0.05 + 0.025
ROOF_Z = POST_H + 0.10 + 0.01
WING_SPAN_Y = [0.5, 1.0, 1.5, 2.0, 2.5]  # wing stations (right wing) [m]
WING_SPAR_X = (-0.4, 0.1)  # front and rear spar x [m]
TAIL_SPAN_Y = [-0.8, -0.4, 0.0, 0.4, 0.8]
TAIL_SPAR_X = (2.3, 2.7)

SIDE_PANEL_Q = (math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0)  # 90° about x
QUARTER_TURN = math.pi / 2


def _num(x: float) -> str:
    r = round(x, 6)
    if r == 0:
        r = 0.0
    return repr(float(r))


class Plane:
    """Collects parts in placement-friendly file order."""

    def __init__(self) -> None:
        self.parts: list[dict] = []
        self.comments: dict[int, str] = {}

    def section(self, text: str) -> None:
        self.comments[len(self.parts)] = text

    def add(self, pid: str, ptype: str, pos: tuple[float, float, float], *, yaw: float | None = None,
            quaternion: tuple[float, ...] | None = None, depends_on: Sequence[str] = (),
            reach_first: Sequence[str] = ()) -> str:
        self.parts.append(dict(id=pid, type=ptype, pos=pos, yaw=yaw, quaternion=quaternion,
                               depends_on=list(depends_on), reach_first=list(reach_first)))
        return pid


def side(y: float) -> str:
    return "r" if y > 0 else "l"


def build() -> Plane:
    pl = Plane()
    bays = range(len(STATIONS) - 1)
    sides = (-POST_Y, POST_Y)

    # --- fuselage wireframe -----------------------------------------------------------------
    pl.section("fuselage wireframe: posts, ribs, stringers")
    post = {}
    for i, x in enumerate(STATIONS):
        for y in sides:
            post[i, y] = pl.add(f"fus_post_{i}{side(y)}", "fuselage_post", (x, y, POST_H / 2))
    rib = {}
    for i, x in enumerate(STATIONS):
        rib[i] = pl.add(f"fus_rib_{i}", "fuselage_rib", (x, 0.0, RIB_Z),
                        depends_on=[post[i, -POST_Y], post[i, POST_Y]])
    stringer = {}
    for b in bays:
        xc = STATIONS[b] + 0.25
        for y, tag in ((-POST_Y, "l"), (0.0, "c"), (POST_Y, "r")):
            stringer[b, tag] = pl.add(f"fus_stringer_{b}{tag}", "fuselage_stringer", (xc, y, STRINGER_Z),
                                      depends_on=[rib[b], rib[b + 1]])

    # --- cabin interior --------------------------------------------------------------------
    pl.section("cabin interior: seats on the cabin floor, before the panels that close over them")
    seat = {}
    for b in bays:
        xc = STATIONS[b] + 0.25
        for y in (-0.175, 0.175):
            seat[b, side(y)] = pl.add(f"seat_{b}{side(y)}", "cabin_seat", (xc, y, 0.15))

    # --- fuselage panels -------------------------------------------------------------------
    pl.section("fuselage panels: side panels between the posts, roof panels on the stringers")
    for b in bays:
        xc = STATIONS[b] + 0.25
        for y in sides:
            s = side(y)
            pl.add(f"fus_side_{b}{s}", "fuselage_panel", (xc, y, POST_H / 2), quaternion=SIDE_PANEL_Q,
                   depends_on=[post[b, y], post[b + 1, y]], reach_first=[seat[b, s]])
    for b in bays:
        xc = STATIONS[b] + 0.25
        for y, s in ((-0.225, "l"), (0.225, "r")):
            pl.add(f"fus_roof_{b}{s}", "fuselage_panel", (xc, y, ROOF_Z), yaw=QUARTER_TURN,
                   depends_on=[stringer[b, "c"], stringer[b, s]], reach_first=[seat[b, s]])

    # --- wings -----------------------------------------------------------------------------
    strut_h = SIZE["wing_strut"][2]
    for sign, s in ((1.0, "r"), (-1.0, "l")):
        name = "right" if sign > 0 else "left"
        pl.section(f"{name} wing: struts, spars, ribs, skin")
        ys = [sign * y for y in WING_SPAN_Y]
        strut = {}
        for j, y in enumerate(ys):
            for k, x in enumerate(WING_SPAR_X):
                strut[j, k] = pl.add(f"wing{s}_strut_{j}{'fa'[k]}", "wing_strut", (x, y, strut_h / 2))
        spar = {}
        for j in range(len(ys) - 1):
            for k, x in enumerate(WING_SPAR_X):
                spar[j, k] = pl.add(f"wing{s}_spar_{j}{'fa'[k]}", "wing_spar",
                                    (x, 0.5 * (ys[j] + ys[j + 1]), strut_h + 0.025),
                                    depends_on=[strut[j, k], strut[j + 1, k]])
        rib_x = 0.5 * (WING_SPAR_X[0] + WING_SPAR_X[1])
        wrib = {}
        for j, y in enumerate(ys):
            below = [spar[jj, k] for jj in (j - 1, j) if 0 <= jj < len(ys) - 1 for k in range(2)]
            wrib[j] = pl.add(f"wing{s}_rib_{j}", "wing_rib", (rib_x, y, strut_h + 0.075), depends_on=below)
        for j in range(len(ys) - 1):
            pl.add(f"wing{s}_skin_{j}", "wing_skin", (rib_x, 0.5 * (ys[j] + ys[j + 1]), strut_h + 0.11),
                   depends_on=[wrib[j], wrib[j + 1]])

    # --- tail ------------------------------------------------------------------------------
    pl.section("tail: stabiliser struts, spars, ribs, skin, then the fin on top")
    th = SIZE["tail_strut"][2]
    tstrut = {}
    for j, y in enumerate(TAIL_SPAN_Y):
        for k, x in enumerate(TAIL_SPAR_X):
            tstrut[j, k] = pl.add(f"tail_strut_{j}{'fa'[k]}", "tail_strut", (x, y, th / 2))
    tspar = {}
    for j in range(len(TAIL_SPAN_Y) - 1):
        for k, x in enumerate(TAIL_SPAR_X):
            tspar[j, k] = pl.add(f"tail_spar_{j}{'fa'[k]}", "tail_spar",
                                 (x, 0.5 * (TAIL_SPAN_Y[j] + TAIL_SPAN_Y[j + 1]), th + 0.025),
                                 depends_on=[tstrut[j, k], tstrut[j + 1, k]])
    trib_x = 0.5 * (TAIL_SPAR_X[0] + TAIL_SPAR_X[1])
    trib = {}
    for j, y in enumerate(TAIL_SPAN_Y):
        below = [tspar[jj, k] for jj in (j - 1, j) if 0 <= jj < len(TAIL_SPAN_Y) - 1 for k in range(2)]
        trib[j] = pl.add(f"tail_rib_{j}", "tail_rib", (trib_x, y, th + 0.075), depends_on=below)
    tskin = {}
    for j in range(len(TAIL_SPAN_Y) - 1):
        tskin[j] = pl.add(f"tail_skin_{j}", "tail_skin",
                          (trib_x, 0.5 * (TAIL_SPAN_Y[j] + TAIL_SPAN_Y[j + 1]), th + 0.11),
                          depends_on=[trib[j], trib[j + 1]])
    fin_h = SIZE["tail_fin"][2]
    centre = TAIL_SPAN_Y.index(0.0)
    below = [tskin[centre - 1], tskin[centre]]  # the fin straddles the seam at y = 0
    z = th + 0.12
    for k in range(3):
        below = [pl.add(f"tail_fin_{k}", "tail_fin", (trib_x, 0.0, z + fin_h / 2), depends_on=below)]
        z += fin_h
    return pl


def render(pl: Plane) -> str:
    counts: dict[str, int] = {}
    for p in pl.parts:
        counts[p["type"]] = counts.get(p["type"], 0) + 1
    out = [
        "# GENERATED by blueprints/make_airplane.py: do not edit, change the script and rerun it.",
        "# The airplane of the paper's Fig. 1 / Fig. 2 (fuselage wireframe, then fuselage panels,",
        "# two wings, a tail). Format: blueprints/README.md. Units: m, s, rad.",
        "name: airplane",
        "description: " + json.dumps(f"Airplane for the Fig. 2 supply experiment, {len(pl.parts)} parts;"
                                     " fuselage panels (type fuselage_panel) are the type that runs out."),
        "",
        "part_types:",
    ]
    for t, size in SIZE.items():
        out += [
            f"  {t}:",
            f"    description: {json.dumps(DESCRIPTION[t])}",
            f"    model: {t}.xml",
            f"    size: [{', '.join(_num(s) for s in size)}]",
            f"    tau: {_num(TAU[t])}",
            f"    supply: {counts[t]}",
            f"    grip_width: {_num(min(size[:2]))}",
        ]
    out += ["", "parts:"]
    for i, p in enumerate(pl.parts):
        if i in pl.comments:
            out.append(f"  # --- {pl.comments[i]}")
        fields = [f"id: {p['id']}", f"type: {p['type']}",
                  f"position: [{', '.join(_num(c) for c in p['pos'])}]"]
        if p["yaw"] is not None:
            fields.append(f"yaw: {float(p['yaw'])!r}")
        if p["quaternion"] is not None:
            fields.append(f"quaternion: [{', '.join(repr(float(c)) for c in p['quaternion'])}]")
        if p["depends_on"]:
            fields.append(f"depends_on: [{', '.join(p['depends_on'])}]")
        if p["reach_first"]:
            fields.append(f"reach_first: [{', '.join(p['reach_first'])}]")
        out.append("  - {" + ", ".join(fields) + "}")
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=OUT, help=f"output file (default {OUT})")
    ap.add_argument("--check", action="store_true", help="only check that the file is up to date")
    args = ap.parse_args(argv)
    text = render(build())
    if args.check:
        current = args.out.read_text() if args.out.exists() else ""
        if current != text:
            sys.stderr.write(f"{args.out} is stale: rerun blueprints/make_airplane.py\n")
            return 1
        return 0
    args.out.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
