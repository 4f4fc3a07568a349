# A copy of ../../blueprints/tower.yaml with supply 12 instead of 14 (side run, issue #12 point 4).
# Six-layer log-cabin tower of 12 foam beams (paper Section VIII, Table II, Fig. 3).
# Format: blueprints/README.md. Geometry: log-cabin layout of the agreed foam beam
# (layer k at z = 0.020 + 0.040 k; even layers along x at y = ±0.125, odd layers along y
# at x = ±0.125). Every beam rests on the two beams of the layer below (G_p). No G_r edges:
# see blueprints/README.md, 'Reachability in the log cabins'.
name: tower_no_spares
description: Six-layer log-cabin tower of 12 foam beams (paper Section VIII, Table II, Fig. 3).

part_types:
  beam:
    model: beam.xml              # models/parts/beam.xml
    size: [0.32, 0.07, 0.04]     # [m] bounding box: x along the beam
    tau: 30.0                    # [s] assembly duration
    supply: 12                   # side run (issue #12 point 4): no spare beams, so no delivery robot fetches a 13th beam after its last handoff (tower.yaml holds 14)
    grip_width: 0.024            # [m] raised gripping area, fingers close across y

parts:
  - id: l0_south
    type: beam
    position: [0.0, -0.125, 0.02]
    yaw: 0.0
    depends_on: []
  - id: l0_north
    type: beam
    position: [0.0, 0.125, 0.02]
    yaw: 0.0
    depends_on: []
  - id: l1_west
    type: beam
    position: [-0.125, 0.0, 0.06]
    yaw: 1.5707963267948966
    depends_on: [l0_south, l0_north]
  - id: l1_east
    type: beam
    position: [0.125, 0.0, 0.06]
    yaw: 1.5707963267948966
    depends_on: [l0_south, l0_north]
  - id: l2_south
    type: beam
    position: [0.0, -0.125, 0.1]
    yaw: 0.0
    depends_on: [l1_west, l1_east]
  - id: l2_north
    type: beam
    position: [0.0, 0.125, 0.1]
    yaw: 0.0
    depends_on: [l1_west, l1_east]
  - id: l3_west
    type: beam
    position: [-0.125, 0.0, 0.14]
    yaw: 1.5707963267948966
    depends_on: [l2_south, l2_north]
  - id: l3_east
    type: beam
    position: [0.125, 0.0, 0.14]
    yaw: 1.5707963267948966
    depends_on: [l2_south, l2_north]
  - id: l4_south
    type: beam
    position: [0.0, -0.125, 0.18]
    yaw: 0.0
    depends_on: [l3_west, l3_east]
  - id: l4_north
    type: beam
    position: [0.0, 0.125, 0.18]
    yaw: 0.0
    depends_on: [l3_west, l3_east]
  - id: l5_west
    type: beam
    position: [-0.125, 0.0, 0.22]
    yaw: 1.5707963267948966
    depends_on: [l4_south, l4_north]
  - id: l5_east
    type: beam
    position: [0.125, 0.0, 0.22]
    yaw: 1.5707963267948966
    depends_on: [l4_south, l4_north]
