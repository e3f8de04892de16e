# paper_b scaled to the aerosonde (generated: python scripts/scale_scenario.py scenarios/paper_b.yaml aerosonde scenarios/paper_b_aerosonde.yaml --s 0.4 --guidance-rate-hz 40).
# s = 0.4, below the rule's 0.4207 (the aerosonde's lowest design speed 22 m/s over the uav20's 40 m/s, capped so that the paper's 70 m/s becomes 0.95 of its top level speed 31 m/s);
# speeds x s, lengths x s^2, times x s, law weights w_p x s^-1.5, w_v x s^-0.5, w_c x s^0.5, w_tp x 1/s (docs/airframes.md, 'Scenarios scaled to an airframe');
# limits capped at the airframe's declared envelope (thrust, bank, n); the guidance at 40 Hz, its step scaled as a time too.
name: paper_b_aerosonde
description: 'Section V.B: rhombus formation, two obstacles on the paths of UAV 3 and UAV 1 -- scaled to the aerosonde
  (speeds x 0.4, lengths x 0.16)'
seed: 1
timing: {duration_s: 56.0, guidance_rate_hz: 40.0, integration_step_s: 0.025, jsbsim_rate_hz: 120.0}
uavs:
- id: 1
  position_m: [0.0, -32.0, 81.55]
  speed_mps: 16.0
  gamma_deg: 0.0
  chi_deg: 0.0
- id: 2
  position_m: [0.0, -9.6, 83.15]
  speed_mps: 20.0
  gamma_deg: 0.0
  chi_deg: 0.0
- id: 3
  position_m: [0.0, 9.6, 84.75]
  speed_mps: 24.0
  gamma_deg: 0.0
  chi_deg: 0.0
- id: 4
  position_m: [0.0, 32.0, 85.55]
  speed_mps: 28.0
  gamma_deg: 0.0
  chi_deg: 0.0
graph:
  edges:
  - [1, 2]
  - [2, 3]
  - [3, 4]
formation_offsets_m:
- [0.0, -16.0, 0.16]
- [16.0, 0.0, 0.16]
- [-16.0, 0.0, 0.16]
- [0.0, 16.0, 0.16]
reference:
  start_m: [0.0, -16.0, 80.0]
  velocity_mps: [24.0, 0.0, 0.0]
  access: [1]
obstacles:
- center_m: [247.36, 3.68, 83.79]
  radius_m: 2.4
- center_m: [883.04, -16.8, 83.15]
  radius_m: 1.6
weights: {w_p: 0.316228, w_v: 3.16228, w_c: 1.26491, w_tp: 0.1, w_tv: 1.0}
radii: {uav_m: 0.24, detection_m: 16.0, safe_m: 4.8}
limits: {thrust_max_n: 36.0, thrust_min_n: 0.0, n_g_min: -1.5, n_g_max: 2.0, bank_max_deg: 70}
airframe: {jsbsim: aerosonde, k_n: 1, rho_kgm3: 1.225, g_mps2: 9.81}
gust: {enabled: true, mean_wind_mps: 1.6, turbulence_sigma_mps: 0.144, turbulence_hold_s: 0.04, direction_deg: 0.0}
turbulence: {wind_at_20ft_mps: 0.0}
readings: {tangent_side: literal, tangent_reference: x_axis, avoidance_distance: 3d, avoid_uavs: all_in_range, objects_behind: act,
  bank_branch: atan, drag_airspeed: 'true', saturation: independent}
