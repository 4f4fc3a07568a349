# Fig. 6: the activity of each robot over time in trial 4 of Table I (index 3).
name: fig6
kind: activity_chart
title: "Fig. 6: robot activity over time, Table I trial 4"
paper: table1_square
of: [table1]
trial: 3
