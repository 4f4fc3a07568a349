# Defaults of `youbotsim sweep NAME` (flags override them). Seeds: trial i of point k gets
# seed + 1000 k + i. The calibration (fitted on Table I) applies to every sweep.
calibration: calibration.yaml
handoff-tolerance:        # one handoff scenario per trial (skills/scenario.py)
  parameter: handoff_position_tolerance   # [m]
  values: [0.001, 0.002, 0.004, 0.008, 0.016]
  trials: 10
  seed: 5000
team:                     # full trials per assembly:delivery ratio
  blueprint: ../blueprints/tower.yaml
  assembly: [1, 2, 3, 4]
  delivery: [1, 2, 3, 4]
  trials: 1
  seed: 6000
failures:                 # one robot stops dead at a random time; baseline without failure
  blueprint: ../blueprints/tower.yaml
  assembly: 2
  delivery: 2
  trials: 6
  baseline: 2
  window: [30, 400]       # kill times drawn uniformly in this interval [s]
  roles: [delivery, assembly]
  seed: 7000
