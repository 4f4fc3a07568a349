# Free parameters fitted on Table I (the square, 1 + 1) only, one calibration per delivery
# protocol (agent.delivery), then used unchanged for Tables II and III. `youbotsim reproduce`
# runs `default` unless given --protocol P; the sweeps run the protocol of their
# --set agent.delivery=P (else `default`). How they were fitted and how far the predictions
# land: experiments/README.md ("Calibration, honestly" and "The delivery protocol").
fitted_on: table1
# The paper's protocol (Section VI-E: fetch a part, then listen for the demanding masses and
# bring it to the neediest robot) is fetch_first. It is the default: its own fit meets Table I's
# three targets, so Table I does not rule it out (experiments/README.md, "The delivery protocol").
default: fetch_first
protocols:
  fetch_first:
    # The same free parameters as on_demand's, refitted on Table I alone (calibrate.py, seeds
    # 100-102, 3 trials per value, code e7eeffc). Started from on_demand's values:
    #   on_demand's values unchanged:        359.8 s (-3.0 %), assembly 88.8 %, delivery 72.8 %
    #   delivery descents 0.8 / 1.0:         358.4 / 359.1 s, 89.0 / 88.9 %, 73.6 / 72.9 %
    #   assembly arm 0.12 / 0.11 / 0.10:     385.7 / 396.9 / 409.4 s, 89.5 / 89.9 / 90.1 %,
    #                                        70.9 / 69.9 / 69.1 %
    # The delivery robot fetches the next beam while the assembly robot still places, so the
    # assembly robot waits less (runtime -22 s) and both utilizations rise. Only a slower
    # assembly robot brings the delivery robot's share down (it is at the youBot's limits
    # already), at about -0.8 pp per +3 % of runtime; 0.11 minimizes the sum of the squared
    # misses in units of the targets (15 %, 6 pp, 6 pp) and meets all three:
    #   -> runtime 396.9 s (+7.0 %), assembly 89.9 % (+3.8 pp), delivery 69.9 % (+5.2 pp).
    set:
      arm_speed_scale: 0.5
      assembly.arm_speed_scale: 0.11
      assembly.approach_speed_scale: 0.1
      delivery.arm_speed_scale: 1.0
      delivery.approach_speed_scale: 0.6
      delivery.base_speed: 0.8
  on_demand:
    # Table I fixes three numbers: the mean runtime (371 s) and the two utilizations (assembly
    # 86.1 %, delivery 64.7 %). One speed for both roles cannot split the utilizations (our
    # delivery robot was the bottleneck), so the speeds are per role (`assembly.X`,
    # `delivery.X`, see `youbotsim run --help`). Fitted with experiments/calibrate.py, 3 trials
    # per value (seeds 100-102), at code 4a3aaf1 plus the handoff fix of that session:
    #   delivery at the youBot's limits: arm 90 deg/s (arm_speed_scale 1.0), base 0.8 m/s (the
    #   controller limit in youbot.md; the ROS planner's 0.5 m/s is the default), final
    #   descents at 0.6 of the arm limits;
    #   assembly slow and careful: free arm motions at 0.15 of the limits (13.5 deg/s), final
    #   descents at 0.1.
    #   -> runtime 365.8 s (-1.4 %), assembly 82.3 %, delivery 65.2 % (3/3 completed).
    # Checked again at e7eeffc (same seeds): 381.4 s (+2.8 %), 83.2 %, 67.0 %: still inside
    # the targets, so not refitted.
    set:
      arm_speed_scale: 0.5
      assembly.arm_speed_scale: 0.15
      assembly.approach_speed_scale: 0.1
      delivery.arm_speed_scale: 1.0
      delivery.approach_speed_scale: 0.6
      delivery.base_speed: 0.8
