# uav7: a 7 kg airframe of a more agile class than the uav20: a third of the mass, a
# higher-aspect-ratio wing of 0.55 m2 (similar wing loading), a tenth of the roll inertia,
# larger ailerons on faster servos and a thrust-to-weight of 0.87. The one source of the
# JSBSim model in this folder (`uavform airframe build uav7`).
name: uav7
description: >-
  7 kg electric fixed-wing UAV (tractor motor, high wing, conventional tail), a more agile
  class than the uav20: similar wing loading, a tenth of its roll inertia, faster roll and
  a 60 N motor.
references:
  - {id: N, author: "R. C. Nelson", title: "Flight Stability and Automatic Control, 2nd ed.", date: "1998"}
  - {id: R, author: "D. P. Raymer", title: "Aircraft Design: A Conceptual Approach", date: "2012"}
  - {id: BM, author: "R. W. Beard, T. W. McLain", title: "Small Unmanned Aircraft: Theory and Practice", date: "2012"}

planet: {radius_m: 6378137.0, g_mps2: 9.81, g_altitude_m: 80.0}

geometry:
  wing: {area_m2: 0.55, span_m: 1.80, x_le_m: 0.35, z_m: 0.06, dihedral_deg: 3.0, airfoil_efficiency: 0.95}
  horizontal_tail: {volume: 0.50, arm_m: 0.75, aspect_ratio: 4.0, efficiency: 0.9}
  vertical_tail: {volume: 0.05, arm_m: 0.75, aspect_ratio: 1.5, end_plate_factor: 1.55, ac_z_m: 0.19}
  fuselage: {length_m: 1.2, diameter_m: 0.14, volume_fraction: 0.8}   # Cm_alpha: Munk's slender body

mass:
  components:
    - {name: wing, mass_kg: 1.00, x_m: 0.472, z_m: 0.060, shape: wing}
    - {name: fuselage, mass_kg: 1.10, x_m: 0.550, z_m: 0.000, shape: fuselage}
    - {name: horizontal tail, mass_kg: 0.15, x_m: 1.202, z_m: 0.030, shape: horizontal_tail}
    - {name: vertical tail, mass_kg: 0.12, x_m: 1.197, z_m: 0.162, shape: vertical_tail}
    - {name: motor+prop+ESC, mass_kg: 0.60, x_m: 0.040, z_m: 0.000, box: [0.07, 0.07, 0.07]}
    - {name: payload (camera), mass_kg: 1.20, x_m: 0.200, z_m: -0.030, box: [0.12, 0.12, 0.12]}
    - {name: avionics+servos, mass_kg: 0.60, x_m: 0.600, z_m: 0.000, box: [0.20, 0.08, 0.05]}
    - {name: recovery chute, mass_kg: 0.40, x_m: 0.700, z_m: 0.030, box: [0.12, 0.08, 0.08]}
    - {name: battery (LiPo), mass_kg: 1.83, x_m: balance, z_m: -0.015, box: [0.20, 0.08, 0.05]}
  ixx_factor: 1.0

aerodynamics:
  cd0: 0.025                  # a smaller airframe: relatively more wetted area
  k: 0.072                    # Oswald e = 0.75 at AR 5.9
  cl0: 0.10
  static_margin: 0.10
  cl_zero_elevator: 0.25      # about 30 m/s
  linear_alpha_deg: [-11.0, 12.0]
  stall_lift: [[-90, 0.0], [-60, -0.65], [-45, -0.85], [-30, -0.70], [-20, -0.60], [-16, -0.70],
               [-13, -0.78], [14, 1.10], [16, 1.02], [20, 0.85], [30, 0.80], [45, 0.85], [60, 0.65], [90, 0.0]]
  stall_drag: [[-90, 1.20], [-60, 1.00], [-45, 0.75], [-30, 0.35], [-20, 0.12], [-16, 0.04],
               [-13, 0.01], [14, 0.01], [16, 0.04], [20, 0.12], [30, 0.35], [45, 0.75], [60, 1.00], [90, 1.20]]
  alpha_limits_deg: [-13.0, 14.0]
  cm_alpha_hold_deg: 30.0
  pitch_damping_factor: 1.1
  roll_damping_wing: -0.50            # rectangular wing, AR 5.9 (lifting-line trend with AR)
  roll_damping_horizontal_tail: -0.02
  aileron_roll_power: 0.25            # ailerons 40-95 % semispan, 30 % chord
  adverse_yaw_k: -0.15
  wing_yaw_damping: -0.005

surfaces:
  elevator: {max_deg: 25.0, effectiveness: 0.55}
  aileron: {max_deg: 25.0}
  rudder: {max_deg: 25.0, effectiveness: 0.5}
  servo: {tau_s: 0.03, rate_dps: 600.0}   # digital servos
  # At its lowest design speed the uav7 flies a C_L of 0.71 in a 2 g turn (the uav20 0.29), so
  # the rolling wing's yaw C_n_p p = -(C_L / 8) p b / 2V is as large as the ailerons' adverse
  # yaw, and the turn's roll from yaw rate (C_l_r, C_L / 4 of it) needs a steady aileron: the
  # autopilot feeds both forward (docs/airframes.md, 'Coordination at high C_L') rather than
  # waiting for the sideslip and the bank error they would make.
  lift_cross_feedforward: true

motor:
  thrust_max_n: 60.0
  spool_tau_s: 0.2
  x_m: 0.0

# roll_rate_max_dps: the declared roll capability (digital servos, a stiff 1.8 m wing, a
# 500 deg/s gyro range); 3/4 of the full-aileron steady roll rate at 24 m/s (319 deg/s, from
# the linearisation: -L_da da_max / L_p), so the rate loop keeps aileron in hand.
envelope: {speed_min_mps: 20.0, speed_max_mps: 45.0, design_speeds_mps: [24.0, 33.0, 42.0], reference_speed_mps: 33.0, altitude_m: 80.0,
           roll_rate_max_dps: 240.0}

# What the airframe can take: a scenario whose limits ask more is refused when it is loaded.
# Limit load factors of the structure as 14 CFR 23.337 sets them for a normal-category
# aeroplane: n+ = 2.1 + 24000 / (W + 10000) with W in lb, but not above 3.8
# (7 kg: 15.4 lb, n+ = 4.50), and n- = -0.4 n+. The bank is the largest the autopilot is shown
# to hold: steps to it at the design speeds, pulling up to n_g_max, rise within 1.5 s, stay
# within 5 % of it and slip no more than 3 deg or the 60 deg step (tests/test_limits.py).
limits: {n_g_max: 3.8, n_g_min: -1.52, bank_max_deg: 85.0}

# No autopilot section: the inner-loop gains are designed from this airframe's own JSBSim
# linearisation by `uavform airframe build` (src/uavform/plants/jsbsim/design.py,
# docs/airframes.md). An 'autopilot:' section here would replace them with hand values.
