# Table II (Section VIII): the six-layer log-cabin tower, 12 beams, 2 assembly + 2 delivery robots.
name: table2
title: "Table II: the tower, 2 assembly + 2 delivery robots"
paper: table2_tower
blueprint: ../blueprints/tower.yaml
team: {assembly: 2, delivery: 2}
calibration: calibration.yaml
seed: 200
groups:
  - {name: trial, trials: 8}
