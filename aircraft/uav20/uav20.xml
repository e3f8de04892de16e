<?xml version="1.0"?>
<fdm_config name="uav20" version="2.0" release="ALPHA">
  <fileheader>
    <author>uavform</author>
    <filecreationdate>2024-01-01</filecreationdate>
    <version>1</version>
    <description>
      20 kg electric fixed-wing UAV (tractor motor, high wing, conventional tail) built
      around the airframe constants of Wang and Xin (2013): m = 20 kg, S = 1.37 m2,
      C_D = 0.02 + 0.1 C_L^2, thrust at most 125 N.
    </description>
    <reference refID="E" author="B. Etkin, L. D. Reid" title="Dynamics of Flight: Stability and Control, 3rd ed." date="1996"/>
    <reference refID="N" author="R. C. Nelson" title="Flight Stability and Automatic Control, 2nd ed." date="1998"/>
    <reference refID="R" author="D. P. Raymer" title="Aircraft Design: A Conceptual Approach" date="2012"/>
    <reference refID="BM" author="R. W. Beard, T. W. McLain" title="Small Unmanned Aircraft: Theory and Practice" date="2012"/>
    <note>
      Units: every dimensional value below carries an SI unit attribute; JSBSim converts.
      Frames: structural x aft from the nose, y right, z up (z = 0 on the fuselage axis).
      Sign conventions of the surfaces (as Beard and McLain): positive elevator = trailing
      edge down (nose-down moment); positive aileron = left aileron down / right aileron up
      (rolls right); positive rudder = trailing edge left (nose-left moment).
      Numbers in the comments were computed with the formulas quoted; the mass and
      inertia build-up is reproduced by  python -m uavform.airframe_report.
    </note>
  </fileheader>

  <!--
    PLANET: a non-rotating sphere (WGS84 equatorial radius) without J2, its GM set so that
    g = 9.81 m/s2 at 80 m: the paper's flat-earth, g = 9.81 assumptions. With JSBSim's
    default rotating WGS84 Earth the centrifugal term alone lightens the aircraft by 0.35 %
    at the equator, a difference between the point-mass and 6-DOF levels that has nothing
    to do with the airframe. GM = g (R + 80 m)^2.
  -->
  <planet name="paper-earth">
    <radius unit="FT"> 20925646.32546 </radius>
    <rotation_rate unit="RAD/SEC"> 0.0 </rotation_rate>
    <GM unit="FT3/SEC2"> 1.4093625e+16 </GM>
    <J2> 0.0 </J2>
  </planet>

  <!--
    GEOMETRY
    Wing: rectangular, S = 1.37 m2 (paper), b = 2.40 m, c = S/b = 0.5708 m, AR = 4.20,
      leading edge at x = 0.55 m. The paper's k = 0.1 = 1/(pi e AR) gives e = 0.76 at this
      AR: the planform alone has e = 0.97 (lifting line), the rest is fuselage, motor and
      lift-dependent profile drag; a low AR keeps e plausible for the paper's large k.
    Horizontal tail: V_H = S_h l_h /(S c) = 0.50 with l_h = 1.20 m from the wing ac
      (Raymer table 6.4: 0.50 for homebuilts/sailplanes, 0.4-0.6 for small UAVs):
      S_h = 0.3259 m2, AR_h = 4 (b_h = 1.142 m, c_h = 0.285 m), ac at x = 1.893 m,
      arm from the CG l_t = 1.172 m.
    Vertical tail: V_V = S_v l_v /(S b) = 0.05 with l_v = 1.20 m from the wing ac:
      S_v = 0.137 m2, AR_v = 1.5 (h_v = 0.453 m, c_v = 0.302 m), arm from the CG 1.172 m,
      ac 0.243 m above the CG.
    Fuselage: 2.0 m long, 0.22 m diameter.

    NEUTRAL POINT and STATIC MARGIN
      a_w = 3.853/rad (Helmbold, AR 4.20, airfoil efficiency 0.95); lifting line gives 3.95
      a_h = 3.773/rad (Helmbold, AR 4); downwash de/da = 2 a_w/(pi AR) = 0.583;
      tail efficiency eta_h = 0.9
      C_L_alpha = a_w + eta_h (S_h/S) a_h (1 - de/da) = 4.189/rad
      fuselage Cm_alpha = +K_f w_f^2 L_f /(c S) (Raymer eq. 16.25, K_f = 0.012/deg) = +0.085/rad
      h_n = [a_w h_ac + eta_h (S_h/S) a_h (1 - de/da) (x_ac,h - x_le)/c - Cm_alpha,f] / C_L_alpha
          = 0.399 c  ->  x_np = 0.7775 m
      CG at 0.299 c (x = 0.7204 m): static margin 10 % MAC (battery position sets it).
    CG, aerodynamic reference point and thrust line coincide in x-z at the CG height, so
    thrust makes no pitching moment and every derivative below is about the CG.
  -->
  <metrics>
    <wingarea unit="M2"> 1.37 </wingarea>
    <wingspan unit="M"> 2.40 </wingspan>
    <chord unit="M"> 0.5708 </chord>
    <htailarea unit="M2"> 0.3259 </htailarea>
    <htailarm unit="M"> 1.172 </htailarm>
    <vtailarea unit="M2"> 0.1370 </vtailarea>
    <vtailarm unit="M"> 1.172 </vtailarm>
    <location name="AERORP" unit="M">
      <x> 0.7204 </x>
      <y> 0.0 </y>
      <z> 0.0109 </z>
    </location>
    <location name="EYEPOINT" unit="M">
      <x> 0.30 </x>
      <y> 0.0 </y>
      <z> -0.05 </z>
    </location>
    <location name="VRP" unit="M">
      <x> 0.0 </x>
      <y> 0.0 </y>
      <z> 0.0 </z>
    </location>
  </metrics>

  <!--
    MASS: 20 kg, constant (battery-electric: nothing is burnt). Component build-up about
    the CG, body axes (kg m2); components as point masses plus their own inertia (wing
    and tails as thin plates, fuselage as a solid cylinder, the rest as boxes):
      component        m [kg]  x [m]   z [m]    Ixx     Iyy     Izz     Ixz
      wing              3.20   0.778   0.100   1.5614  0.1230  1.6336  0.0165
      fuselage          3.60   0.850   0.000   0.0222  1.2718  1.2713 -0.0051
      horizontal tail   0.45   1.936   0.050   0.0496  0.6682  0.7164  0.0214
      vertical tail     0.35   1.923   0.240   0.0244  0.5332  0.5088  0.0966
      motor+prop+ESC    1.60   0.060   0.000   0.0029  0.7007  0.7005  0.0116
      payload (gimbal)  3.00   0.300  -0.050   0.0311  0.5614  0.5502  0.0768
      avionics+servos   1.40   0.950   0.000   0.0026  0.0852  0.0860 -0.0035
      recovery chute    1.00   1.100   0.050   0.0039  0.1501  0.1486  0.0148
      battery (LiPo)    5.40   0.720  -0.020   0.0145  0.0485  0.0470  0.0001
      total            20.00   0.7204  0.0109  1.713   4.142   5.662   0.229
    Ixz = sum m dx dz (positive: the fin sits aft and above the CG); JSBSim's ixz takes
    this positive-integral convention. Radii of gyration 2k_x/b = 0.24, 2k_y/L = 0.46,
    2k_z/((b+L)/2) = 0.48 (Roskam part V light aircraft: about 0.25, 0.35-0.4, 0.4-0.47).
  -->
  <mass_balance>
    <ixx unit="KG*M2"> 1.713 </ixx>
    <iyy unit="KG*M2"> 4.142 </iyy>
    <izz unit="KG*M2"> 5.662 </izz>
    <ixy unit="KG*M2"> 0.0 </ixy>
    <ixz unit="KG*M2"> 0.229 </ixz>
    <iyz unit="KG*M2"> 0.0 </iyz>
    <emptywt unit="KG"> 20.0 </emptywt>
    <location name="CG" unit="M">
      <x> 0.7204 </x>
      <y> 0.0 </y>
      <z> 0.0109 </z>
    </location>
  </mass_balance>

  <!-- No landing gear: catapult launch / parachute recovery. JSBSim needs the element. -->
  <ground_reactions/>

  <propulsion>
    <!-- Tractor motor on the nose, thrust along the body x axis through the CG height. -->
    <engine file="motor">
      <thruster file="direct">
        <location unit="M">
          <x> 0.0 </x>
          <y> 0.0 </y>
          <z> 0.0109 </z>
        </location>
        <orient unit="DEG">
          <roll> 0.0 </roll>
          <pitch> 0.0 </pitch>
          <yaw> 0.0 </yaw>
        </orient>
      </thruster>
    </engine>
  </propulsion>

  <!-- Inner-loop autopilots; the contract (ap/* properties) is documented in that file. -->
  <system file="autopilot"/>

  <!--
    FLIGHT CONTROL. Each surface: pilot + JSBSim trim + autopilot commands (normalised,
    summed and clipped to [-1, 1]), scaled to radians, then a servo: first-order lag with
    time constant 0.05 s (lag = 1/tau = 20 /s) and a 450 deg/s rate limit (a standard
    0.13 s/60 deg hobby servo), clipped to the mechanical limits. Throttle: the pilot/trim
    command, or ap/throttle-cmd-norm while ap/engage = 1, clipped to [0, 1] (idle floor 0),
    through a first-order lag of 0.3 s standing for motor + propeller spool-up.
    JSBSim bypasses the actuators during trim, so trimmed states have no servo transient.

    Autopilot contract (Systems/autopilot.xml provides these properties):
      ap/elevator-cmd-norm  [-1, 1]  added to pilot + trim pitch; +1 = 25 deg TE down (nose down)
      ap/aileron-cmd-norm   [-1, 1]  added to pilot + trim roll;  +1 = 20 deg, roll right
      ap/rudder-cmd-norm    [-1, 1]  added to pilot + trim yaw;   +1 = 25 deg TE left (nose left)
      ap/throttle-cmd-norm  [0, 1]   replaces the pilot/trim throttle while ap/engage = 1
      ap/engage             0 or 1   selects the throttle source; the surface increments are
                                     always summed, so a disengaged autopilot holds them at 0
    Surfaces sum because the autopilot works in increments about the trimmed deflections
    (bumpless engagement); the throttle is replaced because a thrust loop naturally
    commands an absolute throttle (T / 125 N). Trim with ap/engage = 0.
  -->
  <flight_control name="uav20-fcs">
    <channel name="pitch">
      <summer name="fcs/pitch-cmd-sum">
        <input>fcs/elevator-cmd-norm</input>
        <input>fcs/pitch-trim-cmd-norm</input>
        <input>ap/elevator-cmd-norm</input>
        <clipto><min>-1</min><max>1</max></clipto>
      </summer>
      <pure_gain name="fcs/elevator-cmd-rad">
        <input>fcs/pitch-cmd-sum</input>
        <gain>0.43633</gain> <!-- 25 deg -->
      </pure_gain>
      <actuator name="fcs/elevator-servo">
        <input>fcs/elevator-cmd-rad</input>
        <lag>20</lag>
        <rate_limit>7.854</rate_limit> <!-- 450 deg/s -->
        <clipto><min>-0.43633</min><max>0.43633</max></clipto>
        <output>fcs/elevator-pos-rad</output>
      </actuator>
    </channel>

    <channel name="roll">
      <summer name="fcs/roll-cmd-sum">
        <input>fcs/aileron-cmd-norm</input>
        <input>fcs/roll-trim-cmd-norm</input>
        <input>ap/aileron-cmd-norm</input>
        <clipto><min>-1</min><max>1</max></clipto>
      </summer>
      <pure_gain name="fcs/aileron-cmd-rad">
        <input>fcs/roll-cmd-sum</input>
        <gain>0.34907</gain> <!-- 20 deg -->
      </pure_gain>
      <actuator name="fcs/aileron-servo">
        <input>fcs/aileron-cmd-rad</input>
        <lag>20</lag>
        <rate_limit>7.854</rate_limit>
        <clipto><min>-0.34907</min><max>0.34907</max></clipto>
        <output>fcs/left-aileron-pos-rad</output>
      </actuator>
      <pure_gain name="fcs/right-aileron">
        <input>fcs/left-aileron-pos-rad</input>
        <gain>-1</gain>
        <output>fcs/right-aileron-pos-rad</output>
      </pure_gain>
    </channel>

    <channel name="yaw">
      <summer name="fcs/yaw-cmd-sum">
        <input>fcs/rudder-cmd-norm</input>
        <input>fcs/yaw-trim-cmd-norm</input>
        <input>ap/rudder-cmd-norm</input>
        <clipto><min>-1</min><max>1</max></clipto>
      </summer>
      <pure_gain name="fcs/rudder-cmd-rad">
        <input>fcs/yaw-cmd-sum</input>
        <gain>0.43633</gain> <!-- 25 deg -->
      </pure_gain>
      <actuator name="fcs/rudder-servo">
        <input>fcs/rudder-cmd-rad</input>
        <lag>20</lag>
        <rate_limit>7.854</rate_limit>
        <clipto><min>-0.43633</min><max>0.43633</max></clipto>
        <output>fcs/rudder-pos-rad</output>
      </actuator>
    </channel>

    <channel name="throttle">
      <switch name="fcs/throttle-select">
        <default value="fcs/throttle-cmd-norm"/>
        <test value="ap/throttle-cmd-norm">
          ap/engage GE 0.5
        </test>
      </switch>
      <actuator name="fcs/throttle-spool">
        <input>fcs/throttle-select</input>
        <lag>3.3333</lag> <!-- tau = 0.3 s -->
        <clipto><min>0</min><max>1</max></clipto>
        <output>fcs/throttle-pos-norm</output>
      </actuator>
    </channel>
  </flight_control>

  <!--
    AERODYNAMICS. Forces in wind axes, moments in body axes about the CG (= AERORP).
    Drag: the whole drag is one function of the total lift coefficient, the paper's polar
      C_D = C_D0 + k C_L^2,  C_D0 = 0.02, k = k_d k_n^2 = 0.1,
    with C_L the same total (alpha, pitch rate, alpha-dot and elevator terms) that makes
    the lift, so trimmed drag is exactly (66) with n = L/(m g): the elevator trim lift and
    the damping terms enter drag only through C_L. The only other drag is a post-stall
    increment that is zero inside the attached-flow range (-11..12 deg); sideslip adds no
    drag (coordinated flight keeps beta near zero). Both are deliberate, to keep the
    polar the airframe's one drag law.
  -->
  <aerodynamics>
    <!-- Trim searches alpha only on the attached-flow branch, so a condition that needs
         more than C_Lmax fails instead of trimming post-stall. -->
    <alphalimits unit="DEG">
      <min> -13 </min>
      <max> 14 </max>
    </alphalimits>
    <function name="aero/function/CL">
      <description>Total lift coefficient</description>
      <sum>
        <!-- C_L(alpha): C_L0 = 0.10 (airfoil zero-lift angle -2 deg, tail incidence), slope
             C_L_alpha = 4.189/rad (see NEUTRAL POINT) up to 12 deg; C_Lmax = 1.05 at 14 deg
             (Raymer fig. 12.10 trend for low-AR unswept wings), post-stall and flat-plate
             values beyond; negative stall at -13 deg. -->
        <table>
          <independentVar lookup="row">aero/alpha-rad</independentVar>
          <tableData>
            -1.5708   0.0000
            -1.0472  -0.6500
            -0.7854  -0.8500
            -0.5236  -0.7000
            -0.3491  -0.6000
            -0.2793  -0.7000
            -0.2269  -0.7600
            -0.1920  -0.7042
             0.2094   0.9773
             0.2443   1.0500
             0.2793   1.0000
             0.3491   0.8500
             0.5236   0.8000
             0.7854   0.8500
             1.0472   0.6500
             1.5708   0.0000
          </tableData>
        </table>
        <!-- C_L_q = 2 eta_h V_H a_h = 3.317 (Nelson 2.7; V_H about the CG = 0.488) -->
        <product>
          <property>aero/ci2vel</property>
          <property>velocities/q-aero-rad_sec</property>
          <value>3.317</value>
        </product>
        <!-- C_L_alphadot = 2 eta_h V_H a_h de/da = 1.935 (Nelson 2.7) -->
        <product>
          <property>aero/ci2vel</property>
          <property>aero/alphadot-rad_sec</property>
          <value>1.935</value>
        </product>
        <!-- C_L_de = eta_h (S_h/S) a_h tau_e = 0.444, tau_e = 0.55 for a 35 % chord
             elevator (Nelson fig. 2.21) -->
        <product>
          <property>fcs/elevator-pos-rad</property>
          <value>0.444</value>
        </product>
      </sum>
    </function>

    <function name="aero/function/CD">
      <description>Total drag coefficient: the paper's polar plus post-stall drag</description>
      <sum>
        <value>0.02</value>
        <product>
          <value>0.1</value>
          <property>aero/function/CL</property>
          <property>aero/function/CL</property>
        </product>
        <!-- separated-flow drag, zero in the attached range; rises to the flat-plate 1.2 -->
        <table>
          <independentVar lookup="row">aero/alpha-rad</independentVar>
          <tableData>
            -1.5708   1.2000
            -1.0472   1.0000
            -0.7854   0.7500
            -0.5236   0.3500
            -0.3491   0.1200
            -0.2793   0.0400
            -0.2269   0.0100
            -0.1920   0.0000
             0.2094   0.0000
             0.2443   0.0100
             0.2793   0.0400
             0.3491   0.1200
             0.5236   0.3500
             0.7854   0.7500
             1.0472   1.0000
             1.5708   1.2000
          </tableData>
        </table>
      </sum>
    </function>

    <axis name="DRAG">
      <function name="aero/force/drag">
        <description>Drag = qbar S C_D</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>aero/function/CD</property>
        </product>
      </function>
    </axis>

    <axis name="SIDE">
      <function name="aero/force/side">
        <description>Side force</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <sum>
            <!-- C_Y_beta = -0.263: fin -eta_v (S_v/S) a_v = -0.207 with a_v = 2.831/rad
                 (Helmbold at effective AR 1.55 x 1.5, end plate by fuselage and tailplane)
                 and eta_v (1 + ds/db) = 0.733 (Nelson eq. 2.73 empirical); fuselage
                 -2 S_0/S = -0.055 (Nelson) -->
            <product>
              <property>aero/beta-rad</property>
              <value>-0.263</value>
            </product>
            <!-- C_Y_p = 2 (z_v/b) C_Y_beta,v = -0.042 (Etkin, fin strip) -->
            <product>
              <property>aero/bi2vel</property>
              <property>velocities/p-aero-rad_sec</property>
              <value>-0.042</value>
            </product>
            <!-- C_Y_r = -2 (l_v/b) C_Y_beta,v = 0.203 (Etkin) -->
            <product>
              <property>aero/bi2vel</property>
              <property>velocities/r-aero-rad_sec</property>
              <value>0.203</value>
            </product>
            <!-- C_Y_dr = eta_v (S_v/S) a_v tau_r = 0.104, tau_r = 0.5 for a 40 % chord rudder -->
            <product>
              <property>fcs/rudder-pos-rad</property>
              <value>0.104</value>
            </product>
          </sum>
        </product>
      </function>
    </axis>

    <axis name="LIFT">
      <function name="aero/force/lift">
        <description>Lift = qbar S C_L</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>aero/function/CL</property>
        </product>
      </function>
    </axis>

    <axis name="ROLL">
      <function name="aero/moment/roll">
        <description>Rolling moment</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/bw-ft</property>
          <sum>
            <!-- C_l_beta = -0.090: wing dihedral 3 deg, -a_w Gamma/4 = -0.050 (strip
                 theory, rectangular wing); high wing -1.2 sqrt(AR) (z_w/b)(2 d_f/b) =
                 -0.019 (Raymer 16.52); fin C_Y_beta,v z_v/b = -0.021 -->
            <product>
              <property>aero/beta-rad</property>
              <value>-0.090</value>
            </product>
            <!-- C_l_p = -0.457: wing -0.428 (lifting line computed for this planform),
                 tailplane -0.023, fin -0.004 -->
            <product>
              <property>aero/bi2vel</property>
              <property>velocities/p-aero-rad_sec</property>
              <value>-0.457</value>
            </product>
            <!-- C_l_r = C_L/4 (wing, strip theory, rectangular) + 0.021 (fin,
                 -2 (z_v/b)(l_v/b) C_Y_beta,v) -->
            <product>
              <property>aero/bi2vel</property>
              <property>velocities/r-aero-rad_sec</property>
              <sum>
                <value>0.021</value>
                <product>
                  <value>0.25</value>
                  <property>aero/function/CL</property>
                </product>
              </sum>
            </product>
            <!-- C_l_da = 0.196: ailerons 50-95 % semispan, 25 % chord, tau_a = 0.45;
                 lifting line computed for this planform -->
            <product>
              <property>fcs/left-aileron-pos-rad</property>
              <value>0.196</value>
            </product>
            <!-- C_l_dr = (z_v/b) C_Y_dr = 0.0105 -->
            <product>
              <property>fcs/rudder-pos-rad</property>
              <value>0.0105</value>
            </product>
          </sum>
        </product>
      </function>
    </axis>

    <axis name="PITCH">
      <function name="aero/moment/pitch">
        <description>Pitching moment about the CG</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/cbarw-ft</property>
          <sum>
            <!-- C_m0 = 0.005: set by the tail incidence so that the elevator trims at
                 zero deflection for C_L = 0.15 (about 45 m/s) -->
            <value>0.005</value>
            <!-- C_m_alpha = -C_L_alpha x static margin = -4.189 x 0.10 = -0.419/rad in the
                 attached range, held beyond +-30 deg -->
            <table>
              <independentVar lookup="row">aero/alpha-rad</independentVar>
              <tableData>
                -0.5236   0.2194
                 0.5236  -0.2194
              </tableData>
            </table>
            <!-- C_m_q = -2 eta_h V_H a_h (l_t/c) x 1.1 = -7.494 (Nelson 2.7; +10 % for
                 wing and fuselage, Roskam part VI) -->
            <product>
              <property>aero/ci2vel</property>
              <property>velocities/q-aero-rad_sec</property>
              <value>-7.494</value>
            </product>
            <!-- C_m_alphadot = -2 eta_h V_H a_h de/da (l_t/c) = -3.974 (Nelson 2.7) -->
            <product>
              <property>aero/ci2vel</property>
              <property>aero/alphadot-rad_sec</property>
              <value>-3.974</value>
            </product>
            <!-- C_m_de = -eta_h V_H a_h tau_e = -0.912 (Nelson 2.7) -->
            <product>
              <property>fcs/elevator-pos-rad</property>
              <value>-0.912</value>
            </product>
          </sum>
        </product>
      </function>
    </axis>

    <axis name="YAW">
      <function name="aero/moment/yaw">
        <description>Yawing moment about the CG</description>
        <product>
          <property>aero/qbar-psf</property>
          <property>metrics/Sw-sqft</property>
          <property>metrics/bw-ft</property>
          <sum>
            <!-- C_n_beta = 0.077: fin eta_v V_V a_v = 0.101 (V_V about the CG = 0.0488);
                 fuselage -1.3 Vol_f/(S b) = -0.024 (Raymer 16.47 simplified) -->
            <product>
              <property>aero/beta-rad</property>
              <value>0.077</value>
            </product>
            <!-- C_n_p = -C_L/8 (wing, strip theory; the fin term vanishes at small alpha) -->
            <product>
              <property>aero/bi2vel</property>
              <property>velocities/p-aero-rad_sec</property>
              <property>aero/function/CL</property>
              <value>-0.125</value>
            </product>
            <!-- C_n_r = -2 eta_v V_V (l_v/b) a_v - 0.005 (wing profile drag) = -0.104 -->
            <product>
              <property>aero/bi2vel</property>
              <property>velocities/r-aero-rad_sec</property>
              <value>-0.104</value>
            </product>
            <!-- C_n_da = 2 K C_L C_l_da, K = -0.15 (Nelson/Perkins adverse yaw) = -0.059 C_L -->
            <product>
              <property>fcs/left-aileron-pos-rad</property>
              <property>aero/function/CL</property>
              <value>-0.059</value>
            </product>
            <!-- C_n_dr = -eta_v V_V a_v tau_r = -0.0507 -->
            <product>
              <property>fcs/rudder-pos-rad</property>
              <value>-0.0507</value>
            </product>
          </sum>
        </product>
      </function>
    </axis>
  </aerodynamics>
</fdm_config>
