# A 16-UAV grid with three obstacles on its columns' paths.
# Generated once with uavform.config.generators.scaled_scenario(paper_b, 16, 'grid', 'k_nearest',
# spacing=150) (its seed=0: starts within a seeded jitter of each slot, all at the
# reference speed; UAV 1 holds the reference, whose start is its slot), starts rounded to
# 0.1 m; then the obstacles were placed by hand and the file written out as plain YAML.
# Every other value is paper_b's. The spacing is above the 100 m detection radius, as
# in the paper's rhombus (nearest slots 141 m apart): at 100 m the grid's neighbours sit
# on each other's detection circles and the avoidance term (39) drove a UAV into the
# ground within 12 s. The 2-nearest-slot graph (plus the path 1-2-...-16) has e_2 = 0.59,
# so condition (21) w_v^2 e > 2 w_p w_c (4 e > 0.32) holds.
# The UAVs, graph and offsets can now be written as a section, the starts unrounded:
# formation: {n: 16, shape: grid, graph: k_nearest, spacing_m: 150.0} (docs/studies.md).
name: grid16_obstacles
description: "16 UAVs in a 4 x 4 grid (paper_b constants), obstacles on the paths of three columns"
seed: 1
timing:
  duration_s: 140.0
  guidance_rate_hz: 20.0
  integration_step_s: 0.05
  jsbsim_rate_hz: 120.0
uavs:
  - {id: 1, position_m: [6.5, -82.4, 75.5], speed_mps: 60.0, gamma_deg: 0.0, chi_deg: 0.0}
  - {id: 2, position_m: [10.8, 32.6, 83.5], speed_mps: 60.0, gamma_deg: 0.0, chi_deg: 0.0}
  - {id: 3, position_m: [5.5, 185.1, 79.9], speed_mps: 60.0, gamma_deg: 0.0, chi_deg: 0.0}
  - {id: 4, position_m: [-34.7, 350.7, 82.2], speed_mps: 60.0, gamma_deg: 0.0, chi_deg: 0.0}
  - {id: 5, position_m: [-144.4, -91.1, 78.6], speed_mps: 60.0, gamma_deg: 0.0, chi_deg: 0.0}
  - {id: 6, position_m: [-176.7, 83.5, 83.3], speed_mps: 60.0, gamma_deg: 0.0, chi_deg: 0.0}
  - {id: 7, position_m: [-181.5, 193.5, 77.0], speed_mps: 60.0, gamma_deg: 0.0, chi_deg: 0.0}
  - {id: 8, position_m: [-156.7, 358.9, 81.2], speed_mps: 60.0, gamma_deg: 0.0, chi_deg: 0.0}
  - {id: 9, position_m: [-309.5, -83.6, 81.7], speed_mps: 60.0, gamma_deg: 0.0, chi_deg: 0.0}
  - {id: 10, position_m: [-311.5, 48.3, 75.7], speed_mps: 60.0, gamma_deg: 0.0, chi_deg: 0.0}
  - {id: 11, position_m: [-299.8, 223.4, 89.7], speed_mps: 60.0, gamma_deg: 0.0, chi_deg: 0.0}
  - {id: 12, position_m: [-296.4, 360.8, 77.8], speed_mps: 60.0, gamma_deg: 0.0, chi_deg: 0.0}
  - {id: 13, position_m: [-466.1, -96.7, 78.9], speed_mps: 60.0, gamma_deg: 0.0, chi_deg: 0.0}
  - {id: 14, position_m: [-433.0, 52.0, 85.2], speed_mps: 60.0, gamma_deg: 0.0, chi_deg: 0.0}
  - {id: 15, position_m: [-450.5, 211.8, 76.2], speed_mps: 60.0, gamma_deg: 0.0, chi_deg: 0.0}
  - {id: 16, position_m: [-473.0, 362.5, 84.4], speed_mps: 60.0, gamma_deg: 0.0, chi_deg: 0.0}
graph:  # each UAV to its 2 nearest slots, plus the path 1-2-...-16
  edges: [[1, 2], [1, 5], [2, 3], [2, 6], [3, 4], [3, 7], [4, 5], [4, 8], [5, 6], [5, 9], [6, 7], [6, 10], [7, 8], [7, 11], [8, 9], [8, 12], [9, 10], [9, 13], [10, 11], [10, 14], [11, 12], [11, 15], [12, 13], [12, 16], [13, 14], [14, 15], [15, 16]]
formation_offsets_m:  # 4 x 4 grid, 150 m, centred; rows across the track, front row first
  - [225.0, -225.0, 1.0]
  - [225.0, -75.0, 1.0]
  - [225.0, 75.0, 1.0]
  - [225.0, 225.0, 1.0]
  - [75.0, -225.0, 1.0]
  - [75.0, -75.0, 1.0]
  - [75.0, 75.0, 1.0]
  - [75.0, 225.0, 1.0]
  - [-75.0, -225.0, 1.0]
  - [-75.0, -75.0, 1.0]
  - [-75.0, 75.0, 1.0]
  - [-75.0, 225.0, 1.0]
  - [-225.0, -225.0, 1.0]
  - [-225.0, -75.0, 1.0]
  - [-225.0, 75.0, 1.0]
  - [-225.0, 225.0, 1.0]
reference:
  start_m: [0.0, -100.0, 80.0]
  velocity_mps: [60.0, 0.0, 0.0]
  access: [1]
obstacles:  # the columns' slots: y = -100 (UAVs 1 5 9 13), 50 (2 6 10 14), 200 (3 7 11 15), 350 (4 8 12 16)
  - {center_m: [1500.0, 50.0, 80.0], radius_m: 15.0}  # on the path of the column y = 50
  - {center_m: [3200.0, 350.0, 82.0], radius_m: 10.0}  # on the path of the column y = 350
  - {center_m: [5000.0, -100.0, 80.0], radius_m: 12.0}  # on the path of the column y = -100 (UAV 1 leads it)
weights: {w_p: 0.08, w_v: 2.0, w_c: 2.0, w_tp: 0.04, w_tv: 1.0}
radii: {uav_m: 1.5, detection_m: 100.0, safe_m: 30.0}
limits: {thrust_max_n: 125.0, thrust_min_n: 0.0, n_g_min: -1.5, n_g_max: 2.0, bank_max_deg: 80.0}
airframe: {mass_kg: 20.0, wing_area_m2: 1.37, cd0: 0.02, k_d: 0.1, k_n: 1.0, rho_kgm3: 1.225, g_mps2: 9.81}
gust:
  enabled: true
  mean_wind_mps: 4.0
  turbulence_sigma_mps: 0.36
  turbulence_hold_s: 0.1
  direction_deg: 0.0
turbulence: {wind_at_20ft_mps: 0.0}
readings:
  tangent_side: literal
  tangent_reference: x_axis
  avoidance_distance: 3d
  avoid_uavs: all_in_range
  objects_behind: act
  bank_branch: atan
  drag_airspeed: "true"
  saturation: independent
