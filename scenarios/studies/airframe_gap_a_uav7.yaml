# Scenario A (one obstacle off every path: formation keeping and tracking only) scaled to the
# uav7 (scenarios/paper_a_uav7.yaml: speeds x 0.6, lengths x 0.36), point mass against
# 6-DOF with the roll inertia x 1 and x 10 (airframe.params.mass.ixx_factor): the baseline
# of the agility study on scenario B (airframe_gap_b_uav7). 2 levels x 3 seeds x 2 = 12 runs.
name: airframe_gap_a_uav7
description: "paper_a_uav7: roll inertia x 1, 10, point mass against 6-DOF, three seeds"
base: ../paper_a_uav7.yaml
levels: [point-mass, jsbsim]
seeds: [1, 2, 3]
grid:
  airframe.params.mass.ixx_factor: [1.0, 10.0]
keep_history: false
