# Table I (Section VII): the two-layer log-cabin square, 4 beams, 1 assembly + 1 delivery robot.
name: table1
title: "Table I: the square, 1 assembly + 1 delivery robot"
paper: table1_square
blueprint: ../blueprints/square.yaml
team: {assembly: 1, delivery: 1}
calibration: calibration.yaml
seed: 100
groups:
  - {name: trial, trials: 10}
