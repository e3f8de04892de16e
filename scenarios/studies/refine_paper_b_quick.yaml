# The fidelity ladder's workflow (a 500-run version of refine_paper_b.yaml): a Monte Carlo of paper_b flown cheaply at the
# point mass with the limit-aware law (every UAV's initial position dispersed by 20 m per
# axis and its speed by 2 m/s, 250 samples x 2 gust seeds, the paper's 140 s), then its 20
# worst runs by obstacle clearance (the lowest clearance to either obstacle) flown again in
# JSBSim and set beside their point-mass twins (refine.json, the report's last section).
#   uavform batch scenarios/studies/refine_paper_b_quick.yaml --out runs/refine_paper_b_quick --force \
#     && uavform report runs/refine_paper_b_quick
# This is refine_paper_b.yaml with 500 runs (250 samples x 2 seeds), for a quick try; the kept
# report is the 10,000-run study's (reports/refine_paper_b).
name: refine_paper_b_quick
description: "paper_b, limit_aware: 500-run dispersion at the point mass, the 20 worst by clearance re-flown in JSBSim"
base: ../paper_b.yaml
levels: [point-mass]
overrides: {law: {name: limit_aware}}
seeds: {count: 2, start: 1}
samples:
  count: 250
  seed: 2013
  position_sigma_m: 20.0  # per axis, per UAV
  speed_sigma_mps: 2.0
keep_history: false
refine: {metric: "obstacle_distances_m[*].clearance_m", worst: 20, level: jsbsim}
