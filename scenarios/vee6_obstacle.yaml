# A 6-UAV vee through one obstacle on the path of UAV 3 (the inner UAV of the +y arm).
# Generated once with uavform.config.generators.scaled_scenario(paper_b, 6, 'vee', 'k_nearest',
# spacing=150) (its seed=0: starts within a seeded jitter of each slot, all at the reference
# speed; UAV 1 holds the reference, whose start is its slot; n even leaves the apex empty),
# starts rounded to 0.1 m; then the obstacle was placed by hand 2 m off UAV 3's track at
# x = 2000 m (the track flown without it: y = 1.9 m, h = 80.2 m at x = 2000 m, point mass)
# and the file written out as plain YAML. Every other value is paper_b's. Neighbouring slots
# are 150 m apart, beyond the 100 m detection radius; the 2-nearest-slot graph (plus the path)
# has e_2 = 2.59, so condition (21) holds.
name: vee6_obstacle
description: "6 UAVs in a vee (paper_b constants), one obstacle on the path of UAV 3"
seed: 1
timing:
  duration_s: 100.0
  guidance_rate_hz: 20.0
  integration_step_s: 0.05
  jsbsim_rate_hz: 120.0
uavs:
  - {id: 1, position_m: [-9.0, -95.3, 86.7], speed_mps: 60.0, gamma_deg: 0.0, chi_deg: 0.0}
  - {id: 2, position_m: [-13.4, -321.4, 80.1], speed_mps: 60.0, gamma_deg: 0.0, chi_deg: 0.0}
  - {id: 3, position_m: [-137.3, -9.3, 80.1], speed_mps: 60.0, gamma_deg: 0.0, chi_deg: 0.0}
  - {id: 4, position_m: [-137.7, -414.5, 74.5], speed_mps: 60.0, gamma_deg: 0.0, chi_deg: 0.0}
  - {id: 5, position_m: [-215.3, 103.2, 81.3], speed_mps: 60.0, gamma_deg: 0.0, chi_deg: 0.0}
  - {id: 6, position_m: [-214.9, -512.0, 83.7], speed_mps: 60.0, gamma_deg: 0.0, chi_deg: 0.0}
graph:  # each UAV to its 2 nearest slots, plus the path 1-2-...-6
  edges: [[1, 2], [1, 3], [1, 5], [2, 3], [2, 4], [2, 6], [3, 4], [3, 5], [4, 5], [4, 6], [5, 6]]
formation_offsets_m:  # vee, 150 m between neighbouring slots, centred; the +y arm is UAVs 1 3 5
  - [106.1, 106.1, 1.0]
  - [106.1, -106.1, 1.0]
  - [0.0, 212.1, 1.0]
  - [0.0, -212.1, 1.0]
  - [-106.1, 318.2, 1.0]
  - [-106.1, -318.2, 1.0]
reference:
  start_m: [0.0, -100.0, 80.0]
  velocity_mps: [60.0, 0.0, 0.0]
  access: [1]
obstacles:
  - {center_m: [2000.0, 3.9, 81.0], radius_m: 15.0}  # 2 m off UAV 3's track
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
law: {name: limit_aware}
