# uav20: the one source of the JSBSim model in this folder. `uavform airframe build uav20`
# writes uav20.xml, Engines/ and Systems/ from it; a test fails if they differ from what it
# generates. Every derived number (tail areas, neutral point, stability derivatives, mass
# properties) is computed by src/uavform/plants/jsbsim/build.py with the formula quoted in
# the generated XML. Frames: structural x aft from the nose, y right, z up. SI units.
name: uav20
description: >-
  20 kg electric fixed-wing UAV (tractor motor, high wing, conventional tail) built around the
  airframe constants of Wang and Xin (2013): m = 20 kg, S = 1.37 m2, C_D = 0.02 + 0.1 C_L^2,
  thrust at most 125 N.
references:
  - {id: E, author: "B. Etkin, L. D. Reid", title: "Dynamics of Flight: Stability and Control, 3rd ed.", date: "1996"}
  - {id: N, author: "R. C. Nelson", title: "Flight Stability and Automatic Control, 2nd ed.", date: "1998"}
  - {id: R, author: "D. P. Raymer", title: "Aircraft Design: A Conceptual Approach", date: "2012"}
  - {id: BM, author: "R. W. Beard, T. W. McLain", title: "Small Unmanned Aircraft: Theory and Practice", date: "2012"}

# The paper's flat earth: a non-rotating sphere without J2, g = 9.81 m/s2 at 80 m.
planet: {radius_m: 6378137.0, g_mps2: 9.81, g_altitude_m: 80.0}

geometry:
  wing:
    area_m2: 1.37             # the paper's S
    span_m: 2.40              # AR 4.20: a low AR keeps Oswald's e plausible for the paper's k = 0.1
    x_le_m: 0.55
    z_m: 0.10                 # high wing, above the fuselage axis
    dihedral_deg: 3.0
    airfoil_efficiency: 0.95  # Helmbold's eta (section slope / 2 pi)
  horizontal_tail:
    volume: 0.50              # V_H = S_h l_h / (S c), from the wing ac (Raymer table 6.4: 0.4-0.6)
    arm_m: 1.20               # l_h, wing ac to tail ac
    aspect_ratio: 4.0
    efficiency: 0.9           # eta_h, dynamic-pressure ratio
  vertical_tail:
    volume: 0.05              # V_V = S_v l_v / (S b), from the wing ac
    arm_m: 1.20
    aspect_ratio: 1.5
    end_plate_factor: 1.55    # effective AR / geometric AR (fuselage and tailplane as end plates)
    ac_z_m: 0.254             # height of the fin's aerodynamic centre (structural frame)
  fuselage:
    length_m: 2.0
    diameter_m: 0.22
    volume_fraction: 0.8      # body volume / enclosing cylinder (its Cm_alpha: Munk's slender body)

mass:
  # Point masses plus their own inertia. shape: wing / horizontal_tail / vertical_tail take
  # that surface's plate from the geometry, fuselage its solid cylinder, box: [lx, ly, lz].
  # x_m: balance places that component so that the CG gives the static margin below.
  components:
    - {name: wing, mass_kg: 3.20, x_m: 0.7783, z_m: 0.100, shape: wing}
    - {name: fuselage, mass_kg: 3.60, x_m: 0.850, z_m: 0.000, shape: fuselage}
    - {name: horizontal tail, mass_kg: 0.45, x_m: 1.9358, z_m: 0.050, shape: horizontal_tail}
    - {name: vertical tail, mass_kg: 0.35, x_m: 1.9232, z_m: 0.2403, shape: vertical_tail}
    - {name: motor+prop+ESC, mass_kg: 1.60, x_m: 0.060, z_m: 0.000, box: [0.10, 0.10, 0.10]}
    - {name: payload (gimbal), mass_kg: 3.00, x_m: 0.300, z_m: -0.050, box: [0.20, 0.20, 0.20]}
    - {name: avionics+servos, mass_kg: 1.40, x_m: 0.950, z_m: 0.000, box: [0.30, 0.12, 0.08]}
    - {name: recovery chute, mass_kg: 1.00, x_m: 1.100, z_m: 0.050, box: [0.20, 0.12, 0.12]}
    - {name: battery (LiPo), mass_kg: 5.40, x_m: balance, z_m: -0.020, box: [0.30, 0.12, 0.08]}
  ixx_factor: 1.0             # scales the build-up's Ixx (roll-agility studies); 1 = as built

