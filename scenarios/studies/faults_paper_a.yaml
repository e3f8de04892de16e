# Faults in flight on paper_a (docs/faults.md), at the three levels: each UAV's motor failing
# at 30 s, UAV 1 (the only one with the reference) lost at 30 s, a 10 s navigation outage of
# UAV 1, a 10 s blackout of every link, and UAV 3's aileron stuck (6-DOF only: the other levels
# record it as not representable and fly without it). The paper's law as printed holds what it
# last heard from a silent neighbour; the *_drop1s cases give it drop_silent_after_s: 1.0 (a
# neighbour silent for 1 s leaves its consensus). "nominal" is the same run without a fault.
name: faults_paper_a
description: "paper_a: motor failure, UAV lost, navigation outage, link blackout, stuck aileron"
base: ../paper_a.yaml
levels: [double-integrator, point-mass, jsbsim]
cases:
  nominal: {}
  motor_1: {faults: {events: [{at_s: 30.0, uav: 1, kind: motor_failure}]}}
  motor_2: {faults: {events: [{at_s: 30.0, uav: 2, kind: motor_failure}]}}
  motor_3: {faults: {events: [{at_s: 30.0, uav: 3, kind: motor_failure}]}}
  motor_4: {faults: {events: [{at_s: 30.0, uav: 4, kind: motor_failure}]}}
  motor_2_drop1s:
    faults: {events: [{at_s: 30.0, uav: 2, kind: motor_failure}]}
    law: {params: {drop_silent_after_s: 1.0}}
  lost_1: {faults: {events: [{at_s: 30.0, uav: 1, kind: uav_lost}]}}
  lost_1_obstacle: {faults: {lost_uav: obstacle, events: [{at_s: 30.0, uav: 1, kind: uav_lost}]}}
  lost_1_drop1s:
    faults: {events: [{at_s: 30.0, uav: 1, kind: uav_lost}]}
    law: {params: {drop_silent_after_s: 1.0}}
  nav_outage_1: {faults: {events: [{at_s: 30.0, uav: 1, kind: navigation_outage, duration_s: 10.0}]}}
  blackout_all: {faults: {events: [{at_s: 30.0, kind: link_blackout, duration_s: 10.0}]}}
  blackout_all_drop1s:
    faults: {events: [{at_s: 30.0, kind: link_blackout, duration_s: 10.0}]}
    law: {params: {drop_silent_after_s: 1.0}}
  aileron_3_stuck: {faults: {events: [{at_s: 30.0, uav: 3, kind: surface_stuck, surface: aileron}]}}
  aileron_3_stuck_2deg:
    faults: {events: [{at_s: 30.0, uav: 3, kind: surface_stuck, surface: aileron, deflection_deg: 2.0}]}
