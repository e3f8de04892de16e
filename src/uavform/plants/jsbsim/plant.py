"""The 6-DOF level: one JSBSim airframe per UAV (the scenario's ``airframe.jsbsim``, default the
uav20), flown by its inner-loop autopilots.

Common frame: every aircraft is placed relative to one origin (lat 0, lon 0) on the
airframe's planet, a non-rotating sphere (uav20.xml), and its position is mapped back to the
paper's local frame (x north, y east, h up) along the sphere with geocentric angles:
x = R lat_gc, y = R cos(lat_gc,0) lon, h = the altitude above the sea-level ground. (JSBSim's
"geodetic" latitude still uses the WGS84 flattening on a spherical planet, which would
stretch x by 0.7 %, so it is used only to hand JSBSim its initial latitude.) Over the
paper's 10 km the map's error is below (h/R) x 10 km ~ 0.1 m; the velocity is JSBSim's own
NED inertial velocity with h up.

Each UAV starts at its scenario state (speed, gamma, heading chi) trimmed in still air,
then the autopilots are engaged bumplessly and the wind is switched on (JSBSim resets the
wind in every trim iteration). Each guidance tick the plant sets the wind at each aircraft
(the full gust vector of ``wind.py``, at the aircraft's altitude) and the autopilot
commands (n, phi, T), and steps every aircraft at ``timing.jsbsim_rate_hz``. Optional
Dryden turbulence (MIL-F-8785C, JSBSim's own) is seeded per UAV from the run's seed, and so
is the autopilots' sensor noise when ``sensing`` is enabled (sensing.py).

Envelope monitoring at every JSBSim step: ground contact, stall (alpha beyond the lift
peak of the airframe's C_L table), overspeed, a non-finite state, loss of control (|phi|
or |theta| far beyond anything guidance commands). A tripped monitor ends the run.
"""

from __future__ import annotations

import math

import numpy as np

from uavform import streams
from uavform.plants.jsbsim.airframe import Airframe
from uavform.plants.jsbsim.autopilot import Autopilot, wind_axis_bank
from uavform.guidance.sensing import autopilot_sensor_noise
from uavform.plants.jsbsim.units import FT_TO_M, KT_TO_MPS, M_TO_FT
from uavform.plants.base import Command, Fault, PlantState

ORIGIN_LAT_RAD = 0.0
WGS84_E2 = 6.69437999014e-3  # JSBSim's default ellipsoid, used in its geodetic latitude

OVERSPEED_MPS = 90.0  # 1.2 x the top of the 35-75 m/s design envelope
LOSS_OF_CONTROL_PHI_RAD = math.radians(110.0)  # 30 deg past the 80 deg bank limit
LOSS_OF_CONTROL_THETA_RAD = math.radians(60.0)


def local_to_geodetic(p, radius_m: float) -> tuple[float, float]:
    """(x north, y east) m in the common frame -> JSBSim's (geodetic lat, lon) in degrees."""
    lat_gc = ORIGIN_LAT_RAD + p[0] / radius_m
    lat_gd = math.atan(math.tan(lat_gc) / (1.0 - WGS84_E2))
    return math.degrees(lat_gd), math.degrees(p[1] / (radius_m * math.cos(ORIGIN_LAT_RAD)))


class _Aircraft:
    """One UAV: its Airframe, Autopilot and the cached property nodes the plant reads."""

    def __init__(self, airframe: Airframe, autopilot: Autopilot):
        self.airframe = airframe
        self.autopilot = autopilot
        node = airframe.node
        self.run = airframe.fdm.run
        self.lat, self.lon = node("position/lat-gc-rad"), node("position/long-gc-rad")
        self.h = node("position/h-sl-ft")
        self.v_n, self.v_e, self.v_d = (node("velocities/v-north-fps"), node("velocities/v-east-fps"),
                                        node("velocities/v-down-fps"))
        self.alpha, self.beta = node("aero/alpha-rad"), node("aero/beta-rad")
        self.phi, self.theta = node("attitude/phi-rad"), node("attitude/theta-rad")
        self.vt = node("velocities/vt-fps")
        self.ng, self.thrust = node("ap/ng-achieved"), node("ap/thrust-achieved-n")
        self.wind_n, self.wind_e, self.wind_d = (node("atmosphere/wind-north-fps"), node("atmosphere/wind-east-fps"),
                                                 node("atmosphere/wind-down-fps"))


