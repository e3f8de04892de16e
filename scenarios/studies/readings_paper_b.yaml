# The paper's scenario B under each reading of its two most consequential ambiguities:
# the tangent side (Fig. 4 / (41)-(42)) and whether objects behind a UAV still act on it.
name: readings_paper_b
description: "paper_b at every level under each tangent-side and objects-behind reading"
base: ../paper_b.yaml
levels: [double-integrator, point-mass, jsbsim]
grid:
  readings.tangent_side: [literal, mirrored]
  readings.objects_behind: [act, ignore]
