# Two-layer log-cabin square of 4 foam beams (paper Section VII, Table I).
# Format: blueprints/README.md. Geometry: log-cabin layout of the agreed foam beam
# (layer k at z = 0.020 + 0.040 k; even layers along x at y = ±0.125, odd layers along y
# at x = ±0.125). Every beam rests on the two beams of the layer below (G_p). No G_r edges:
# see blueprints/README.md, 'Reachability in the log cabins'.
name: square
description: Two-layer log-cabin square of 4 foam beams (paper Section VII, Table I).

part_types:
  beam:
    model: beam.xml              # models/parts/beam.xml
    size: [0.32, 0.07, 0.04]     # [m] bounding box: x along the beam
    tau: 30.0                    # [s] assembly duration
    supply: 4                    # parts in the cache at the start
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
