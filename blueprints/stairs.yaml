# Three stairs of 1, 2 and 3 styrofoam cubes (paper Section IX, Table III). The top cube of
# each stair is red (the "finished" top), the cubes under it blue (the "foundation").
# Format: blueprints/README.md.
#
# Geometry, from how the robot places a cube (blueprints/README.md, 'Reachability in the
# stairs'): top-down, the fingers closing across y, the base standing south or north of the
# row. The palm reaches 0.025 m from the cube's centre along x (0.005 m beyond its faces) and
# needs 0.010 m more for placement error and localization noise, so a neighbouring column
# must stand more than 0.035 + 0.020 m away: the columns are 0.060 m apart (20 mm gaps, 15 mm
# clear of the palm). Then no placed cube is in the way of another one's placement: G_r is
# empty (the palm rule and the site's stations, as `youbotsim generate` derives them, give no
# edge), and the order is eq. (2) on G_p alone. Columns at x = -0.06, 0, +0.06 (y = 0), cube
# k of a column at z = 0.020 + 0.040 k.
name: stairs
description: Three stairs of 1, 2 and 3 cubes, red tops on blue foundations (paper Section IX).

part_types:
  blue_cube:
    model: cube_blue.xml         # models/parts/cube_blue.xml
    size: [0.04, 0.04, 0.04]     # [m]
    tau: 20.0                    # [s] assembly duration
    supply: 3                    # parts in the cache at the start
    grip_width: 0.04             # [m]
  red_cube:
    model: cube_red.xml          # models/parts/cube_red.xml
    size: [0.04, 0.04, 0.04]
    tau: 20.0
    supply: 3
    grip_width: 0.04

parts:
  # stair 1 (x = -0.06): one red cube
  - id: s1_top
    type: red_cube
    position: [-0.06, 0.0, 0.02]
  # stair 2 (x = 0): blue, red
  - id: s2_base
    type: blue_cube
    position: [0.0, 0.0, 0.02]
  - id: s2_top
    type: red_cube
    position: [0.0, 0.0, 0.06]
    depends_on: [s2_base]
  # stair 3 (x = +0.06): blue, blue, red
  - id: s3_base0
    type: blue_cube
    position: [0.06, 0.0, 0.02]
  - id: s3_base1
    type: blue_cube
    position: [0.06, 0.0, 0.06]
    depends_on: [s3_base0]
  - id: s3_top
    type: red_cube
    position: [0.06, 0.0, 0.10]
    depends_on: [s3_base1]
