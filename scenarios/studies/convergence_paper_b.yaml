# Numerical convergence on paper_b under the objects-behind "ignore" reading, where the
# point mass survives obstacle 1 at 20 Hz but flies the formation down to a few metres above
# the ground: does the guidance rate (10, 20, 40 Hz) decide the outcome? Both tangent sides.
name: convergence_paper_b
description: "paper_b_ignore_behind: guidance rate x tangent side at the point-mass level"
base: ../paper_b_ignore_behind.yaml
levels: [point-mass]
overrides:
  timing: {integration_step_s: 0.025}  # valid at every guidance rate below
grid:
  timing.guidance_rate_hz: [10.0, 20.0, 40.0]
  readings.tangent_side: [literal, mirrored]
