# Table III (Section IX): the stairs, 1 + 1. Control: full supply. Outage: the red cubes run out
# right after the first red cube is placed and come back 180 s later.
name: table3
title: "Table III: the stairs, 1 assembly + 1 delivery robot, red supply outage"
paper: table3_stairs
blueprint: ../blueprints/stairs.yaml
team: {assembly: 1, delivery: 1}
calibration: calibration.yaml
seed: 300
groups:
  - {name: control, trials: 3}
  - {name: outage, trials: 3, supply: ["red_cube:out_after_first_placed,return+180"]}
