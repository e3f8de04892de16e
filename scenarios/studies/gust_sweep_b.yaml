# Scenario B (two obstacles on the paths of UAVs 3 and 1) under growing wind: the paper's
# gust (67) mean wind V_m, and JSBSim's Dryden turbulence, which only the 6-DOF level flies.
# The double integrator feels neither, so it is the no-wind baseline the other levels are
# paired against; point-mass and double-integrator rows along the turbulence axis repeat
# each other by construction. 3 levels x 3 seeds x 3 x 3 grid points = 81 runs at the
# paper's full 140 s.
name: gust_sweep_b
description: "paper_b: gust mean wind x Dryden turbulence, three fidelity levels, three seeds"
base: ../paper_b.yaml
levels: [double-integrator, point-mass, jsbsim]
seeds: [1, 2, 3]
grid:
  gust.mean_wind_mps: [0.0, 4.0, 8.0]   # V_m of (67); turbulence sigma stays the paper's 0.36 m/s
  # Dryden W20 [m/s]: MIL-F-8785C "light" and "moderate" (15 and 30 knots, to the last digit)
  turbulence.wind_at_20ft_mps: [0.0, 7.716666666666667, 15.433333333333334]
keep_history: true  # ~2 MB per run; lets the report plot its worst runs