aerodynamics:
  cd0: 0.02                   # the paper's polar C_D = C_D0 + k C_L^2
  k: 0.1
  cl0: 0.10                   # airfoil zero-lift angle -2 deg, tail incidence
  static_margin: 0.10         # of the MAC; sets the CG (battery position) and C_m_alpha
  cl_zero_elevator: 0.15      # the lift coefficient trimmed with zero elevator (about 45 m/s): sets C_m0
  linear_alpha_deg: [-11.0, 12.0]   # attached flow: C_L = C_L0 + C_L_alpha alpha
  # C_L and the separated-flow drag beyond the attached range (Raymer fig. 12.10 trend for a
  # low-AR unswept wing: C_Lmax 1.05 at 14 deg; flat-plate values towards 90 deg)
  stall_lift: [[-90, 0.0], [-60, -0.65], [-45, -0.85], [-30, -0.70], [-20, -0.60], [-16, -0.70],
               [-13, -0.76], [14, 1.05], [16, 1.00], [20, 0.85], [30, 0.80], [45, 0.85], [60, 0.65], [90, 0.0]]
  stall_drag: [[-90, 1.20], [-60, 1.00], [-45, 0.75], [-30, 0.35], [-20, 0.12], [-16, 0.04],
               [-13, 0.01], [14, 0.01], [16, 0.04], [20, 0.12], [30, 0.35], [45, 0.75], [60, 1.00], [90, 1.20]]
  alpha_limits_deg: [-13.0, 14.0]   # trim searches only the attached-flow branch
  cm_alpha_hold_deg: 30.0     # C_m_alpha held beyond +-30 deg
  pitch_damping_factor: 1.1   # wing and fuselage add 10 % to the tail's C_m_q (Roskam part VI)
  # from a lifting-line computation for this planform (not reproduced here)
  roll_damping_wing: -0.428
  roll_damping_horizontal_tail: -0.023
  aileron_roll_power: 0.196   # C_l_da: ailerons 50-95 % semispan, 25 % chord, tau_a = 0.45
  adverse_yaw_k: -0.15        # C_n_da = 2 K C_L C_l_da (Nelson/Perkins)
  wing_yaw_damping: -0.005    # wing profile drag share of C_n_r

surfaces:
  elevator: {max_deg: 25.0, effectiveness: 0.55}   # tau_e, 35 % chord elevator (Nelson fig. 2.21)
  aileron: {max_deg: 20.0}
  rudder: {max_deg: 25.0, effectiveness: 0.5}      # tau_r, 40 % chord rudder
  servo: {tau_s: 0.05, rate_dps: 450.0}            # a 0.13 s/60 deg hobby servo

motor:
  thrust_max_n: 125.0         # the paper's T_max
  spool_tau_s: 0.3            # motor + propeller spool-up, first order
  x_m: 0.0                    # tractor on the nose; the thrust line runs at the CG height

notes:
  wing: >-
    The planform alone has e = 0.97 (lifting line); the rest is fuselage, motor and
    lift-dependent profile drag; a low AR keeps e plausible for the paper's large k. Lifting
    line gives a_w = 3.95/rad against Helmbold's below.
  horizontal_tail: >-
    V_H = 0.50 as Raymer table 6.4 gives for homebuilts and sailplanes (0.4-0.6 for small UAVs).
  servo: a standard 0.13 s/60 deg hobby servo
  lift: >-
    C_L0 from the airfoil's zero-lift angle (-2 deg) and the tail incidence; C_Lmax = 1.05 at
    14 deg (Raymer fig. 12.10 trend for low-AR unswept wings), post-stall and flat-plate values
    beyond; negative stall at -13 deg.

# Operating envelope the autopilot is designed over and the data sheet trims (80 m).
# roll_rate_max_dps: the declared roll capability, half the full-aileron steady roll rate at
# 40 m/s (288 deg/s, from the linearisation: -L_da da_max / L_p).
envelope: {speed_min_mps: 35.0, speed_max_mps: 75.0, design_speeds_mps: [40.0, 55.0, 70.0], reference_speed_mps: 55.0, altitude_m: 80.0,
           roll_rate_max_dps: 150.0}

# What the airframe can take: a scenario whose limits ask more is refused when it is loaded.
# Limit load factors of the structure as 14 CFR 23.337 sets them for a normal-category
# aeroplane: n+ = 2.1 + 24000 / (W + 10000) with W in lb, but not above 3.8
# (20 kg: 44.1 lb, n+ = 4.49), and n- = -0.4 n+. The bank is the largest the autopilot is shown
# to hold: steps to it at the design speeds, pulling up to n_g_max, rise within 1.5 s, stay
# within 5 % of it and slip no more than 3 deg or the 60 deg step (tests/test_limits.py).
limits: {n_g_max: 3.8, n_g_min: -1.52, bank_max_deg: 85.0}

# No autopilot section: the inner-loop gains are designed from this airframe's own JSBSim
# linearisation by `uavform airframe build` (src/uavform/plants/jsbsim/design.py,
# docs/airframes.md). An 'autopilot:' section here would replace them with hand values.
