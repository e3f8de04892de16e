<?xml version="1.0"?>
<!-- Inner-loop autopilots of the uav20: they make the 6-DOF airframe follow the paper's
     point-mass controls (n, phi, T) of model (4). They run inside JSBSim at the FDM rate.

     Interface (set from Python):
       ap/engage          0 or 1   1 = autopilot flies (surfaces and throttle); 0 = surface
                                   commands held at 0 and integrators reset (trim with 0)
       ap/ng-cmd          [g]      load factor normal to the velocity, clipped to -1.5 .. 2
       ap/bank-cmd-rad    [rad]    bank about the (air-relative) velocity, clipped to +-80 deg
       ap/thrust-cmd-n    [N]      thrust, clipped to 0 .. 125 N
     Computed (read from Python):
       ap/ng-achieved        (L + T sin(alpha)) / (m g): every non-gravitational force
                             normal to the velocity in the symmetric plane (aero + thrust),
                             i.e. what turns the flight path in (4). L alone would leave the
                             part of the weight carried by the body-axis thrust untracked.
       ap/ng-measured        ap/ng-achieved as the autopilot measures it (plus sensor noise)
       ap/bank-measured-rad  wind-axis bank mu (rotation about the air-relative velocity),
                             the phi of (4), so the guidance's inverse map (6) and the
                             airframe agree on where the lift points, computed from the
                             measured attitude and air data. The Euler roll angle differs
                             from it when gamma != 0 or beta != 0. (The true mu is computed
                             in Python, autopilot.py, from the same formula.)
       ap/thrust-achieved-n  engine thrust after the spool lag (along the body x axis).

     Sensors (set from Python, autopilot.py): every quantity the loops feed back is read
     through ap/sensed/* = true value + bias + sigma x N(0, 1), a fresh Gaussian draw at every
     JSBSim step from the FDM's generator (<random/>, seeded by simulation/randomseed). A
     <sensor> component would draw the same way, but its noise amplitude is a constant of this
     file, and a scenario sets the sigmas per run. With every sigma and bias at 0 (the default)
     the sensed values are the true ones to the bit.
       ap/sensor/attitude-sigma-rad, ap/sensor/phi-bias-rad, ap/sensor/theta-bias-rad
                                   roll and pitch (AHRS: white noise + a level error)
       ap/sensor/rate-sigma-rps    body rates p, q, r (gyros)
       ap/sensor/airdata-sigma-rad alpha and beta (vanes)
       ap/sensor/airspeed-sigma-fps true airspeed (pitot); the gain schedule's qbar follows it
       ap/sensor/ng-sigma          load factor estimate from the accelerometers [g]
     The aileron-rudder interconnect's C_L schedule uses the aerodynamic model's C_L: it only
     sets a gain, nothing is fed back through it.

     Contract with the FCS in uav20.xml:
       ap/elevator-cmd-norm  [-1, 1]  added to pilot + trim pitch command; +1 = nose down
       ap/aileron-cmd-norm   [-1, 1]  added to pilot + trim roll command;  +1 = roll right
       ap/rudder-cmd-norm    [-1, 1]  added to pilot + trim yaw command;   +1 = nose left
       ap/throttle-cmd-norm  [0, 1]   replaces the pilot/trim throttle while ap/engage = 1

     Bumpless engagement: JSBSim's trim leaves the trimmed surface positions in the trim
     commands and the autopilot adds increments to them. With ng-cmd = trimmed n,
     bank-cmd = trimmed bank and thrust-cmd = trimmed thrust, every increment is zero at the
     moment of engagement: the feed-forward references are latched while disengaged, the
     PID inputs are zero while disengaged, and the pitch and yaw rate references are the
     steady-turn rates, so a trimmed turn also engages without a jump.

     Gains are scheduled on dynamic pressure: the surface moments scale with qbar, so each
     surface gain is multiplied by ap/qbar-ratio = qbar_ref / qbar (qbar_ref = 38.4 psf,
     55 m/s at 80 m) and the loop gains stay the same over 40..70 m/s. The gains are
     properties (ap/gain/*) so they can be retuned without editing this file.
-->
<system name="uav20-autopilot">
  <property value="0">ap/engage</property>
  <property value="1">ap/ng-cmd</property>
  <property value="0">ap/bank-cmd-rad</property>
  <property value="0">ap/thrust-cmd-n</property>
  <property value="0">ap/sensor/attitude-sigma-rad</property>
  <property value="0">ap/sensor/phi-bias-rad</property>
  <property value="0">ap/sensor/theta-bias-rad</property>
  <property value="0">ap/sensor/rate-sigma-rps</property>
  <property value="0">ap/sensor/airdata-sigma-rad</property>
  <property value="0">ap/sensor/airspeed-sigma-fps</property>
  <property value="0">ap/sensor/ng-sigma</property>

  <!-- elevator feed-forward, normalised per g at qbar_ref (negative: nose up for more g):
       the elevator change per g of a pull-up, 0.95 deg/g at 55 m/s (trimmed turns need
       1.17 deg/g because of their larger pitch rate; the PI supplies the difference) -->
  <property value="-0.038">ap/gain/ng-ff</property>
  <property value="30">ap/gain/ng-model-length-ft</property>
  <property value="-0.03">ap/gain/ng-kp</property>
  <property value="-0.3">ap/gain/ng-ki</property>
  <property value="0.03">ap/gain/pitch-damp</property>   <!-- norm per rad/s -->
  <property value="4.0">ap/gain/bank-kp</property>        <!-- roll-rate cmd per rad of error, 1/s -->
  <property value="2.6">ap/gain/roll-rate-max</property>  <!-- rad/s (150 deg/s) -->
  <property value="26.3">ap/gain/roll-ff-length-ft</property>
  <property value="0.15">ap/gain/roll-kp</property>       <!-- aileron norm per rad/s -->
  <property value="1.0">ap/gain/bank-ki</property>        <!-- aileron norm per rad s -->
  <property value="0.05">ap/gain/bank-integ-window</property>  <!-- rad -->
  <property value="0.3">ap/gain/yaw-damp</property>       <!-- rudder norm per rad/s -->
  <property value="-18.5">ap/gain/yaw-ff-length-ft</property>
  <property value="-1.0">ap/gain/beta-kp</property>       <!-- rudder norm per rad -->
  <property value="-4.0">ap/gain/beta-ki</property>       <!-- rudder norm per rad s -->
  <property value="-0.93">ap/gain/ari</property>          <!-- rudder per aileron per C_L -->

  <channel name="ap-sensors">
    <fcs_function name="ap/sensed/phi-rad"><function><sum><property>attitude/phi-rad</property><property>ap/sensor/phi-bias-rad</property><product><property>ap/sensor/attitude-sigma-rad</property><random/></product></sum></function></fcs_function>
    <fcs_function name="ap/sensed/theta-rad"><function><sum><property>attitude/theta-rad</property><property>ap/sensor/theta-bias-rad</property><product><property>ap/sensor/attitude-sigma-rad</property><random/></product></sum></function></fcs_function>
    <fcs_function name="ap/sensed/p-rad_sec"><function><sum><property>velocities/p-rad_sec</property><product><property>ap/sensor/rate-sigma-rps</property><random/></product></sum></function></fcs_function>
    <fcs_function name="ap/sensed/q-rad_sec"><function><sum><property>velocities/q-rad_sec</property><product><property>ap/sensor/rate-sigma-rps</property><random/></product></sum></function></fcs_function>
    <fcs_function name="ap/sensed/r-rad_sec"><function><sum><property>velocities/r-rad_sec</property><product><property>ap/sensor/rate-sigma-rps</property><random/></product></sum></function></fcs_function>
    <fcs_function name="ap/sensed/alpha-rad"><function><sum><property>aero/alpha-rad</property><product><property>ap/sensor/airdata-sigma-rad</property><random/></product></sum></function></fcs_function>
    <fcs_function name="ap/sensed/beta-rad"><function><sum><property>aero/beta-rad</property><product><property>ap/sensor/airdata-sigma-rad</property><random/></product></sum></function></fcs_function>
    <fcs_function name="ap/sensed/vt-fps"><function><sum><property>velocities/vt-fps</property><product><property>ap/sensor/airspeed-sigma-fps</property><random/></product></sum></function></fcs_function>
    <!-- the pitot measures qbar; the sensed airspeed is derived from it -->
    <fcs_function name="ap/sensed/qbar-psf">
      <function>
        <product>
          <property>aero/qbar-psf</property>
          <pow>
            <quotient>
              <property>ap/sensed/vt-fps</property>
              <max><property>velocities/vt-fps</property><value>1.0</value></max>
            </quotient>
            <value>2</value>
          </pow>
        </product>
      </function>
    </fcs_function>
  </channel>

  <channel name="ap-air-data">
    <!-- 1 when engaged. The PID inputs are multiplied by it: JSBSim's PID integrates with
         Adams-Bashforth (1.5 x_k - 0.5 x_k-1), so a non-zero input left over from the
         disengaged frames would kick the integrators at engagement. -->
    <fcs_function name="ap/engaged">
      <function><ge><property>ap/engage</property><value>0.5</value></ge></function>
    </fcs_function>
    <fcs_function name="ap/qbar-ratio">
      <function>
        <quotient>
          <value>38.4</value>
          <max><property>ap/sensed/qbar-psf</property><value>8.0</value></max>
        </quotient>
      </function>
    </fcs_function>

    <fcs_function name="ap/g-over-v">
      <function>
        <quotient>
          <property>accelerations/gravity-ft_sec2</property>
          <max><property>ap/sensed/vt-fps</property><value>30.0</value></max>
        </quotient>
      </function>
    </fcs_function>

    <fcs_function name="ap/ng-achieved">
      <function>
        <quotient>
          <sum>
            <property>forces/fwz-aero-lbs</property>
            <product>
              <property>propulsion/engine/thrust-lbs</property>
              <sin><property>aero/alpha-rad</property></sin>
            </product>
          </sum>
          <product>
            <property>inertia/mass-slugs</property>
            <property>accelerations/gravity-ft_sec2</property>
          </product>
        </quotient>
      </function>
    </fcs_function>

    <fcs_function name="ap/ng-measured">
      <function>
        <sum>
          <property>ap/ng-achieved</property>
          <product><property>ap/sensor/ng-sigma</property><random/></product>
        </sum>
      </function>
    </fcs_function>

    <!-- Down unit vector in wind axes = (-sin gamma, sin mu cos gamma, cos mu cos gamma),
         obtained from the body-axis one by the alpha, beta rotation. -->
    <fcs_function name="ap/sin-mu-cos-gamma">
      <function>
        <sum>
          <product>
            <cos><property>ap/sensed/alpha-rad</property></cos>
            <sin><property>ap/sensed/beta-rad</property></sin>
            <sin><property>ap/sensed/theta-rad</property></sin>
          </product>
          <product>
            <cos><property>ap/sensed/beta-rad</property></cos>
            <sin><property>ap/sensed/phi-rad</property></sin>
            <cos><property>ap/sensed/theta-rad</property></cos>
          </product>
          <product>
            <value>-1</value>
            <sin><property>ap/sensed/alpha-rad</property></sin>
            <sin><property>ap/sensed/beta-rad</property></sin>
            <cos><property>ap/sensed/phi-rad</property></cos>
            <cos><property>ap/sensed/theta-rad</property></cos>
          </product>
        </sum>
      </function>
    </fcs_function>
    <fcs_function name="ap/cos-mu-cos-gamma">
      <function>
        <sum>
          <product>
            <sin><property>ap/sensed/alpha-rad</property></sin>
            <sin><property>ap/sensed/theta-rad</property></sin>
          </product>
          <product>
            <cos><property>ap/sensed/alpha-rad</property></cos>
            <cos><property>ap/sensed/phi-rad</property></cos>
            <cos><property>ap/sensed/theta-rad</property></cos>
          </product>
        </sum>
      </function>
    </fcs_function>
    <fcs_function name="ap/bank-measured-rad">
      <function>
        <atan2>
          <property>ap/sin-mu-cos-gamma</property>
          <property>ap/cos-mu-cos-gamma</property>
        </atan2>
      </function>
    </fcs_function>

    <pure_gain name="ap/thrust-achieved-n">
      <input>propulsion/engine/thrust-lbs</input>
      <gain>4.4482216152605</gain>
    </pure_gain>

    <!-- Stability-axis roll rate: rolling about the velocity rather than the body x axis. -->
    <fcs_function name="ap/roll-rate-stab">
      <function>
        <sum>
          <product>
            <property>ap/sensed/p-rad_sec</property>
            <cos><property>ap/sensed/alpha-rad</property></cos>
          </product>
          <product>
            <property>ap/sensed/r-rad_sec</property>
            <sin><property>ap/sensed/alpha-rad</property></sin>
          </product>
        </sum>
      </function>
    </fcs_function>

    <!-- The paper's control limits (Section V). -->
    <pure_gain name="ap/ng-cmd-lim">
      <input>ap/ng-cmd</input>
      <gain>1</gain>
      <clipto><min>-1.5</min><max>2.0</max></clipto>
    </pure_gain>
    <pure_gain name="ap/bank-cmd-lim">
      <input>ap/bank-cmd-rad</input>
      <gain>1</gain>
      <clipto><min>-1.39626</min><max>1.39626</max></clipto>
    </pure_gain>
    <pure_gain name="ap/thrust-cmd-lim">
      <input>ap/thrust-cmd-n</input>
      <gain>1</gain>
      <clipto><min>0</min><max>125</max></clipto>
    </pure_gain>
  </channel>

  <!-- g-load: feed-forward (elevator per g from trim) + PI on the load-factor error + pitch
       damping on q - q_ref, q_ref = (g/V)(n_cmd - cos gamma cos mu), the body pitch rate of
       the commanded steady manoeuvre (so the damper does not fight turns or pull-ups). -->
  <channel name="ap-pitch">
    <!-- Reference model: the load factor the feed-forward alone is expected to give, a lag
         with the airframe's short-period + servo response time (tau = 30 ft / V: 0.23 s at
         40 m/s, 0.13 s at 70 m/s). The PI acts on the departure from it, so it does not wind
         up while the airframe is still following an ordinary step (which would add
         overshoot). While disengaged it follows the achieved load factor, so it starts at
         the trimmed value. -->
    <switch name="ap/ng-model-input">
      <default value="ap/ng-measured"/>
      <test value="ap/ng-cmd-lim">ap/engage GE 0.5</test>
    </switch>
    <fcs_function name="ap/ng-model-bandwidth">
      <function>
        <quotient>
          <property>ap/sensed/vt-fps</property>
          <property>ap/gain/ng-model-length-ft</property>
        </quotient>
      </function>
    </fcs_function>
    <lag_filter name="ap/ng-model">
      <input>ap/ng-model-input</input>
      <c1>ap/ng-model-bandwidth</c1>
    </lag_filter>
    <fcs_function name="ap/ng-error">
      <function>
        <product>
          <property>ap/engaged</property>
          <difference><property>ap/ng-model</property><property>ap/ng-measured</property></difference>
        </product>
      </function>
    </fcs_function>

    <fcs_function name="ap/ng-kp-sched">
      <function><product><property>ap/gain/ng-kp</property><property>ap/qbar-ratio</property></product></function>
    </fcs_function>
    <fcs_function name="ap/ng-ki-sched">
      <function><product><property>ap/gain/ng-ki</property><property>ap/qbar-ratio</property></product></function>
    </fcs_function>

    <!-- Anti-windup: reset while disengaged, hold while the elevator is saturated in the
         direction the error would push it (integral term is -error: nose up for more g). -->
    <fcs_function name="ap/ng-integ-trigger">
      <function>
        <ifthen>
          <lt><property>ap/engage</property><value>0.5</value></lt>
          <value>-1</value>
          <or>
            <and>
              <le><property>fcs/pitch-cmd-sum</property><value>-0.98</value></le>
              <gt><property>ap/ng-error</property><value>0</value></gt>
            </and>
            <and>
              <ge><property>fcs/pitch-cmd-sum</property><value>0.98</value></ge>
              <lt><property>ap/ng-error</property><value>0</value></lt>
            </and>
          </or>
        </ifthen>
      </function>
    </fcs_function>

    <pid name="ap/ng-pi">
      <input>ap/ng-error</input>
      <kp>ap/ng-kp-sched</kp>
      <ki>ap/ng-ki-sched</ki>
      <kd>0</kd>
      <trigger>ap/ng-integ-trigger</trigger>
    </pid>

    <!-- Feed-forward: the trim elevator is linear in n / qbar (pitching-moment balance with
         C_L = n W / (qbar S)), so the increment from the trimmed state is
         K (n_cmd qbar_ref/qbar - [n qbar_ref/qbar at engagement]); this also follows the speed
         changes a sustained pull-up or push-over causes. The reference is latched while
         disengaged, so the increment is zero at engagement. -->
    <fcs_function name="ap/ng-ff-cmd">
      <function>
        <product><property>ap/ng-cmd-lim</property><property>ap/qbar-ratio</property></product>
      </function>
    </fcs_function>
    <fcs_function name="ap/ng-ff-now">
      <function>
        <product><property>ap/ng-measured</property><property>ap/qbar-ratio</property></product>
      </function>
    </fcs_function>
    <switch name="ap/ng-ff-ref">
      <default value="ap/ng-ff-ref"/>
      <test value="ap/ng-ff-now">ap/engage LT 0.5</test>
    </switch>
    <fcs_function name="ap/ng-ff">
      <function>
        <product>
          <property>ap/gain/ng-ff</property>
          <difference>
            <property>ap/ng-ff-cmd</property>
            <property>ap/ng-ff-ref</property>
          </difference>
        </product>
      </function>
    </fcs_function>

    <fcs_function name="ap/pitch-rate-ref">
      <function>
        <product>
          <property>ap/g-over-v</property>
          <difference>
            <property>ap/ng-measured</property>
            <property>ap/cos-mu-cos-gamma</property>
          </difference>
        </product>
      </function>
    </fcs_function>
    <fcs_function name="ap/pitch-damp">
      <function>
        <product>
          <property>ap/gain/pitch-damp</property>
          <property>ap/qbar-ratio</property>
          <difference>
            <property>ap/sensed/q-rad_sec</property>
            <property>ap/pitch-rate-ref</property>
          </difference>
        </product>
      </function>
    </fcs_function>

    <summer name="ap/elevator-sum">
      <input>ap/ng-ff</input>
      <input>ap/ng-pi</input>
      <input>ap/pitch-damp</input>
      <clipto><min>-1</min><max>1</max></clipto>
    </summer>
    <switch name="ap/elevator-switch">
      <default value="0"/>
      <test value="ap/elevator-sum">ap/engage GE 0.5</test>
      <output>ap/elevator-cmd-norm</output>
    </switch>
  </channel>

  <!-- bank: the error in mu sets a stability-axis roll-rate command (limited); the aileron
       follows it proportionally, plus an integral of the bank error for the steady aileron
       a turn needs. -->
  <channel name="ap-roll">
    <fcs_function name="ap/bank-error">
      <function>
        <product>
          <property>ap/engaged</property>
          <difference><property>ap/bank-cmd-lim</property><property>ap/bank-measured-rad</property></difference>
        </product>
      </function>
    </fcs_function>
    <fcs_function name="ap/roll-rate-cmd">
      <function>
        <product><property>ap/gain/bank-kp</property><property>ap/bank-error</property></product>
      </function>
    </fcs_function>
    <fcs_function name="ap/roll-rate-cmd-lim">
      <function>
        <max>
          <min><property>ap/roll-rate-cmd</property><property>ap/gain/roll-rate-max</property></min>
          <product><value>-1</value><property>ap/gain/roll-rate-max</property></product>
        </max>
      </function>
    </fcs_function>
    <fcs_function name="ap/roll-rate-term">
      <function>
        <product>
          <property>ap/gain/roll-kp</property>
          <property>ap/qbar-ratio</property>
          <difference>
            <property>ap/roll-rate-cmd-lim</property>
            <property>ap/roll-rate-stab</property>
          </difference>
        </product>
      </function>
    </fcs_function>

    <!-- Roll-rate feed-forward: the aileron that balances the roll damping at the commanded
         rate, (C_l_p / C_l_da)(b / 2V) p / 20 deg = 26.3 ft / V per rad/s (uav20.xml
         derivatives), so the proportional term only corrects the remainder. -->
    <fcs_function name="ap/roll-rate-ff">
      <function>
        <quotient>
          <product>
            <property>ap/gain/roll-ff-length-ft</property>
            <property>ap/roll-rate-cmd-lim</property>
          </product>
          <max><property>ap/sensed/vt-fps</property><value>30.0</value></max>
        </quotient>
      </function>
    </fcs_function>

    <fcs_function name="ap/bank-ki-sched">
      <function><product><property>ap/gain/bank-ki</property><property>ap/qbar-ratio</property></product></function>
    </fcs_function>
    <!-- Integrate only near the target (a large bank step is flown by the rate loop) and
         not while the aileron is saturated in the error's direction. -->
    <fcs_function name="ap/bank-integ-trigger">
      <function>
        <ifthen>
          <lt><property>ap/engage</property><value>0.5</value></lt>
          <value>-1</value>
          <or>
            <gt><abs><property>ap/bank-error</property></abs><property>ap/gain/bank-integ-window</property></gt>
            <and>
              <ge><property>fcs/roll-cmd-sum</property><value>0.98</value></ge>
              <gt><property>ap/bank-error</property><value>0</value></gt>
            </and>
            <and>
              <le><property>fcs/roll-cmd-sum</property><value>-0.98</value></le>
              <lt><property>ap/bank-error</property><value>0</value></lt>
            </and>
          </or>
        </ifthen>
      </function>
    </fcs_function>
    <pid name="ap/bank-i">
      <input>ap/bank-error</input>
      <kp>0</kp>
      <ki>ap/bank-ki-sched</ki>
      <kd>0</kd>
      <trigger>ap/bank-integ-trigger</trigger>
    </pid>

    <summer name="ap/aileron-sum">
      <input>ap/roll-rate-ff</input>
      <input>ap/roll-rate-term</input>
      <input>ap/bank-i</input>
      <clipto><min>-1</min><max>1</max></clipto>
    </summer>
    <switch name="ap/aileron-switch">
      <default value="0"/>
      <test value="ap/aileron-sum">ap/engage GE 0.5</test>
      <output>ap/aileron-cmd-norm</output>
    </switch>
  </channel>

  <!-- coordination: yaw damper on r - r_ref (r_ref: the body yaw rate of a coordinated turn,
       (g/V) n sin(mu) cos(phi), plus p tan(alpha) for rolling about the velocity), PI on
       sideslip, and an aileron-rudder interconnect cancelling the adverse yaw
       (C_n_da = -0.059 C_L against C_n_dr = -0.0507: rudder = -0.93 C_L aileron, normalised). -->
  <channel name="ap-yaw">
    <fcs_function name="ap/yaw-rate-ref">
      <function>
        <sum>
          <product>
            <property>ap/g-over-v</property>
            <property>ap/ng-measured</property>
            <sin><property>ap/bank-measured-rad</property></sin>
            <cos><property>ap/sensed/phi-rad</property></cos>
          </product>
          <product>
            <property>ap/sensed/p-rad_sec</property>
            <tan><property>ap/sensed/alpha-rad</property></tan>
          </product>
        </sum>
      </function>
    </fcs_function>
    <fcs_function name="ap/yaw-damp">
      <function>
        <product>
          <property>ap/gain/yaw-damp</property>
          <property>ap/qbar-ratio</property>
          <difference>
            <property>ap/sensed/r-rad_sec</property>
            <property>ap/yaw-rate-ref</property>
          </difference>
        </product>
      </function>
    </fcs_function>

    <!-- Feed-forward of the steady-turn rudder: balances the yaw damping at the reference
         yaw rate, -(C_n_r / C_n_dr)(b / 2V) r / 25 deg = -18.5 ft / V per rad/s, so the
         sideslip integrator does not have to find it (it matches the trimmed turns). As the
         trim rudder already holds a trimmed turn, it acts on the change since engagement
         (reference latched while disengaged). -->
    <fcs_function name="ap/yaw-rate-ff-now">
      <function>
        <quotient>
          <product>
            <property>ap/gain/yaw-ff-length-ft</property>
            <property>ap/yaw-rate-ref</property>
          </product>
          <max><property>ap/sensed/vt-fps</property><value>30.0</value></max>
        </quotient>
      </function>
    </fcs_function>
    <switch name="ap/yaw-rate-ff-ref">
      <default value="ap/yaw-rate-ff-ref"/>
      <test value="ap/yaw-rate-ff-now">ap/engage LT 0.5</test>
    </switch>
    <summer name="ap/yaw-rate-ff">
      <input>ap/yaw-rate-ff-now</input>
      <input>-ap/yaw-rate-ff-ref</input>
    </summer>

    <fcs_function name="ap/beta-kp-sched">
      <function><product><property>ap/gain/beta-kp</property><property>ap/qbar-ratio</property></product></function>
    </fcs_function>
    <fcs_function name="ap/beta-ki-sched">
      <function><product><property>ap/gain/beta-ki</property><property>ap/qbar-ratio</property></product></function>
    </fcs_function>
    <fcs_function name="ap/beta-integ-trigger">
      <function>
        <ifthen>
          <lt><property>ap/engage</property><value>0.5</value></lt>
          <value>-1</value>
          <or>
            <and>
              <ge><property>fcs/yaw-cmd-sum</property><value>0.98</value></ge>
              <lt><property>ap/sensed/beta-rad</property><value>0</value></lt>
            </and>
            <and>
              <le><property>fcs/yaw-cmd-sum</property><value>-0.98</value></le>
              <gt><property>ap/sensed/beta-rad</property><value>0</value></gt>
            </and>
          </or>
        </ifthen>
      </function>
    </fcs_function>
    <fcs_function name="ap/beta-input">
      <function><product><property>ap/engaged</property><property>ap/sensed/beta-rad</property></product></function>
    </fcs_function>
    <pid name="ap/beta-pi">
      <input>ap/beta-input</input>
      <kp>ap/beta-kp-sched</kp>
      <ki>ap/beta-ki-sched</ki>
      <kd>0</kd>
      <trigger>ap/beta-integ-trigger</trigger>
    </pid>

    <fcs_function name="ap/ari">
      <function>
        <product>
          <property>ap/gain/ari</property>
          <property>aero/function/CL</property>
          <property>ap/aileron-cmd-norm</property>
        </product>
      </function>
    </fcs_function>

    <summer name="ap/rudder-sum">
      <input>ap/yaw-rate-ff</input>
      <input>ap/yaw-damp</input>
      <input>ap/beta-pi</input>
      <input>ap/ari</input>
      <clipto><min>-1</min><max>1</max></clipto>
    </summer>
    <switch name="ap/rudder-switch">
      <default value="0"/>
      <test value="ap/rudder-sum">ap/engage GE 0.5</test>
      <output>ap/rudder-cmd-norm</output>
    </switch>
  </channel>

  <!-- thrust: open loop through the engine's map (thrust = 125 N x throttle, motor.xml);
       the 0.3 s spool lag of the FCS throttle actuator stays in the response. -->
  <channel name="ap-throttle">
    <pure_gain name="ap/throttle-from-thrust">
      <input>ap/thrust-cmd-lim</input>
      <gain>0.008</gain> <!-- 1/125 N -->
      <clipto><min>0</min><max>1</max></clipto>
      <output>ap/throttle-cmd-norm</output>
    </pure_gain>
  </channel>
</system>
