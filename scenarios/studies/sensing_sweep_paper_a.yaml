# Navigation (GNSS) error x autopilot attitude bias on paper_a, at the point-mass and 6-DOF
# levels, three seeds each. Every other sensing error stays at its default (sensing.py):
# vertical 3 m, velocity 0.1 m/s, GNSS at 5 Hz, objects 0.5 m + 1 % of range; and, at the
# 6-DOF level only, attitude 0.1 deg, rates 0.1 deg/s, alpha/beta 0.5 deg, airspeed 0.5 m/s,
# load factor 0.01 g white noise per JSBSim sample. The point mass has no inner loops, so the
# attitude axis cannot change it: along that axis the gap is the airframe's alone.
name: sensing_sweep_paper_a
description: "paper_a: GNSS position error x AHRS attitude bias, point mass and 6-DOF"
base: ../paper_a.yaml
levels: [point-mass, jsbsim]
seeds: {count: 3, start: 1}
overrides:
  sensing: {enabled: true}
grid:
  sensing.position_sigma_m: [0.5, 1.5, 5.0]
  sensing.attitude_bias_sigma_deg: [0.0, 1.0, 3.0]
