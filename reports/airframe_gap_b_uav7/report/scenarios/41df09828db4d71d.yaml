# run 41df09828db4d71d: point-mass, seed 2, airframe.params.mass.ixx_factor=1.0, law wang_xin_2013
name: paper_b_uav7
description: 'Section V.B: rhombus formation, two obstacles on the paths of UAV 3
  and UAV 1 -- scaled to the uav7 (speeds x 0.6, lengths x 0.36)'
seed: 2
timing:
  duration_s: 84.0
  guidance_rate_hz: 20.0
  integration_step_s: 0.05
  jsbsim_rate_hz: 120.0
uavs:
- id: 1
  position_m:
  - 0.0
  - -72.0
  - 76.4
  speed_mps: 24.0
  gamma_deg: 0.0
  chi_deg: 0.0
- id: 2
  position_m:
  - 0.0
  - -21.6
  - 80.0
  speed_mps: 30.0
  gamma_deg: 0.0
  chi_deg: 0.0
- id: 3
  position_m:
  - 0.0
  - 21.6
  - 83.6
  speed_mps: 36.0
  gamma_deg: 0.0
  chi_deg: 0.0
- id: 4
  position_m:
  - 0.0
  - 72.0
  - 85.4
  speed_mps: 42.0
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
  - -36.0
  - 0.36
- - 36.0
  - 0.0
  - 0.36
- - -36.0
  - 0.0
  - 0.36
- - 0.0
  - 36.0
  - 0.36
reference:
  start_m:
  - 0.0
  - -36.0
  - 80.0
  velocity_mps:
  - 36.0
  - 0.0
  - 0.0
  access:
  - 1
obstacles:
- center_m:
  - 556.56
  - 8.28
  - 81.44
  radius_m: 5.4
- center_m:
  - 1986.84
  - -37.8
  - 80.0
  radius_m: 3.6
weights:
  w_p: 0.172133
  w_v: 2.58199
  w_c: 1.54919
  w_tp: 0.0666667
  w_tv: 1.0
radii:
  uav_m: 0.54
  detection_m: 36.0
  safe_m: 10.8
  sensor_range_m: null
limits:
  thrust_max_n: 60.0
  thrust_min_n: 0.0
  n_g_min: -1.5
  n_g_max: 2.0
  bank_max_deg: 80.0
airframe:
  jsbsim: uav7
  params:
    mass.ixx_factor: 1.0
  mass_kg: null
  wing_area_m2: null
  cd0: null
  k_d: null
  k_n: 1.0
  rho_kgm3: 1.225
  g_mps2: 9.81
  constants: checked
gust:
  enabled: true
  mean_wind_mps: 2.4
  turbulence_sigma_mps: 0.216
  turbulence_hold_s: 0.06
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
  name: wang_xin_2013
  params: {}
faults:
  on_collision: stop
  lost_uav: ignored_below
  events: []
