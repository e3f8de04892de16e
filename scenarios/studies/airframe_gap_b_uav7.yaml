# Scenario B scaled to the uav7 (scenarios/paper_b_uav7.yaml: speeds x 0.6, lengths x 0.36)
# with the same roll-inertia axis as airframe_gap_b on the uav20: is the gap on scenario B a
# matter of the airframe's agility or of the law and its control limits? 2 levels x 3 seeds
# x 3 factors = 18 runs at the scaled 84 s.
name: airframe_gap_b_uav7
description: "paper_b scaled to the uav7: roll inertia x 1, 3, 10, point mass against 6-DOF, three seeds"
base: ../paper_b_uav7.yaml
levels: [point-mass, jsbsim]
seeds: [1, 2, 3]
grid:
  airframe.params.mass.ixx_factor: [1.0, 3.0, 10.0]
keep_history: false
