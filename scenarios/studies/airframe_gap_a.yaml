# Scenario A (one obstacle off every path: formation keeping and tracking only), point mass against
# 6-DOF with the roll inertia x 1 and x 10 (airframe.params.mass.ixx_factor): the baseline
# of the agility study on scenario B (airframe_gap_b). 2 levels x 3 seeds x 2 = 12 runs.
name: airframe_gap_a
description: "paper_a: roll inertia x 1, 10, point mass against 6-DOF, three seeds"
base: ../paper_a.yaml
levels: [point-mass, jsbsim]
seeds: [1, 2, 3]
grid:
  airframe.params.mass.ixx_factor: [1.0, 10.0]
keep_history: false
