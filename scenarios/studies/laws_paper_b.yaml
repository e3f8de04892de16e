# The three laws at the three levels on scenario B, the paper's two obstacles.
#   uavform batch scenarios/studies/laws_paper_b.yaml --out runs/laws_paper_b && uavform report runs/laws_paper_b
name: laws_paper_b
description: "wang_xin_2013, limit_aware and consensus_apf on paper_b at every level"
base: ../paper_b.yaml
levels: [double-integrator, point-mass, jsbsim]
grid:
  law.name: [wang_xin_2013, limit_aware, consensus_apf]
keep_history: false
