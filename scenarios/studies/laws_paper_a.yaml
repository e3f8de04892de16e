# The three laws at the three levels on scenario A (one obstacle off every path).
#   uavform batch scenarios/studies/laws_paper_a.yaml --out runs/laws_paper_a && uavform report runs/laws_paper_a
name: laws_paper_a
description: "wang_xin_2013, limit_aware and consensus_apf on paper_a at every level"
base: ../paper_a.yaml
levels: [double-integrator, point-mass, jsbsim]
grid:
  law.name: [wang_xin_2013, limit_aware, consensus_apf]
keep_history: false
