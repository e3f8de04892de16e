# The fidelity gap versus airframe agility on scenario B (two obstacles on the paths of UAVs
# 3 and 1): the uav20's roll inertia multiplied by mass.ixx_factor (a field of
# aircraft/uav20/airframe.yaml; each value generates its own XML and its autopilot is designed
# on that model, so the roll time constant Ixx / (-L_p) grows with the factor while the
# declared 150 deg/s roll-rate limit and the steady full-aileron rate stay). The point mass
# does not see Ixx: its rows repeat along the axis and are the baseline the 6-DOF rows pair
# with. 2 levels x 3 seeds x 4 factors = 24 runs at the paper's 140 s.
name: airframe_gap_b
description: "paper_b on the uav20: roll inertia x 1, 3, 10, 30, point mass against 6-DOF, three seeds"
base: ../paper_b.yaml
levels: [point-mass, jsbsim]
seeds: [1, 2, 3]
grid:
  airframe.params.mass.ixx_factor: [1.0, 3.0, 10.0, 30.0]
keep_history: false
