# paper_a scaled to the uav7 (aircraft/uav7): the same flight in the small airframe's speed
# range. With s = 0.6 (the uav7's design speeds 24/33/42 m/s over the uav20's 40/55/70):
#   speeds x s, lengths x s^2 (positions, offsets, radii; altitudes about 80 m), times x s
#   (duration, gust hold), law weights w_p x s^-1.5, w_v x s^-0.5, w_c x s^0.5, w_tp x 1/s,
#   w_tv x 1. Then every term of the law's acceleration (43) is unchanged: the Laplacian
#   terms (w_p/w_c) L p and (w_v/w_c) L v, the tracking gradient over 2 w_c^2, and the
#   avoidance gradient (a ratio of lengths times a velocity, over 2 w_c^2). So the commanded
#   load factor and bank are the same at corresponding times, and every turn's radius
#   V^2 / (g n) scales as s^2 like the geometry: the scaled flight is the same picture at
#   s^2 size, flown s times faster in time units scaled by s. Condition (21),
#   w_v^2 e > 2 w_p w_c, scales by 1/s on both sides and still holds. The exact similarity
#   holds for the double integrator; the point mass and the 6-DOF add the airframe's own drag,
#   thrust (60 N limit) and inner loops, which do not scale: that difference is what
#   scenarios/studies/airframe_gap.yaml measures. The time steps are the original's
#   (JSBSim's rate must be a multiple of the guidance rate). The point-mass constants follow
#   the uav7 (polar fitted to its trims; airframe.mass_kg etc. unset).
# Generated from scenarios/paper_a.yaml with the factors above (docs/airframes.md, 'Scenarios
# scaled to an airframe').
name: paper_a_uav7
description: "Section V.A: rhombus formation, reference tracking, one obstacle off the paths -- scaled to the uav7 (speeds x 0.6, lengths x 0.36)"
seed: 1
timing:
  duration_s: 60
  guidance_rate_hz: 20
  integration_step_s: 0.05
  jsbsim_rate_hz: 120
uavs:
  - {id: 1, position_m: [0, -72, 76.4], speed_mps: 24, gamma_deg: 0, chi_deg: 0}
  - {id: 2, position_m: [0, -21.6, 80], speed_mps: 30, gamma_deg: 0, chi_deg: 0}
  - {id: 3, position_m: [0, 21.6, 83.6], speed_mps: 36, gamma_deg: 0, chi_deg: 0}
  - {id: 4, position_m: [0, 72, 85.4], speed_mps: 42, gamma_deg: 0, chi_deg: 0}
graph:
  edges: [[1, 2], [2, 3], [3, 4]]  # Laplacian (68): path 1-2-3-4
formation_offsets_m:  # (69): rhombus, x s^2
  - [0, -36, 0.36]
  - [36, 0, 0.36]
  - [-36, 0, 0.36]
  - [0, 36, 0.36]
reference:
  start_m: [0, -36, 80]
  velocity_mps: [36, 0, 0]
  access: [1]
obstacles:
  - {center_m: [-360, 0, 80], radius_m: 5.4}   # off every UAV's path
weights: {w_p: 0.172133, w_v: 2.58199, w_c: 1.54919, w_tp: 0.0666667, w_tv: 1}
radii: {uav_m: 0.54, detection_m: 36, safe_m: 10.8}
limits: {thrust_max_n: 60.0, thrust_min_n: 0.0, n_g_min: -1.5, n_g_max: 2, bank_max_deg: 80}  # the uav7's 60 N motor
airframe: {jsbsim: uav7, k_n: 1, rho_kgm3: 1.225, g_mps2: 9.81}
gust:
  enabled: true
  mean_wind_mps: 2.4
  turbulence_sigma_mps: 0.216
  turbulence_hold_s: 0.06
  direction_deg: 0
turbulence: {wind_at_20ft_mps: 0}
readings:
  tangent_side: literal
  tangent_reference: x_axis
  avoidance_distance: 3d
  avoid_uavs: all_in_range
  objects_behind: act
  bank_branch: atan
  drag_airspeed: "true"
  saturation: independent
