# The three laws at the three levels on the 6-UAV vee through one obstacle.
#   uavform batch scenarios/studies/laws_vee6.yaml --out runs/laws_vee6 && uavform report runs/laws_vee6
name: laws_vee6
description: "wang_xin_2013, limit_aware and consensus_apf on vee6_obstacle at every level"
base: ../vee6_obstacle.yaml
levels: [double-integrator, point-mass, jsbsim]
grid:
  law.name: [wang_xin_2013, limit_aware, consensus_apf]
keep_history: false