class JSBSimPlant:
    level = "jsbsim"
    extra_names = ("n_g_achieved", "phi_achieved", "thrust_achieved", "alpha", "beta", "theta",
                   "euler_phi", "airspeed_mps")

    def __init__(self, scenario, wind, seed: int):
        sc = scenario
        self.wind = wind
        self.uav_ids = [u.id for u in sc.uavs]
        self.dt = 1.0 / sc.timing.jsbsim_rate_hz
        self.aircraft: list[_Aircraft] = []
        folder = sc.airframe.folder()
        noise = autopilot_sensor_noise(sc.sensing, sc.n_uav, seed) if sc.sensing.enabled else None
        for i, uav in enumerate(sc.uavs):
            airframe = Airframe(dt=self.dt, airframe=folder)
            self.radius_m = airframe.get("inertial/sea-level-radius_ft") * FT_TO_M
            lat, lon = local_to_geodetic(uav.position_m, self.radius_m)
            airframe.trim(uav.speed_mps, uav.gamma_deg, 0.0, uav.position_m[2], uav.chi_deg, lat, lon)
            autopilot = Autopilot(airframe)
            autopilot.engage()
            if noise:  # after the engagement, which latches the true trimmed values
                autopilot.set_sensor_noise(noise[i])
            if sc.turbulence.w20_kt > 0:
                airframe.set("atmosphere/randomseed", float(streams.seed_sequence("dryden", seed, i).generate_state(1)[0] % 2**31))
                airframe.set("atmosphere/turb-type", 3)
                airframe.set("atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps",
                             sc.turbulence.w20_kt * KT_TO_MPS * M_TO_FT)
                airframe.set("atmosphere/turbulence/milspec/severity", 3)
            self.aircraft.append(_Aircraft(airframe, autopilot))
        # the stall monitor's limits: the airframe's <alphalimits>, the trough and peak of C_L(alpha)
        self.alpha_min = self.aircraft[0].airframe.get("aero/alpha-min-rad")
        self.alpha_max = self.aircraft[0].airframe.get("aero/alpha-max-rad")
        self._steps_done = 0
        self._altitude_m = None
        self._set_wind(0.0)

    def _read(self) -> np.ndarray:
        """Every value the loop reads of every aircraft, (n, 13), in one pass over the nodes:
        lat, lon, h, v_n, v_e, v_d, alpha, beta, theta, phi, vt, n achieved, T achieved."""
        return np.array([(a.lat.get_double_value(), a.lon.get_double_value(), a.h.get_double_value(),
                          a.v_n.get_double_value(), a.v_e.get_double_value(), a.v_d.get_double_value(),
                          a.alpha.get_double_value(), a.beta.get_double_value(), a.theta.get_double_value(),
                          a.phi.get_double_value(), a.vt.get_double_value(), a.ng.get_double_value(),
                          a.thrust.get_double_value()) for a in self.aircraft])

    def state(self) -> PlantState:
        raw = self._read()
        # each an elementwise product or difference, the same floats as value-by-value
        r, r_lon = self.radius_m, self.radius_m * math.cos(ORIGIN_LAT_RAD)
        p = np.empty((len(raw), 3))
        p[:, 0] = (raw[:, 0] - ORIGIN_LAT_RAD) * r
        p[:, 1] = raw[:, 1] * r_lon
        p[:, 2] = raw[:, 2] * FT_TO_M
        v = raw[:, 3:6] * FT_TO_M
        v[:, 2] = -v[:, 2]
        self._altitude_m = p[:, 2].copy()  # the wind at the next advance is set at these altitudes
        alpha, beta, theta, phi = raw[:, 6], raw[:, 7], raw[:, 8], raw[:, 9]
        extras = {"n_g_achieved": raw[:, 11], "phi_achieved": wind_axis_bank(alpha, beta, theta, phi),
                  "thrust_achieved": raw[:, 12], "alpha": alpha, "beta": beta, "theta": theta,
                  "euler_phi": phi, "airspeed_mps": raw[:, 10] * FT_TO_M}
        return PlantState(p=p, v=v, extras=extras)

    def _set_wind(self, t: float) -> None:
        altitude = self._altitude_m
        if altitude is None:  # stepped since the last state(): read the altitudes afresh
            altitude = np.array([a.h.get_double_value() for a in self.aircraft]) * FT_TO_M
        w = self.wind.vector(t, altitude) * M_TO_FT  # [north, east, up]
        for a, (wn, we, wu) in zip(self.aircraft, w.tolist()):
            a.wind_n.set_double_value(wn)
            a.wind_e.set_double_value(we)
            a.wind_d.set_double_value(-wu)

    def advance(self, command: Command, t: float, dt: float) -> Fault | None:
        self._set_wind(t)
        self._altitude_m = None
        target = int(round((t + dt) / self.dt))
        n_steps = target - self._steps_done
        alpha_min, alpha_max = self.alpha_min, self.alpha_max
        commands = zip(command.n_g.tolist(), command.phi_rad.tolist(), command.thrust_n.tolist())
        for i, (a, (n_g, phi, thrust)) in enumerate(zip(self.aircraft, commands)):
            a.autopilot.command(n_g, phi, thrust)
            run, h, alpha = a.run, a.h.get_double_value, a.alpha.get_double_value
            for k in range(n_steps):  # the per-step monitors: ground contact and stall
                run()
                if h() <= 0.0 or not alpha_min <= alpha() <= alpha_max:
                    return self._step_fault(i, t + (k + 1) * self.dt)
            fault = self._attitude_fault(i, t + dt)
            if fault:
                return fault
        self._steps_done = target
        return None

    def _step_fault(self, i: int, t: float) -> Fault:
        a = self.aircraft[i]
        uav = self.uav_ids[i]
        h = a.h.get_double_value() * FT_TO_M
        alpha = a.alpha.get_double_value()
        if not math.isfinite(h) or not math.isfinite(alpha):
            return Fault("non_finite", f"UAV {uav}: JSBSim state is not finite", t, i)
        if h <= 0.0:
            return Fault("ground_contact", f"UAV {uav} reached the ground (h = {h:.2f} m)", t, i)
        return Fault("stall", f"UAV {uav}: alpha = {math.degrees(alpha):.1f} deg beyond the lift "
                     f"{'peak' if alpha > 0 else 'trough'} ({math.degrees(self.alpha_max if alpha > 0 else self.alpha_min):.1f} deg)", t, i)

    def _attitude_fault(self, i: int, t: float) -> Fault | None:
        a = self.aircraft[i]
        uav = self.uav_ids[i]
        phi, theta = a.phi.get_double_value(), a.theta.get_double_value()
        vt = a.vt.get_double_value() * FT_TO_M
        if not (math.isfinite(phi) and math.isfinite(theta) and math.isfinite(vt)):
            return Fault("non_finite", f"UAV {uav}: JSBSim state is not finite", t, i)
        if abs(phi) > LOSS_OF_CONTROL_PHI_RAD or abs(theta) > LOSS_OF_CONTROL_THETA_RAD:
            return Fault("loss_of_control", f"UAV {uav}: phi = {math.degrees(phi):.0f} deg, "
                         f"theta = {math.degrees(theta):.0f} deg", t, i)
        if vt > OVERSPEED_MPS:
            return Fault("overspeed", f"UAV {uav}: airspeed {vt:.1f} m/s > {OVERSPEED_MPS} m/s", t, i)
        return None
