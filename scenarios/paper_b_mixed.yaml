# Scenario B (two obstacles on the paths of UAV 3 and UAV 1) flown by a mixed formation (issue
# 28, section 3): the airframes, the slots and the scaling are those of scenarios/paper_a_mixed.yaml,
# so that obstacle 2 lies on the path of the aerosonde (UAV 1) and obstacle 1 on that of a uav20
# (UAV 3), and each encounter's escape bound is the bound of the UAV that flies it.
# Speeds: the paper's scaled by the rule of docs/airframes.md ('Scenarios scaled to an airframe',
# the rule of scenarios/paper_a_aerosonde.yaml) with s = 0.5: speeds x s (20-35 m/s, the
# reference 30 m/s), lengths x s^2 = 0.25 (positions, offsets, obstacle centres and radii, the
# regions; altitudes about 80 m), times x s (duration 70 s, gust hold; the guidance step 0.025 s),
# weights w_p x s^-1.5, w_v x s^-0.5, w_c x s^0.5, w_tp x 1/s. The rule for a mixed formation:
# the largest s at which the slowest airframe flies its slot and the common reference inside its
# level-flight range: the aerosonde's declared range is 16-31 m/s (aircraft/aerosonde/airframe.yaml,
# envelope), so its 20 m/s start and the 30 m/s reference are inside it, the uav7's (20-45 m/s)
# holds its 25 m/s, and the uav20s (declared 35-75 m/s) start at 30 and 35 and converge on 30,
# below their declared minimum (the report flags it; slower does not work for them: see
# scenarios/paper_a_mixed.yaml).
name: paper_b_mixed
description: "Section V.B scaled (speeds x 0.5, lengths x 0.25), flown by a mixed formation: aerosonde, uav7, uav20, uav20"
seed: 1
timing:
  duration_s: 70
  guidance_rate_hz: 40
  integration_step_s: 0.025
  jsbsim_rate_hz: 120
uavs:
  - {id: 1, position_m: [0, -50, 77.5], speed_mps: 20, gamma_deg: 0, chi_deg: 0,
     airframe: {jsbsim: aerosonde, k_n: 1, rho_kgm3: 1.225, g_mps2: 9.81}, limits: {thrust_max_n: 36.4, bank_max_deg: 70}}
  - {id: 2, position_m: [0, -15, 80], speed_mps: 25, gamma_deg: 0, chi_deg: 0,
     airframe: {jsbsim: uav7, k_n: 1, rho_kgm3: 1.225, g_mps2: 9.81}, limits: {thrust_max_n: 60.0}}
  - {id: 3, position_m: [0, 15, 82.5], speed_mps: 30, gamma_deg: 0, chi_deg: 0}
  - {id: 4, position_m: [0, 50, 83.75], speed_mps: 35, gamma_deg: 0, chi_deg: 0}
graph:
  edges: [[1, 2], [2, 3], [3, 4]]  # Laplacian (68): path 1-2-3-4
formation_offsets_m:  # (69): rhombus, x s^2
  - [0, -25, 0.25]
  - [25, 0, 0.25]
  - [-25, 0, 0.25]
  - [0, 25, 0.25]
reference:
  start_m: [0, -25, 80]
  velocity_mps: [30, 0, 0]
  access: [1]
obstacles:
  - {center_m: [386.5, 5.75, 81], radius_m: 3.75}      # on UAV 3's path (a uav20)
  - {center_m: [1379.75, -26.25, 80], radius_m: 2.5}   # on UAV 1's path (the aerosonde)
weights: {w_p: 0.226274, w_v: 2.82843, w_c: 1.41421, w_tp: 0.08, w_tv: 1}
radii: {uav_m: 0.375, detection_m: 25, safe_m: 7.5}
limits: {thrust_max_n: 125.0, thrust_min_n: 0.0, n_g_min: -1.5, n_g_max: 2, bank_max_deg: 80}  # the paper's (the uav20's); UAVs 1 and 2 their own
airframe: {jsbsim: uav20, k_n: 1, rho_kgm3: 1.225, g_mps2: 9.81}   # UAVs 3 and 4; constants follow it
gust:
  enabled: true
  mean_wind_mps: 2
  turbulence_sigma_mps: 0.18
  turbulence_hold_s: 0.05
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
