# The three laws at the three levels on the 16-UAV grid with three obstacles.
#   uavform batch scenarios/studies/laws_grid16.yaml --out runs/laws_grid16 && uavform report runs/laws_grid16
name: laws_grid16
description: "wang_xin_2013, limit_aware and consensus_apf on grid16_obstacles at every level"
base: ../grid16_obstacles.yaml
levels: [double-integrator, point-mass, jsbsim]
grid:
  law.name: [wang_xin_2013, limit_aware, consensus_apf]
keep_history: false
