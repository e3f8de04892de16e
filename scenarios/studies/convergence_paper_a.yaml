# Numerical convergence on paper_a: the JSBSim step (120 vs 240 Hz) and the guidance rate
# (10, 20, 40 Hz) must not drive the results.
name: convergence_paper_a
description: "paper_a: JSBSim rate x guidance rate at the point-mass and 6-DOF levels"
base: ../paper_a.yaml
levels: [point-mass, jsbsim]
overrides:
  timing: {integration_step_s: 0.025}  # valid at every guidance rate below
grid:
  timing.jsbsim_rate_hz: [120.0, 240.0]
  timing.guidance_rate_hz: [10.0, 20.0, 40.0]
