# paper_b's collision with obstacle 1 at the point-mass and 6-DOF levels, against the guidance
# rate: under on_collision: stop the penetration quoted is wherever the stopping tick ended,
# under continue the run flies through and the deepest penetration is measured.
# results.csv: first_collision_entry_s, max_collision_penetration_m per run.
name: collision_rate_paper_b
description: "paper_b: guidance rate x on_collision (stop, continue), point mass and 6-DOF"
base: ../paper_b.yaml
levels: [point-mass, jsbsim]
overrides:
  timing: {integration_step_s: 0.025}  # valid at every guidance rate below
grid:
  timing.guidance_rate_hz: [10.0, 20.0, 40.0]
  faults.on_collision: [stop, continue]
