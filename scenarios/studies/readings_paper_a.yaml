# The paper's scenario A under each reading of its two most consequential ambiguities:
# the tangent side (Fig. 4 / (41)-(42)) and whether objects behind a UAV still act on it.
name: readings_paper_a
description: "paper_a at every level under each tangent-side and objects-behind reading"
base: ../paper_a.yaml
levels: [double-integrator, point-mass, jsbsim]
grid:
  readings.tangent_side: [literal, mirrored]
  readings.objects_behind: [act, ignore]
