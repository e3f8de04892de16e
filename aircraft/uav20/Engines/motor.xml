<?xml version="1.0"?>
<!-- Electric motor of the uav20. With the 'direct' thruster JSBSim turns the engine power
     into thrust as  thrust[lbf] = power[W] * throttle / 745.7 * 550,  so the power below is
     chosen to give exactly 125 N (28.1011 lbf) at full throttle:
       P = 28.1011 lbf * 745.7 / 550 = 38.100 W   (a scale factor, not the shaft power).
     Idle floor: 0 (an electric motor can stop). Spool-up/down dynamics are not here but in
     the FCS throttle actuator (first-order lag, time constant 0.3 s), which JSBSim bypasses
     during trim. -->
<electric_engine name="uav20-motor">
  <power unit="WATTS"> 38.100 </power>
</electric_engine>
