# Table III's claim over the return time of the reds (issue #12): the stairs, 1 + 1, as
# table3.yaml. Control: full supply. Outage groups: the red cubes run out when the first red cube
# is placed (the paper: "after the assembly robot places the first red part, the supply of red
# parts runs out") and come back S s later. The paper gives no S; its outage trials lost under
# 10 s on average, so its reds were back before its robot needed one. table3.yaml uses 180 s
# (reason there); this sweep shows how the claim depends on S. 10 trials per group (the paper
# had 3). Report (`youbotsim reproduce outage_return --out DIR`): per group the runtime
# difference to the control [s] with its 95 % CI and Welch's test, the utilizations, what was
# placed while the reds were out and the placement orders. Not part of `reproduce all`
# (50 trials).
name: outage_return
title: "Table III's claim by return time: the stairs, 1 + 1, reds out after the first red, back S s later"
paper: table3_stairs
blueprint: ../blueprints/stairs.yaml
team: {assembly: 1, delivery: 1}
calibration: calibration.yaml
seed: 300
report: outage_sweep
groups:
  - {name: control, trials: 10}
  - {name: return60, trials: 10, supply: ["red_cube:out_after_first_placed,return+60"]}
  - {name: return120, trials: 10, supply: ["red_cube:out_after_first_placed,return+120"]}
  - {name: return180, trials: 10, supply: ["red_cube:out_after_first_placed,return+180"]}
  - {name: return240, trials: 10, supply: ["red_cube:out_after_first_placed,return+240"]}
