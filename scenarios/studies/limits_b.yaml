# Which bound of the point mass makes the paper's law fail on scenario B? The double
# integrator (no bounds) passes obstacle 1 with 22.4 m of clearance while the point mass
# collides (reports/paper_b). Two bounds differ: the load factor (n <= 2 g sets the turn
# radius V^2 / (g n)) and the deceleration (T >= 0: the point mass slows only by its drag,
# while the double integrator's UAV 3 slows to 1.3 m/s); airframe.cd0 is the point mass's
# zero-lift drag, so raising it is an airbrake. Point mass only: it honours the scenario's
# limits. 4 x 3 x 3 seeds = 36 runs. A scenario may not ask more of its 6-DOF airframe than it
# declares it takes (the uav20: 3.8 g), so the what-if is stated: the uav20 is declared to take
# 6 g (airframe.params), which the point mass, having no structure, does not otherwise see.
name: limits_b
description: "paper_b at the point mass: load-factor limit x zero-lift drag (an airbrake), three seeds"
base: ../paper_b.yaml
levels: [point-mass]
seeds: [1, 2, 3]
grid:
  limits.n_g_max: [2.0, 3.0, 4.0, 6.0]
  airframe.cd0: [0.02, 0.05, 0.08]
overrides: {airframe: {params: {limits.n_g_max: 6.0}}}
keep_history: false
