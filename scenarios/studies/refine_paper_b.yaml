# The fidelity ladder's workflow: a 10,000-run Monte Carlo of paper_b flown cheaply at the
# point mass with the limit-aware law (every UAV's initial position dispersed by 20 m per
# axis and its speed by 2 m/s, 5,000 samples x 2 gust seeds, the paper's 140 s), then its 20
# worst runs by obstacle clearance (the lowest clearance to either obstacle) flown again in
# JSBSim and set beside their point-mass twins (refine.json, the report's last section).
# The runs fly as ensembles (limit_aware's ensemble form). Its full table is ~24 MB, so it is
# flown and reported in runs/ and reports/refine_paper_b keeps the report and the tables of
# its worst runs (scripts/keep_refine_report.py):
#   uavform batch scenarios/studies/refine_paper_b.yaml --out runs/refine_paper_b --force \
#     && uavform report runs/refine_paper_b \
#     && python scripts/keep_refine_report.py runs/refine_paper_b reports/refine_paper_b
# refine_paper_b_quick.yaml is the same study with 500 runs, for a quick try (not kept).
name: refine_paper_b
description: "paper_b, limit_aware: 10,000-run dispersion at the point mass, the 20 worst by clearance re-flown in JSBSim"
base: ../paper_b.yaml
levels: [point-mass]
overrides: {law: {name: limit_aware}}
seeds: {count: 2, start: 1}
samples:
  count: 5000
  seed: 2013
  position_sigma_m: 20.0  # per axis, per UAV
  speed_sigma_mps: 2.0
keep_history: false
refine: {metric: "obstacle_distances_m[*].clearance_m", worst: 20, level: jsbsim}
