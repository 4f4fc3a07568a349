# Free parameters fitted on Table I (the square, 1 + 1) only, then used unchanged for
# Tables II and III. How they were fitted and how far the predictions land: README.md.
#
# arm_speed_scale: fraction of the youBot arm's joint limits (90 deg/s, youbot.md) used for
# free motions. Fitted with experiments/calibrate.py on Table I's mean runtime (371 s):
# 1.0 -> 308 s, 0.7 -> 346 s, 0.5 -> 359 s (3 trials each). 0.5 = 45 deg/s per joint,
# inside what youBot controllers use in practice (0.5-2.5 rad/s, youbot.md source L).
fitted_on: table1
set:
  arm_speed_scale: 0.5
