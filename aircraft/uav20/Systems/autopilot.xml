<?xml version="1.0"?>
<!-- Placeholder for the inner-loop autopilots (g-load/elevator, bank/aileron,
     coordination/rudder, thrust/throttle); to be replaced by the real autopilot system.

     Contract with the FCS in uav20.xml (keep it when replacing this file):
       ap/elevator-cmd-norm  [-1, 1]  added to pilot + trim pitch command; +1 = 25 deg TE down (nose down)
       ap/aileron-cmd-norm   [-1, 1]  added to pilot + trim roll command;  +1 = 20 deg, roll right
       ap/rudder-cmd-norm    [-1, 1]  added to pilot + trim yaw command;   +1 = 25 deg TE left (nose left)
       ap/throttle-cmd-norm  [0, 1]   REPLACES the pilot/trim throttle while ap/engage = 1
                                      (throttle 1 = 125 N)
       ap/engage             0 or 1   1 hands the throttle to the autopilot; the surface
                                      channels are always summed, so a disengaged autopilot
                                      must hold its surface commands at 0.
     Trim with ap/engage = 0 (JSBSim trim moves fcs/throttle-cmd-norm and the trim
     commands), then set ap/throttle-cmd-norm to the trimmed throttle before engaging: the
     hand-over is bumpless. -->
<system name="uav20-autopilot-placeholder">
  <property value="0">ap/engage</property>
  <property value="0">ap/elevator-cmd-norm</property>
  <property value="0">ap/aileron-cmd-norm</property>
  <property value="0">ap/rudder-cmd-norm</property>
  <property value="0">ap/throttle-cmd-norm</property>
</system>
