# run 2198d1649a4d85bc: point-mass, seed 1, sample=1634, law limit_aware (avoid_uavs = true, bank_roll_in_s = 0.7, clearance_m = 12.0, ground_margin_m = 30.0, horizon_s = 6.0, load_roll_in_s = 0.3, return_damping = 1.0, return_rate_rad_s = 0.4, roll_in_s = 0.65, speed_ceiling_mps = 80.0, speed_floor_mps = 35.0, speed_rate_per_s = 1.0, vertical_load_min = 0.2)
name: paper_b
description: 'Section V.B: rhombus formation, two obstacles on the paths of UAV 3
  and UAV 1'
seed: 1
timing:
  duration_s: 140.0
  guidance_rate_hz: 20.0
  integration_step_s: 0.05
  jsbsim_rate_hz: 120.0
uavs:
- id: 1
  position_m:
  - 19.01246008037105
  - -210.68634741360458
  - 42.6465976223097
  speed_mps: 41.91102898490066
  gamma_deg: 0.0
  chi_deg: 0.0
- id: 2
  position_m:
  - -12.971538905211663
  - -28.804446107360548
  - 92.97235679769017
  speed_mps: 48.38005163165034
  gamma_deg: 0.0
  chi_deg: 0.0
- id: 3
  position_m:
  - 8.176837364603884
  - 17.70696738502282
  - 90.46911417410934
  speed_mps: 60.09202136111306
  gamma_deg: 0.0
  chi_deg: 0.0
- id: 4
  position_m:
  - 16.160755136419134
  - 185.12343012311433
  - 70.14123802196441
  speed_mps: 70.14426501773738
  gamma_deg: 0.0
  chi_deg: 0.0
graph:
  edges:
  - - 1
    - 2
  - - 2
    - 3
  - - 3
    - 4
  laplacian: null
formation_offsets_m:
- - 0.0
  - -100.0
  - 1.0
- - 100.0
  - 0.0
  - 1.0
- - -100.0
  - 0.0
  - 1.0
- - 0.0
  - 100.0
  - 1.0
reference:
  start_m:
  - 0.0
  - -100.0
  - 80.0
  velocity_mps:
  - 60.0
  - 0.0
  - 0.0
  access:
  - 1
obstacles:
- center_m:
  - 1546.0
  - 23.0
  - 84.0
  radius_m: 15.0
- center_m:
  - 5519.0
  - -105.0
  - 80.0
  radius_m: 10.0
weights:
  w_p: 0.08
  w_v: 2.0
  w_c: 2.0
  w_tp: 0.04
  w_tv: 1.0
radii:
  uav_m: 1.5
  detection_m: 100.0
  safe_m: 30.0
  sensor_range_m: null
limits:
  thrust_max_n: 125.0
  thrust_min_n: 0.0
  n_g_min: -1.5
  n_g_max: 2.0
  bank_max_deg: 80.0
airframe:
  jsbsim: uav20
  params: {}
  mass_kg: 20.0
  wing_area_m2: 1.37
  cd0: 0.02
  k_d: 0.1
  k_n: 1.0
  rho_kgm3: 1.225
  g_mps2: 9.81
  constants: checked
gust:
  enabled: true
  mean_wind_mps: 4.0
  turbulence_sigma_mps: 0.36
  turbulence_hold_s: 0.1
  direction_deg: 0.0
turbulence:
  wind_at_20ft_mps: 0.0
communication:
  enabled: false
  update_rate_hz: 20.0
  latency_s: 0.0
  latency_jitter_s: 0.0
  loss:
    model: none
    probability: 0.0
    burst_enter_probability: 0.0
    burst_exit_probability: 1.0
    loss_in_burst: 1.0
  hold: last
  reference_link: true
sensing:
  enabled: false
  gnss_rate_hz: 5.0
  position_sigma_m: 1.5
  vertical_sigma_m: 3.0
  velocity_sigma_mps: 0.1
  object_sigma_m: 0.5
  object_sigma_per_m: 0.01
  attitude_sigma_deg: 0.1
  attitude_bias_sigma_deg: 0.5
  rate_sigma_dps: 0.1
  airdata_angle_sigma_deg: 0.5
  airspeed_sigma_mps: 0.5
  load_factor_sigma_g: 0.01
readings:
  tangent_side: literal
  tangent_reference: x_axis
  avoidance_distance: 3d
  avoid_uavs: all_in_range
  objects_behind: act
  bank_branch: atan
  drag_airspeed: 'true'
  saturation: independent
  thrust_drag_load: raw
law:
  name: limit_aware
  params: {}
faults:
  on_collision: stop
  lost_uav: ignored_below
  events: []
