# Free parameters fitted on Table I (the square, 1 + 1) only, then used unchanged for
# Tables II and III. How they were fitted and how far the predictions land: README.md.
#
# Table I fixes three numbers: the mean runtime (371 s) and the two utilizations (assembly
# 86.1 %, delivery 64.7 %). One speed for both roles cannot split the utilizations (our
# delivery robot was the bottleneck), so the speeds are per role (`assembly.X`, `delivery.X`,
# see `youbotsim run --help`). Fitted with experiments/calibrate.py, 3 trials per value
# (seeds 100-102), at code 4a3aaf1 plus the handoff fix of that session:
#   delivery at the youBot's limits: arm 90 deg/s (arm_speed_scale 1.0), base 0.8 m/s (the
#   controller limit in youbot.md; the ROS planner's 0.5 m/s is the default), final descents
#   at 0.6 of the arm limits;
#   assembly slow and careful: free arm motions at 0.15 of the limits (13.5 deg/s), final
#   descents at 0.1.
#   -> runtime 365.8 s (-1.4 %), assembly 82.3 %, delivery 65.2 % (3/3 completed).
# The sweep that led there is in experiments/README.md ("Calibration, honestly").
fitted_on: table1
set:
  arm_speed_scale: 0.5
  assembly.arm_speed_scale: 0.15
  assembly.approach_speed_scale: 0.1
  delivery.arm_speed_scale: 1.0
  delivery.approach_speed_scale: 0.6
  delivery.base_speed: 0.8
