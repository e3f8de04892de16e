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

Each UAV's autopilot is given the scenario's control limits (a mixed formation's: that UAV's, uavs[i].limits; the only limits it flies),
then the UAV starts at its scenario state (speed, gamma, heading chi) trimmed in still air,
then the autopilots are engaged bumplessly and the wind is switched on (JSBSim resets the
wind in every trim iteration). Each guidance tick the plant sets the wind at each aircraft
(the full gust vector of ``wind.py``, at the aircraft's altitude) and the autopilot
commands (n, phi, T), and steps every aircraft at ``timing.jsbsim_rate_hz``. Optional
Dryden turbulence (MIL-F-8785C, JSBSim's own) is seeded per UAV from the run's seed, and so
is the autopilots' sensor noise when ``sensing`` is enabled (sensing.py).

Faults (sim/faults.py): a motor failure scales the thrust command the autopilot hands the
motor to ``thrust_fraction`` of guidance's, so the achieved thrust decays through the motor's
0.3 s spool lag; a stuck surface sets the servo's JSBSim malfunction ``fcs/<surface>-servo/
malfunction/fail_stuck``, which holds its output; at a given ``deflection_deg`` the servo is
first driven there (the pilot input offsets the trim and autopilot commands for
``STUCK_DRIVE_S``, ten servo time constants) and then stuck. A UAV the loop has declared
expendable (failed) does not end the run when a monitor trips: it is retired (no longer
stepped, frozen where it came down) and the fault is kept in ``retired``.

Envelope monitoring at every JSBSim step: ground contact, stall (alpha beyond the lift
peak of the airframe's C_L table; ``outside_model_data`` where the <alphalimits> end crossed is
where the model's lift data ends, as a foreign aircraft's copy declares), overspeed, a non-finite state, loss of control (|phi|
or |theta| far beyond anything guidance commands). A tripped monitor ends the run.
"""

from __future__ import annotations

import math
import sys
from itertools import chain
from pathlib import Path

import numpy as np

from uavform import streams
from uavform.guidance.inverse_map import MIN_SPEED_FOR_ANGLES, flight_angles
from uavform.guidance.sensing import autopilot_sensor_noise
from uavform.plants.base import Command, Fault, PlantState
from uavform.plants.spec import as_spec
from uavform.plants.jsbsim import properties as props
from uavform.plants.jsbsim.airframe import Airframe
from uavform.plants.jsbsim.autopilot import Autopilot, wind_axis_bank_of_rows

ORIGIN_LAT_RAD = 0.0
WGS84_E2 = 6.69437999014e-3  # JSBSim's default ellipsoid, used in its geodetic latitude

_chain = chain.from_iterable
_FLOAT_MAX = sys.float_info.max  # -_FLOAT_MAX <= x: x is not -inf (nor NaN)
OVERSPEED_MPS = 90.0  # 1.2 x the top of the 35-75 m/s design envelope
LOSS_OF_CONTROL_PHI_RAD = math.radians(110.0)  # 25 deg past the largest bank an airframe takes (85)
LOSS_OF_CONTROL_THETA_RAD = math.radians(60.0)
# an <alphalimits> end this close to where the model's lift data ends (or beyond it) is that end
MODEL_DATA_END_RAD = math.radians(0.5)


def model_alpha_data(airframe: Airframe) -> tuple[float, float]:
    """The alpha range [rad] the airframe's model has lift data for, as its generated copy
    declares it (``properties.ALPHA_DATA_PROPERTIES``; beyond it JSBSim holds the tables' end values);
    unbounded where nothing is declared (the shipped airframes' tables reach past their lift
    peak and trough)."""
    fdm = airframe.fdm
    has = fdm.get_property_manager().hasNode
    lo, hi = props.ALPHA_DATA_PROPERTIES
    return (math.radians(fdm[lo]) if has(lo) else -math.inf, math.radians(fdm[hi]) if has(hi) else math.inf)


def within_tick_envelope(phi: float, theta: float, airspeed_mps: float) -> bool:
    """The tick's attitude and airspeed monitors in one chained comparison: True exactly when
    :meth:`JSBSimPlant._attitude_fault` finds nothing (a NaN or an infinity fails it)."""
    return (abs(phi) <= LOSS_OF_CONTROL_PHI_RAD and abs(theta) <= LOSS_OF_CONTROL_THETA_RAD
            and -_FLOAT_MAX <= airspeed_mps <= OVERSPEED_MPS)


def wind_axis_bank_of_read_rows(rows) -> np.ndarray:
    """:func:`~uavform.plants.jsbsim.autopilot.wind_axis_bank_of_rows` of the plant's read rows
    (sequences of floats with alpha, beta, theta, phi at 6..9, see :meth:`_Aircraft.read`): the
    sines and cosines by ``math``, which calls the C library's as numpy's float64 ``sin`` and
    ``cos`` loops do, the products on the same floats in the same order, and numpy's
    ``arctan2`` (whose SIMD loop differs from the C library's ``atan2``): the same floats, with
    no array made before the last call."""
    return _bank_and_flight_path(rows, None)[0]


def _bank_and_flight_path(rows, v_factors) -> tuple:
    """:func:`wind_axis_bank_of_read_rows` of ``rows`` and, in the same pass, the speeds and
    clamped flight-path sines ``flight_angles`` forms of their velocities (v_n, v_e, v_d at
    3..5, times ``v_factors``: the same floats as the converted array's): (bank, speeds,
    sines), the last two None where a speed is below ``MIN_SPEED_FOR_ANGLES`` or not finite,
    or when ``v_factors`` is None (the bank alone)."""
    sin, cos, sqrt = math.sin, math.cos, math.sqrt
    bank_only = v_factors is None
    f_n, f_e, f_d = (1.0, 1.0, 1.0) if bank_only else v_factors
    sin_mu_cos_gamma, cos_mu_cos_gamma, sin_gamma = [], [], []
    speeds = None if bank_only else []
    try:
        for row in rows:
            a, b, t, p = row[6], row[7], row[8], row[9]
            sa, sb, st, sp = sin(a), sin(b), sin(t), sin(p)
            ca, cb, ct, cp = cos(a), cos(b), cos(t), cos(p)
            sin_mu_cos_gamma.append(ca * sb * st + cb * sp * ct - sa * sb * cp * ct)
            cos_mu_cos_gamma.append(sa * st + ca * cp * ct)
            if bank_only:
                continue
            x, y, z = row[3] * f_n, row[4] * f_e, row[5] * f_d
            speed = sqrt((x * x + y * y) + z * z)  # numpy's add.reduce order, as flight_angles sums
            if not speed >= MIN_SPEED_FOR_ANGLES:  # (a NaN too): flight_angles' own masked path
                speeds = None
            if speeds is not None:
                q = z / speed  # clamped to [-1, 1] as np.minimum(np.maximum(q, -1), 1) does (NaN kept)
                q = q if q > -1.0 or q != q else -1.0
                speeds.append(speed)
                sin_gamma.append(q if q < 1.0 or q != q else 1.0)
    except ValueError:  # an infinite angle (or an overflow): the array formulas, flight_angles itself
        return wind_axis_bank_of_rows(np.array([row[6:10] for row in rows])), None, None
    return np.arctan2(sin_mu_cos_gamma, cos_mu_cos_gamma), speeds, sin_gamma


def states_of(plants: list, factors: np.ndarray | None = None) -> tuple[list[PlantState], np.ndarray, np.ndarray]:
    """:meth:`JSBSimPlant.state` of each of ``plants`` (of one UAV count), and their positions
    and velocities stacked (K, n, 3), fresh arrays: the same floats as each plant's own, with
    one conversion product over every plant's rows and the wind-axis bank of all of them by
    the array formula (:func:`wind_axis_bank_of_rows`, which the read rows' floats equal to the
    bit); each state's arrays are views of the stacked ones. ``factors``: the plants'
    ``_raw_to_si_flat`` concatenated, if the caller keeps them. A plant with an aircraft
    retired or not read since its last step is asked for its own state, and so are all."""
    n = len(plants[0].aircraft) if plants else 0
    if ORIGIN_LAT_RAD != 0.0 or any(plant.retired or None in plant._rows or len(plant._rows) != n
                                    for plant in plants):
        states = [plant.state() for plant in plants]
        return states, np.array([st.p for st in states]), np.array([st.v for st in states])
    k = len(plants)
    si = np.fromiter(_chain(_chain(plant._rows for plant in plants)), float, 13 * n * k)
    si *= np.concatenate([plant._raw_to_si_flat for plant in plants]) if factors is None else factors
    si = si.reshape(k, n, 13)
    p = si[:, :, 0:3].copy()
    v = si[:, :, 3:6].copy()
    altitude = p[:, :, 2].copy()
    bank = wind_axis_bank_of_rows(si.reshape(k * n, 13)[:, 6:10]).reshape(k, n)
    cols = si.transpose(0, 2, 1)  # cols[r][c]: plant r's column c, as state()'s si.T[c]
    states = []
    for r, plant in enumerate(plants):
        plant._altitude_m = altitude[r]  # the wind at the next advance is set at these altitudes
        col = cols[r]  # (one index per plant, then plain ones: cheaper than a pair of indices per extra)
        extras = {"n_g_achieved": col[11], "phi_achieved": bank[r], "thrust_achieved": col[12],
                  "alpha": col[6], "beta": col[7], "theta": col[8], "euler_phi": col[9],
                  "airspeed_mps": col[10]}
        states.append(PlantState(p=p[r], v=v[r], extras=extras))
    return states, p, v


def advance_plants(plants: list, n_g: np.ndarray, phi: np.ndarray, thrust: np.ndarray, t: float,
                   dt: float) -> dict[int, Fault]:
    """Each of ``plants`` (of one UAV count) advanced as ``plant.advance(Command(_, n_g[j],
    phi[j], thrust[j]), t, dt)`` advances it, the same writes, steps and floats: the (K, n)
    commands taken to floats at once and the wind's log10(max(h, 1)) of every plant's altitudes
    in one pair of numpy calls (elementwise: each value's own). The faults by plant index."""
    commands = n_g, phi, thrust
    n_g, phi, thrust = n_g.tolist(), phi.tolist(), thrust.tolist()
    altitudes = [plant._altitude_m for plant in plants]
    logs = None
    if plants and all(a is not None for a in altitudes) and all(plant.wind.enabled for plant in plants):
        n = len(altitudes[0])
        flat = np.log10(np.maximum(np.concatenate(altitudes), 1.0)).tolist()
        logs = [flat[j * n:(j + 1) * n] for j in range(len(plants))]
    faults = {}
    for j, plant in enumerate(plants):
        if plant._motor_failed:  # its own path: the thrust scaled first
            fault = plant.advance(Command(None, *(c[j] for c in commands)), t, dt)
        else:
            winds = plant._winds(t) if logs is None else plant._winds_of(plant._speeds(t, altitudes[j], logs[j]))
            fault = plant._advance(winds, n_g[j], phi[j], thrust[j], t, dt)
        if fault is not None:
            faults[j] = fault
    return faults


# each surface's servo malfunction, position, pilot input, the other inputs of its summer, and
# the gain that scales the summed command to radians (its full-scale deflection, in the XML)
SURFACES = props.SURFACES


def surface_full_scale(folder) -> dict[str, float]:
    """Each surface's full-scale deflection (rad): the gain of its ``fcs/<surface>-cmd-rad``
    in the airframe's XML (uav20: aileron 20 deg, elevator and rudder 25 deg)."""
    import xml.etree.ElementTree as ET  # noqa: PLC0415 (only for a stuck surface)

    folder = Path(folder)
    xml = folder / f"{folder.name}.xml"
    if not xml.is_file():  # a materialised variant may sit in a folder of another name
        xml = next(p for p in sorted(folder.glob("*.xml")) if ET.parse(p).getroot().tag == "fdm_config")
    root = ET.parse(xml).getroot()
    gains = {g.get("name"): float(g.findtext("gain")) for g in root.iter("pure_gain")}
    return {surface: abs(gains[spec.command_rad.name]) for surface, spec in SURFACES.items()}


STUCK_DRIVE_S = 0.5  # 10 servo time constants (0.05 s): within 5e-5 of the target


def local_to_geodetic(p, radius_m: float) -> tuple[float, float]:
    """(x north, y east) m in the common frame -> JSBSim's (geodetic lat, lon) in degrees."""
    lat_gc = ORIGIN_LAT_RAD + p[0] / radius_m
    lat_gd = math.atan(math.tan(lat_gc) / (1.0 - WGS84_E2))
    return math.degrees(lat_gd), math.degrees(p[1] / (radius_m * math.cos(ORIGIN_LAT_RAD)))


class _Aircraft:
    """One UAV: its Airframe, Autopilot and the bound node readers and writers the plant uses.

    They read and write JSBSim's own units: the plant reads every value of every aircraft in
    one pass and converts with its catalog properties' factors, taken once as plain floats, so
    a guidance tick pays no Python call per converted value."""

    def __init__(self, airframe: Airframe, autopilot: Autopilot):
        self.airframe = airframe
        self.autopilot = autopilot
        nodes = airframe.properties
        raw = nodes.raw_getter
        self.run = airframe.fdm.run
        self.lat, self.lon, self.h = raw(props.LATITUDE_GC), raw(props.LONGITUDE_RAD), raw(props.ALTITUDE)
        self.v_n, self.v_e, self.v_d = raw(props.V_NORTH), raw(props.V_EAST), raw(props.V_DOWN)
        self.alpha, self.beta = raw(props.ALPHA), raw(props.BETA)
        self.phi, self.theta = raw(props.PHI), raw(props.THETA)
        self.vt = raw(props.AIRSPEED)
        self.ng, self.thrust = raw(props.AP_NG_ACHIEVED), raw(props.AP_THRUST_ACHIEVED)
        self.wind_n, self.wind_e, self.wind_d = (nodes.node(props.WIND_NORTH).set_double_value,
                                                 nodes.node(props.WIND_EAST).set_double_value,
                                                 nodes.node(props.WIND_DOWN).set_double_value)
        # the autopilot's command writers, bound here: a tick writes them without a method call
        self.set_ng, self.set_bank, self.set_thrust = autopilot.command_setters()

    def read(self) -> tuple[float, ...]:
        """The row the plant reads after every tick, in JSBSim's units: lat, lon, h, v_n, v_e,
        v_d, alpha, beta, theta, phi, vt, n achieved, T achieved."""
        return (self.lat(), self.lon(), self.h(), self.v_n(), self.v_e(), self.v_d(), self.alpha(), self.beta(),
                self.theta(), self.phi(), self.vt(), self.ng(), self.thrust())


class JSBSimPlant:
    """The 6-DOF level: one JSBSim airframe per UAV, flown by its inner-loop autopilots at the FDM rate."""

    level = "jsbsim"
    extra_names = ("n_g_achieved", "phi_achieved", "thrust_achieved", "alpha", "beta", "theta",
                   "euler_phi", "airspeed_mps")

    def __init__(self, spec, wind, seed: int):
        """``spec``: the run's :class:`~uavform.plants.spec.PlantSpec` (or a scenario)."""
        spec = as_spec(spec, self.level)
        self.wind = wind
        self.uav_ids = spec.uav_ids
        self.dt = 1.0 / spec.jsbsim_rate_hz
        self.aircraft: list[_Aircraft] = []
        folder = spec.airframe.folder
        self.folder = folder
        # each UAV's folder (a mixed formation's differ: uavs[i].airframe)
        self.folders = [spec.airframe_of(i).folder for i in range(spec.n)] if spec.mixed else [folder] * spec.n
        noise = autopilot_sensor_noise(spec.sensing, spec.n, seed) if spec.sensing.enabled else None
        for i, uav in enumerate(spec.uavs):
            limits = spec.limits_of(i)
            airframe = Airframe(dt=self.dt, airframe=self.folders[i])
            self.radius_m = airframe.get(props.SEA_LEVEL_RADIUS)
            lat, lon = local_to_geodetic(uav.position_m, self.radius_m)
            autopilot = Autopilot(airframe)
            autopilot.set_limits(limits)
            airframe.trim(uav.speed_mps, uav.gamma_deg, 0.0, uav.position_m[2], uav.chi_deg, lat, lon)
            autopilot.engage()
            if noise:  # after the engagement, which latches the true trimmed values
                autopilot.set_sensor_noise(noise[i])
            w20 = spec.wind_at_20ft_mps
            if w20 > 0:
                airframe.set_turbulence(w20, int(streams.seed_sequence("dryden", seed, i).generate_state(1)[0] % 2**31))
            self.aircraft.append(_Aircraft(airframe, autopilot))
        # the stall monitor's limits: the airframe's <alphalimits>, the trough and peak of C_L(alpha)
        self.alpha_min = self.aircraft[0].airframe.get(props.ALPHA_MIN)
        self.alpha_max = self.aircraft[0].airframe.get(props.ALPHA_MAX)
        self._alpha_limits = [(a.airframe.get(props.ALPHA_MIN), a.airframe.get(props.ALPHA_MAX)) for a in self.aircraft]
        self._alpha_data = [model_alpha_data(a.airframe) for a in self.aircraft]
        # each aircraft's tick in one tuple, unpacked at once: its wind and command writers, its
        # stepper, the per-step monitors' readers and limits, and its row reader
        self._io = [(a.wind_n, a.wind_e, a.wind_d, a.set_ng, a.set_bank, a.set_thrust, a.run, a.h, a.alpha,
                     lo, hi, a.read) for a, (lo, hi) in zip(self.aircraft, self._alpha_limits)]
        # the per-step monitor compares JSBSim's altitude with the ground converted once
        self.ground_raw = props.ALTITUDE.to_jsbsim(0.0)
        # the catalog's conversions as plain floats for the per-tick readout and wind
        self._h_si, self._vt_si, self._thrust_si = (props.ALTITUDE.to_si, props.AIRSPEED.to_si,
                                                    props.AP_THRUST_ACHIEVED.to_si)
        self._v_si = np.array([props.V_NORTH.to_si, props.V_EAST.to_si, props.V_DOWN.to_si])
        # the read row (see _Aircraft.read) to the common frame and SI: (raw - offset) * factor
        r = self.radius_m
        self._raw_offset = np.array([ORIGIN_LAT_RAD] + [0.0] * 12)
        self._raw_to_si = np.array([r, r * math.cos(ORIGIN_LAT_RAD), self._h_si, *self._v_si[:2], -self._v_si[2],
                                    1.0, 1.0, 1.0, 1.0, self._vt_si, 1.0, self._thrust_si])
        self._v_factors = tuple(self._raw_to_si[3:6].tolist())  # the velocity's, as floats (state_and_angles)
        # the same for all rows at once, flat (state() converts one flat array of every row)
        self._raw_offsets, self._raw_to_si_flat = np.tile(self._raw_offset, spec.n), np.tile(self._raw_to_si, spec.n)
        # [north, east, up] in SI -> [north, east, down] in JSBSim's unit
        self._wind_to_jsbsim = np.array([props.WIND_NORTH.from_si, props.WIND_EAST.from_si,
                                         -props.WIND_DOWN.from_si])
        # each axis's (gust direction, unit factor) as floats: _winds forms (speed x direction) x
        # factor, the products GustField.vector and the array conversion form, on floats
        self._wind_axes = tuple(zip(wind.direction.tolist(), self._wind_to_jsbsim.tolist()))
        # (hold interval, field, the turbulence held over it as floats) of the last advance
        self._turbulence: tuple = (None, None, None)
        self._steps_done = 0
        n = spec.n
        self.thrust_fraction = np.ones(n)
        self._motor_failed = False  # any thrust_fraction < 1: the advance scales the thrust commands
        self.expendable = np.zeros(n, dtype=bool)
        self.frozen = np.zeros(n, dtype=bool)
        self.retired: list[Fault] = []
        self._driving: dict[int, tuple] = {}  # UAV -> (surface, target norm, steps left, last command)
        self._frozen_state: dict[int, tuple] = {}
        self._altitude_m = None
        self._rows: list[tuple | None] = [None] * n  # each aircraft's row, read after its last step
        self._set_wind(0.0)

    def apply_fault(self, event, i: int) -> tuple[bool, str]:
        """Apply a physical fault to UAV ``i``: (representable here, its effect in words)."""
        a = self.aircraft[i].airframe
        if event.kind == "motor_failure":
            self.thrust_fraction[i] = event.thrust_fraction
            self._motor_failed = bool((self.thrust_fraction < 1).any())
            return True, (f"motor delivers {event.thrust_fraction:g} x the commanded thrust from {event.at_s:g} s, "
                          f"through the 0.3 s spool lag")
        if event.kind == "surface_stuck":
            spec = SURFACES[event.surface]
            full_scale = surface_full_scale(self.folders[i])[event.surface]
            if event.deflection_deg is None:
                a.set(spec.stuck, 1.0)
                return True, f"{event.surface} stuck at its current {math.degrees(a.get(spec.position)):.2f} deg"
            target = math.radians(event.deflection_deg)
            if abs(target) > full_scale:
                return False, (f"not representable: {event.deflection_deg:g} deg is beyond the {event.surface}'s "
                               f"{math.degrees(full_scale):g} deg travel; flown without the fault")
            self._driving[i] = (event.surface, target / full_scale, int(round(STUCK_DRIVE_S / self.dt)), None)
            return True, (f"{event.surface} driven to {event.deflection_deg:g} deg over {STUCK_DRIVE_S:g} s, "
                          f"then stuck there")
        raise ValueError(f"not a physical fault of the 6-DOF plant: {event.kind}")

    def _drive_surface(self, i: int) -> None:
        """One JSBSim step of driving a surface to its stuck deflection: the pilot input
        cancels the trim and autopilot commands so the servo's input is the target."""
        surface, target_norm, left, last = self._driving[i]
        a = self.aircraft[i].airframe
        spec = SURFACES[surface]
        if left > 0:
            # the autopilot's command moves within the step (its integrator fights the drive):
            # cancel its linear extrapolation rather than its last value
            now = sum(a.get(prop) for prop in spec.others)
            predicted = now if last is None else 2.0 * now - last
            a.set(spec.pilot, target_norm - predicted)
            self._driving[i] = (surface, target_norm, left - 1, now)
            return
        a.set(spec.stuck, 1.0)
        a.set(spec.pilot, 0.0)
        del self._driving[i]

    def _retire(self, fault: Fault) -> None:
        """A failed UAV came down (or left the envelope): stop stepping it, keep its state."""
        i = fault.uav
        self.frozen[i] = True
        self.retired.append(fault)

    def _read(self) -> np.ndarray:
        """Every value the loop reads of every aircraft, (n, 13), in JSBSim's units (see
        :meth:`_Aircraft.read`): the rows read right after each aircraft's last step (nothing
        changes them until it is stepped again), the others read now."""
        rows = self._rows
        return np.array([row if row is not None else a.read() for a, row in zip(self.aircraft, rows)])

    def state(self) -> PlantState:
        """Positions and velocities in the common frame, and the achieved n, bank, thrust and air data to log.

        Each aircraft as of its last JSBSim step (read right after it): a property written
        into an airframe between :meth:`advance` and this call shows from its next step on."""
        return self._state(False)[0]

    def state_and_angles(self) -> tuple[PlantState, tuple]:
        """:meth:`state` and ``flight_angles(state.v)`` of it (speed, chi, gamma), the same
        floats: the speeds and flight-path sines formed on the read rows' floats in the pass
        that forms the wind-axis bank (``flight_angles`` itself where a UAV is retired or slower
        than it takes, or a value is not finite)."""
        state, angles = self._state(True)
        return state, angles if angles is not None else flight_angles(state.v)

    def _state(self, with_angles: bool) -> tuple[PlantState, tuple | None]:
        rows = self._rows
        if None in rows:  # an aircraft not stepped since its row was dropped: read it now
            rows = [row if row is not None else a.read() for a, row in zip(self.aircraft, rows)]
        n = len(rows)
        # one flat array of every row and one product convert every value in place (x - 0 is x,
        # x * 1 is x, and v_d * -f is -(v_d * f)): the same floats as converting value by value
        si = np.fromiter(_chain(rows), float, 13 * n)
        if ORIGIN_LAT_RAD != 0.0:
            si -= self._raw_offsets
        si *= self._raw_to_si_flat
        si = si.reshape(n, 13)
        p = si[:, 0:3].copy()
        v = si[:, 3:6].copy()
        if self.retired:  # a retired aircraft is no longer stepped: it is down
            v[self.frozen] = 0.0
        self._altitude_m = p[:, 2].copy()  # the wind at the next advance is set at these altitudes
        col = si.T  # its rows: the columns of si, as views
        angles = None
        if with_angles and not self.retired:
            bank, speed, sin_gamma = _bank_and_flight_path(rows, self._v_factors)
            if speed is not None:
                angles = (np.array(speed), np.arctan2(v[..., 1], v[..., 0]), np.arcsin(sin_gamma))
        else:
            bank = wind_axis_bank_of_read_rows(rows)
        extras = {"n_g_achieved": col[11], "phi_achieved": bank,
                  "thrust_achieved": col[12], "alpha": col[6], "beta": col[7], "theta": col[8],
                  "euler_phi": col[9], "airspeed_mps": col[10]}
        return PlantState(p=p, v=v, extras=extras), angles

    def _winds(self, t: float) -> list:
        """The wind at each aircraft at ``t``, [north, east, down] in JSBSim's unit, as floats:
        ``(wind.vector(t, altitude) * [north, east, -down factors]).tolist()``, the same floats
        with no (n, 3) array made (the speeds of GustField.vector, the same cache: within a
        tick the numpy guidance has asked at the same time and altitudes)."""
        altitude = self._altitude_m
        if altitude is None:  # stepped since the last state(): read the altitudes afresh
            altitude = np.array([a.h() for a in self.aircraft]) * self._h_si
        return self._winds_of(self._speeds(t, altitude))

    def _winds_of(self, speeds: list) -> list:
        """The wind vectors of :meth:`_winds` of the speeds along the gust direction."""
        (d_n, f_n), (d_e, f_e), (d_u, f_d) = self._wind_axes  # [north, east, up] -> NED
        return [(s * d_n * f_n, s * d_e * f_e, s * d_u * f_d) for s in speeds]

    def _speeds(self, t: float, altitude: np.ndarray, log_altitude: list | None = None) -> list[float]:
        """``wind.speed(t, altitude).tolist()``, the same floats with two numpy calls: its shear
        ``gain * log10(max(h, 1)) + base`` (numpy's log10: math's differs in the last bit) and
        its held turbulence added on floats, the turbulence taken once per hold interval.
        ``log_altitude``: the log10(max(h, 1)) of ``altitude``, if the caller has them."""
        wind = self.wind
        if not wind.enabled:
            return [0.0] * len(altitude)
        if log_altitude is None:
            log_altitude = np.log10(np.maximum(altitude, 1.0)).tolist()
        k = wind._interval(t)
        held_k, held_wind, held = self._turbulence
        if held_k != k or held_wind is not wind:
            held = wind.turbulence(t).tolist()
            self._turbulence = (k, wind, held)
        gain, base = wind._shear_gain, wind._shear_base  # (formed once by the field, as its speed() uses them)
        return [gain * lg + base + w for lg, w in zip(log_altitude, held)]

    def _set_wind(self, t: float) -> None:
        for a, (wn, we, wd) in zip(self.aircraft, self._winds(t)):
            a.wind_n(wn)
            a.wind_e(we)
            a.wind_d(wd)

    def advance(self, command: Command, t: float, dt: float) -> Fault | None:
        """Set the wind and the autopilot commands and step every airframe to t + dt; a fault
        if an envelope monitor trips."""
        thrust_cmd = command.thrust_n * self.thrust_fraction if self._motor_failed else command.thrust_n
        return self._advance(self._winds(t), command.n_g.tolist(), command.phi_rad.tolist(), thrust_cmd.tolist(),
                             t, dt)

    def _advance(self, winds: list, n_g: list, phi: list, thrust: list, t: float, dt: float) -> Fault | None:
        """:meth:`advance` with the tick's winds (:meth:`_winds`) and commands (the thrust's
        after any motor failure) as floats."""
        self._altitude_m = None
        target = int(round((t + dt) / self.dt))
        steps = range(target - self._steps_done)
        if self.retired or self._driving:  # an aircraft frozen or a surface being driven: the general path
            fault = self._advance_each(winds, n_g, phi, thrust, t, dt, steps)
            if fault is None:
                self._steps_done = target
            return fault
        ground, vt_si, rows = self.ground_raw, self._vt_si, self._rows
        # every aircraft flying and no surface driven: each aircraft's whole tick written out, so
        # that the Python around its JSBSim steps is a handful of bare calls (the monitors and the
        # writes are those of _advance_each, in the same order within each aircraft)
        for i, (io, (wn, we, wd), n_g_i, phi_i, thrust_i) in enumerate(zip(self._io, winds, n_g, phi, thrust)):
            wind_n, wind_e, wind_d, set_ng, set_bank, set_thrust, run, h, alpha, alpha_min, alpha_max, read = io
            wind_n(wn)
            wind_e(we)
            wind_d(wd)
            set_ng(n_g_i)
            set_bank(phi_i)
            set_thrust(thrust_i)
            for k in steps:  # the per-step monitors: ground contact and stall
                run()
                if h() <= ground or not alpha_min <= alpha() <= alpha_max:
                    rows[i] = None
                    fault = self._step_fault(i, t + (k + 1) * self.dt)
                    break
            else:
                # the tick's monitors (within_tick_envelope, written out) on the row state() reads;
                # any NaN fails a comparison and takes the full test, which names it
                row = rows[i] = read()
                if (abs(row[9]) <= LOSS_OF_CONTROL_PHI_RAD and abs(row[8]) <= LOSS_OF_CONTROL_THETA_RAD
                        and -_FLOAT_MAX <= row[10] * vt_si <= OVERSPEED_MPS):
                    continue
                fault = self._attitude_fault(i, t + dt)
                if fault is None:  # (within_tick_envelope fails exactly where it finds a fault)
                    continue
            if not self.expendable[i]:
                return fault
            self._retire(fault)  # expected of a failed UAV: the others fly on
        self._steps_done = target
        return None

    def _advance_each(self, winds, n_g, phi, thrust, t, dt, steps) -> Fault | None:
        """:meth:`advance` with aircraft retired (not stepped) or a surface being driven to its
        stuck deflection (within the tick, step by step)."""
        for a, (wn, we, wd) in zip(self.aircraft, winds):
            a.wind_n(wn)
            a.wind_e(we)
            a.wind_d(wd)
        ground, alpha_limits = self.ground_raw, self._alpha_limits
        vt_si = self._vt_si
        frozen = self.frozen.tolist()
        driving, rows = self._driving, self._rows
        for i, (a, n_g_i, phi_i, thrust_i) in enumerate(zip(self.aircraft, n_g, phi, thrust)):
            if frozen[i]:
                continue
            a.set_ng(n_g_i)  # Autopilot.command, its writers bound once
            a.set_bank(phi_i)
            a.set_thrust(thrust_i)
            run, h, alpha = a.run, a.h, a.alpha
            alpha_min, alpha_max = alpha_limits[i]
            rows[i] = None
            fault = None
            for k in steps:
                if i in driving:  # a surface is being driven to its stuck deflection: it may end within the tick
                    self._drive_surface(i)
                run()
                if h() <= ground or not alpha_min <= alpha() <= alpha_max:
                    fault = self._step_fault(i, t + (k + 1) * self.dt)
                    break
            if fault is None:
                row = rows[i] = a.read()
                if not within_tick_envelope(row[9], row[8], row[10] * vt_si):
                    fault = self._attitude_fault(i, t + dt)
            if fault:
                if not self.expendable[i]:
                    return fault
                self._retire(fault)
        return None

    def _step_fault(self, i: int, t: float) -> Fault:
        a = self.aircraft[i]
        uav = self.uav_ids[i]
        h = a.h() * self._h_si
        alpha = a.alpha()
        if not math.isfinite(h) or not math.isfinite(alpha):
            return Fault("non_finite", f"UAV {uav}: JSBSim state is not finite", t, i)
        if h <= 0.0:
            return Fault("ground_contact", f"UAV {uav} reached the ground (h = {h:.2f} m)", t, i)
        side = 1 if alpha > 0 else 0
        limit, data_end = self._alpha_limits[i][side], self._alpha_data[i][side]
        if (data_end - limit) * (1 if side else -1) <= MODEL_DATA_END_RAD:
            # the limit is where the aircraft model's lift data ends, not a lift peak or trough
            return Fault("outside_model_data", f"UAV {uav}: alpha = {math.degrees(alpha):.1f} deg "
                         f"{'above' if side else 'below'} the aircraft model's lift data (its tables end at "
                         f"{math.degrees(data_end):.2f} deg; <alphalimits> {'max' if side else 'min'} "
                         f"{math.degrees(limit):.2f} deg)", t, i)
        return Fault("stall", f"UAV {uav}: alpha = {math.degrees(alpha):.1f} deg beyond the lift "
                     f"{'peak' if alpha > 0 else 'trough'} ({math.degrees(limit):.1f} deg)", t, i)

    def _attitude_fault(self, i: int, t: float) -> Fault | None:
        a = self.aircraft[i]
        uav = self.uav_ids[i]
        phi, theta = a.phi(), a.theta()
        vt = a.vt() * self._vt_si
        if not (math.isfinite(phi) and math.isfinite(theta) and math.isfinite(vt)):
            return Fault("non_finite", f"UAV {uav}: JSBSim state is not finite", t, i)
        if abs(phi) > LOSS_OF_CONTROL_PHI_RAD or abs(theta) > LOSS_OF_CONTROL_THETA_RAD:
            return Fault("loss_of_control", f"UAV {uav}: phi = {math.degrees(phi):.0f} deg, "
                         f"theta = {math.degrees(theta):.0f} deg", t, i)
        if vt > OVERSPEED_MPS:
            return Fault("overspeed", f"UAV {uav}: airspeed {vt:.1f} m/s > {OVERSPEED_MPS} m/s", t, i)
        return None
