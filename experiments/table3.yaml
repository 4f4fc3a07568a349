# Table III (Section IX): the stairs, 1 + 1. Control: full supply. Outage: the red cubes run out
# right after the first red cube is placed (the paper's words) and come back 180 s later.
# The return time is part of the set-up, not fitted, and the paper does not give it. Its outage
# trials were no slower (8:54 against 8:45), so its reds were back before its robot needed one.
# In its order the robot still had three blue cubes to place (about 3 x 87.5 s, its runtime per
# cube). So any return up to about 260 s fits the paper. 180 s is inside that window, about two
# of its cube cycles. experiments/outage_return.yaml sweeps 60 ... 240 s to show how the claim
# depends on it.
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
