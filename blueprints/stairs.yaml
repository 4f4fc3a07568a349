# Three stairs of 1, 2 and 3 styrofoam cubes (paper Section IX, Table III). The top cube of
# each stair is red (the "finished" top), the cubes under it blue (the "foundation").
# Format: blueprints/README.md. Geometry (agreed): columns at x = -0.045, 0, +0.045 (y = 0),
# cube k of a column at z = 0.020 + 0.040 k, so neighbouring columns are 5 mm apart.
#
# G_r: a cube is grasped top-down with the fingers closing across y, so the 0.050 m wide
# gripper palm (along x) spans the cube's column exactly up to the faces of the neighbouring
# columns: zero nominal clearance. Placing a cube whose top is below the top of a neighbouring
# column would drive the palm against that column, so cube k of a column must be placed
# before cube k+1 of each neighbouring column (the higher cubes follow through G_p). The
# derivation is in blueprints/README.md, 'Reachability in the stairs'. No G_r edge runs from
# a red cube to a blue one, so with the reds out of stock every blue cube stays placeable.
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
  # stair 1 (x = -0.045): one red cube
  - id: s1_top
    type: red_cube
    position: [-0.045, 0.0, 0.02]
  # stair 2 (x = 0): blue, red
  - id: s2_base
    type: blue_cube
    position: [0.0, 0.0, 0.02]
  - id: s2_top
    type: red_cube
    position: [0.0, 0.0, 0.06]
    depends_on: [s2_base]
    reach_first: [s1_top, s3_base0]   # level-1 cube: the level-0 cubes beside it go first
  # stair 3 (x = +0.045): blue, blue, red
  - id: s3_base0
    type: blue_cube
    position: [0.045, 0.0, 0.02]
  - id: s3_base1
    type: blue_cube
    position: [0.045, 0.0, 0.06]
    depends_on: [s3_base0]
    reach_first: [s2_base]            # level-1 cube: the level-0 cube beside it goes first
  - id: s3_top
    type: red_cube
    position: [0.045, 0.0, 0.10]
    depends_on: [s3_base1]
    reach_first: [s2_top]             # level-2 cube: the level-1 cube beside it goes first
