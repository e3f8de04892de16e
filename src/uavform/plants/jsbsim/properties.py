"""Every JSBSim property uavform reads or writes, with its SI unit and conversion: the one
boundary between JSBSim's English units (ft, lbf, slug, psf) and the SI rest of the package.

A :class:`Property` names one JSBSim property path, the SI unit uavform sees it in, and the
factor that converts it (``SI value = JSBSim value x to_si``). Angles stay in radians, or in
degrees where JSBSim's own name says ``-deg``; dimensionless values have unit ``"1"``.
:class:`PropertyNodes` reads and writes them in SI through cached property nodes: JSBSim
silently creates a property on a mistyped write, so every node is looked up once and must
exist. Outside this module (and the model writer below) no code names a JSBSim property or
converts a JSBSim unit.

The unit constants are public for the model writer only (:mod:`uavform.plants.jsbsim.build`
and the gain tables of :mod:`uavform.plants.jsbsim.design`), which writes JSBSim's own XML
files in JSBSim's units.

Speed: a node read costs about 0.04 us against 4 us for a JSBSim step. :meth:`PropertyNodes.getter`
hands out the node's own bound method where no conversion is needed; loops that compare a
value with a threshold at every JSBSim step use :meth:`PropertyNodes.raw_getter` with the
threshold converted once by :meth:`Property.to_jsbsim`, so they pay no multiplication per step.

The catalog follows the idea of a typed property table (name, unit, description,
conversion), grouped by what the properties are for. The envelope an airframe declares
(``envelope/*`` in its ``<name>.xml``, generated from the ``limits`` and ``motor`` sections
of its ``airframe.yaml``) is read here too, from the XML file and without JSBSim, so that a
scenario can be checked against it when it is loaded.
"""

from __future__ import annotations

import functools
import math
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from uavform.errors import AircraftLoadError

# JSBSim's units in SI (exact by definition, except the slug, which is lbf s^2 / ft).
M_PER_FT = 0.3048
N_PER_LBF = 4.4482216152605
PA_PER_PSF = N_PER_LBF / M_PER_FT**2
PSF_PER_PA = 1.0 / PA_PER_PSF
_M2_PER_FT2 = M_PER_FT**2
_KG_PER_SLUG = 14.59390293720636
_KGM2_PER_SLUGFT2 = _KG_PER_SLUG * M_PER_FT**2
_KGM3_PER_SLUGFT3 = _KG_PER_SLUG / M_PER_FT**3

AIRCRAFT = "uav20"   # the default airframe, the paper's constants


@dataclass(frozen=True)
class Property:
    """One JSBSim property as uavform uses it: ``name`` (JSBSim's path), ``unit`` (the SI
    unit uavform reads and writes it in), ``to_si`` (SI value = JSBSim value x to_si)."""

    name: str
    unit: str
    description: str
    to_si: float = 1.0
    # 1 / to_si, computed once: writes multiply by it, exactly as the conversions always did
    from_si: float = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "from_si", 1.0 / self.to_si)

    def to_jsbsim(self, value: float) -> float:
        """``value`` (SI) in JSBSim's unit, e.g. a threshold compared with a raw reading."""
        return value * self.from_si

    def si(self, raw: float) -> float:
        """A raw JSBSim value of this property in SI."""
        return raw * self.to_si


# -- initial conditions and commands to the executive ----------------------------------------
IC_LATITUDE = Property("ic/lat-geod-deg", "deg", "initial geodetic latitude")
IC_LONGITUDE = Property("ic/long-gc-deg", "deg", "initial longitude")
IC_ALTITUDE = Property("ic/h-sl-ft", "m", "initial altitude above sea level", M_PER_FT)
IC_AIRSPEED = Property("ic/vt-fps", "m/s", "initial true airspeed", M_PER_FT)
IC_GAMMA = Property("ic/gamma-deg", "deg", "initial flight-path angle")
IC_HEADING = Property("ic/psi-true-deg", "deg", "initial true heading")
IC_BANK = Property("ic/phi-deg", "deg", "initial Euler roll angle (the bank of a turn trim)")
IC_SIDESLIP = Property("ic/beta-deg", "deg", "initial sideslip")
ENGINES_RUNNING = Property("propulsion/set-running", "1", "-1 starts every engine")
DO_SIMPLE_TRIM = Property("simulation/do_simple_trim", "1", "writing a trim mode runs JSBSim's trim")
SIM_TIME = Property("simulation/sim-time-sec", "s", "simulation time")
FCS_RANDOM_SEED = Property("simulation/randomseed", "1", "seed of the FCS <random/> draws (sensor noise)")

# -- flight controls (uav20.xml's FCS) --------------------------------------------------------
ELEVATOR_CMD = Property("fcs/elevator-cmd-norm", "1", "pilot elevator command, -1..1")
THROTTLE_CMD = Property("fcs/throttle-cmd-norm", "1", "pilot/trim throttle command, 0..1")
PITCH_TRIM_CMD = Property("fcs/pitch-trim-cmd-norm", "1", "trim's pitch command")
PITCH_CMD_SUM = Property("fcs/pitch-cmd-sum", "1", "pilot + trim + autopilot pitch, clipped to -1..1")
ROLL_CMD_SUM = Property("fcs/roll-cmd-sum", "1", "pilot + trim + autopilot roll, clipped to -1..1")
YAW_CMD_SUM = Property("fcs/yaw-cmd-sum", "1", "pilot + trim + autopilot yaw, clipped to -1..1")
AILERON_PILOT_CMD = Property("fcs/aileron-cmd-norm", "1", "pilot aileron command, -1..1")
RUDDER_PILOT_CMD = Property("fcs/rudder-cmd-norm", "1", "pilot rudder command, -1..1")
ROLL_TRIM_CMD = Property("fcs/roll-trim-cmd-norm", "1", "trim's roll command")
YAW_TRIM_CMD = Property("fcs/yaw-trim-cmd-norm", "1", "trim's yaw command")
ELEVATOR = Property("fcs/elevator-pos-rad", "rad", "elevator deflection, + trailing edge down")
AILERON = Property("fcs/left-aileron-pos-rad", "rad", "aileron deflection, + rolls right")
RUDDER = Property("fcs/rudder-pos-rad", "rad", "rudder deflection, + trailing edge left")
THROTTLE = Property("fcs/throttle-pos-norm", "1", "throttle after the motor's spool lag, 0..1")

# -- position, velocity, attitude ------------------------------------------------------------
ALTITUDE = Property("position/h-sl-ft", "m", "altitude above sea level (= above the ground)", M_PER_FT)
LATITUDE_GEODETIC = Property("position/lat-geod-deg", "deg", "geodetic latitude")
LONGITUDE = Property("position/long-gc-deg", "deg", "longitude")
LATITUDE_GC = Property("position/lat-gc-rad", "rad", "geocentric latitude")
LONGITUDE_RAD = Property("position/long-gc-rad", "rad", "longitude")
WING_AREA = Property("metrics/Sw-sqft", "m2", "wing reference area", _M2_PER_FT2)
SEA_LEVEL_RADIUS = Property("inertial/sea-level-radius_ft", "m", "the planet's radius at sea level", M_PER_FT)
V_NORTH = Property("velocities/v-north-fps", "m/s", "inertial velocity, north", M_PER_FT)
V_EAST = Property("velocities/v-east-fps", "m/s", "inertial velocity, east", M_PER_FT)
V_DOWN = Property("velocities/v-down-fps", "m/s", "inertial velocity, down", M_PER_FT)
AIRSPEED = Property("velocities/vt-fps", "m/s", "true airspeed", M_PER_FT)
ROLL_RATE = Property("velocities/p-rad_sec", "rad/s", "body roll rate p")
PITCH_RATE = Property("velocities/q-rad_sec", "rad/s", "body pitch rate q")
YAW_RATE = Property("velocities/r-rad_sec", "rad/s", "body yaw rate r")
PSI_DOT = Property("velocities/psidot-rad_sec", "rad/s", "heading rate")
PHI = Property("attitude/phi-rad", "rad", "Euler roll angle (ZYX from NED)")
THETA = Property("attitude/theta-rad", "rad", "Euler pitch angle")
PSI = Property("attitude/psi-rad", "rad", "Euler heading, 0..2 pi")
PHI_DEG = Property("attitude/phi-deg", "deg", "Euler roll angle")
THETA_DEG = Property("attitude/theta-deg", "deg", "Euler pitch angle")
PSI_DEG = Property("attitude/psi-deg", "deg", "Euler heading, 0..360")
ALPHA = Property("aero/alpha-rad", "rad", "angle of attack")
BETA = Property("aero/beta-rad", "rad", "sideslip")
ALPHA_DEG = Property("aero/alpha-deg", "deg", "angle of attack")
BETA_DEG = Property("aero/beta-deg", "deg", "sideslip")
ALPHA_MIN = Property("aero/alpha-min-rad", "rad", "the trough of C_L(alpha) (<alphalimits>)")
ALPHA_MAX = Property("aero/alpha-max-rad", "rad", "the peak of C_L(alpha) (<alphalimits>)")
GAMMA = Property("flight-path/gamma-rad", "rad", "flight-path angle")
GAMMA_DEG = Property("flight-path/gamma-deg", "deg", "flight-path angle")

# -- forces, mass, air -------------------------------------------------------------------------
GRAVITY = Property("accelerations/gravity-ft_sec2", "m/s2", "gravitational acceleration", M_PER_FT)
NZ_BODY = Property("accelerations/Nz", "1", "body-axis normal specific force / g (+1 level)")
MASS = Property("inertia/mass-slugs", "kg", "mass", _KG_PER_SLUG)
IXX = Property("inertia/ixx-slugs_ft2", "kg m2", "roll inertia about the CG", _KGM2_PER_SLUGFT2)
IYY = Property("inertia/iyy-slugs_ft2", "kg m2", "pitch inertia about the CG", _KGM2_PER_SLUGFT2)
IZZ = Property("inertia/izz-slugs_ft2", "kg m2", "yaw inertia about the CG", _KGM2_PER_SLUGFT2)
IXZ = Property("inertia/ixz-slugs_ft2", "kg m2", "product of inertia (positive-integral sign)", _KGM2_PER_SLUGFT2)
RHO = Property("atmosphere/rho-slugs_ft3", "kg/m3", "air density", _KGM3_PER_SLUGFT3)
QBAR = Property("aero/qbar-psf", "Pa", "dynamic pressure", PA_PER_PSF)
DRAG = Property("forces/fwx-aero-lbs", "N", "aerodynamic drag (wind x, + backwards)", N_PER_LBF)
SIDE_FORCE = Property("forces/fwy-aero-lbs", "N", "aerodynamic side force (wind y)", N_PER_LBF)
LIFT = Property("forces/fwz-aero-lbs", "N", "aerodynamic lift (wind z, + up)", N_PER_LBF)
FORCE_BODY_X = Property("forces/fbx-total-lbs", "N", "total non-gravitational force, body x", N_PER_LBF)
FORCE_BODY_Y = Property("forces/fby-total-lbs", "N", "total non-gravitational force, body y", N_PER_LBF)
FORCE_BODY_Z = Property("forces/fbz-total-lbs", "N", "total non-gravitational force, body z", N_PER_LBF)
THRUST = Property("propulsion/engine/thrust-lbs", "N", "engine thrust, along the body x axis", N_PER_LBF)

# -- wind and turbulence -----------------------------------------------------------------------
WIND_NORTH = Property("atmosphere/wind-north-fps", "m/s", "wind toward north", M_PER_FT)
WIND_EAST = Property("atmosphere/wind-east-fps", "m/s", "wind toward east", M_PER_FT)
WIND_DOWN = Property("atmosphere/wind-down-fps", "m/s", "wind toward the ground", M_PER_FT)
TURBULENCE_TYPE = Property("atmosphere/turb-type", "1", "turbulence model; 3 = Dryden, MIL-F-8785C")
TURBULENCE_SEED = Property("atmosphere/randomseed", "1", "seed of the turbulence draws")
TURBULENCE_W20 = Property("atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps", "m/s",
                          "MIL-F-8785C's W20: wind speed 20 ft (6.1 m) above ground", M_PER_FT)
TURBULENCE_SEVERITY = Property("atmosphere/turbulence/milspec/severity", "1",
                               "MIL-F-8785C probability-of-exceedance curve, 0 (off) .. 7")

# -- the autopilot (aircraft/uav20/Systems/autopilot.xml) ---------------------------------------
AP_ENGAGE = Property("ap/engage", "1", "1 = the autopilot flies, 0 = trim/pilot commands")
AP_NG_CMD = Property("ap/ng-cmd", "g", "commanded load factor normal to the velocity")
AP_BANK_CMD = Property("ap/bank-cmd-rad", "rad", "commanded wind-axis bank")
AP_THRUST_CMD = Property("ap/thrust-cmd-n", "N", "commanded thrust")
AP_NG_CMD_LIM = Property("ap/ng-cmd-lim", "g", "the load-factor command after the limits")
AP_BANK_CMD_LIM = Property("ap/bank-cmd-lim", "rad", "the bank command after the limit")
AP_THRUST_CMD_LIM = Property("ap/thrust-cmd-lim", "N", "the thrust command after the limits")
AP_NG_ACHIEVED = Property("ap/ng-achieved", "g", "(L + T sin alpha) / (m g), true value")
AP_NG_MEASURED = Property("ap/ng-measured", "g", "the load factor as the loops measure it")
AP_BANK_MEASURED = Property("ap/bank-measured-rad", "rad", "the wind-axis bank as the loops measure it")
AP_THRUST_ACHIEVED = Property("ap/thrust-achieved-lbf", "N", "engine thrust at the last FCS frame", N_PER_LBF)
AP_ELEVATOR_CMD = Property("ap/elevator-cmd-norm", "1", "autopilot elevator increment, -1..1")
AP_AILERON_CMD = Property("ap/aileron-cmd-norm", "1", "autopilot aileron increment, -1..1")
AP_RUDDER_CMD = Property("ap/rudder-cmd-norm", "1", "autopilot rudder increment, -1..1")
AP_THROTTLE_CMD = Property("ap/throttle-cmd-norm", "1", "autopilot throttle, 0..1")
AP_INTEGRATORS = tuple(Property(f"{pid}/initial-integrator-value", "1", f"integrator of {pid}")
                       for pid in ("ap/ng-pi", "ap/bank-i", "ap/beta-pi"))
# the control limits, set from the scenario's limits before the trim (the XML holds the paper's)
AP_LIMIT_NG_MIN = Property("ap/limit/ng-min", "g", "lowest load-factor command flown")
AP_LIMIT_NG_MAX = Property("ap/limit/ng-max", "g", "highest load-factor command flown")
AP_LIMIT_BANK_MAX = Property("ap/limit/bank-max-rad", "rad", "largest |bank| command flown")
AP_LIMIT_THRUST_MIN = Property("ap/limit/thrust-min-n", "N", "lowest thrust command flown")
AP_LIMIT_THRUST_MAX = Property("ap/limit/thrust-max-n", "N", "highest thrust command flown")
# reference values of the loops, the airframe's: read here for reports, tuned in the XML
AP_QBAR_REF = Property("ap/ref/qbar-psf", "Pa", "dynamic pressure the gains are tuned at", PA_PER_PSF)
AP_THROTTLE_PER_THRUST = Property("ap/ref/throttle-per-n", "1/N", "throttle per newton of thrust (1 / full thrust)")
# sensors: errors set from the scenario (sensing), sensed values read by tests
AP_SENSOR_ATTITUDE_SIGMA = Property("ap/sensor/attitude-sigma-rad", "rad", "roll/pitch white noise")
AP_SENSOR_PHI_BIAS = Property("ap/sensor/phi-bias-rad", "rad", "roll bias")
AP_SENSOR_THETA_BIAS = Property("ap/sensor/theta-bias-rad", "rad", "pitch bias")
AP_SENSOR_RATE_SIGMA = Property("ap/sensor/rate-sigma-rps", "rad/s", "body-rate white noise")
AP_SENSOR_AIRDATA_SIGMA = Property("ap/sensor/airdata-sigma-rad", "rad", "alpha/beta white noise")
AP_SENSOR_AIRSPEED_SIGMA = Property("ap/sensor/airspeed-sigma-fps", "m/s", "airspeed white noise", M_PER_FT)
AP_SENSOR_NG_SIGMA = Property("ap/sensor/ng-sigma", "g", "load-factor white noise")
AP_SENSED_PHI = Property("ap/sensed/phi-rad", "rad", "sensed roll")
AP_SENSED_THETA = Property("ap/sensed/theta-rad", "rad", "sensed pitch")
AP_SENSED_P = Property("ap/sensed/p-rad_sec", "rad/s", "sensed roll rate")
AP_SENSED_Q = Property("ap/sensed/q-rad_sec", "rad/s", "sensed pitch rate")
AP_SENSED_R = Property("ap/sensed/r-rad_sec", "rad/s", "sensed yaw rate")
AP_SENSED_ALPHA = Property("ap/sensed/alpha-rad", "rad", "sensed angle of attack")
AP_SENSED_BETA = Property("ap/sensed/beta-rad", "rad", "sensed sideslip")
AP_SENSED_AIRSPEED = Property("ap/sensed/vt-fps", "m/s", "sensed true airspeed", M_PER_FT)

# -- the airframe's declared envelope (<name>.xml, "ENVELOPE", from airframe.yaml) -------------
ENVELOPE_NG_MAX = Property("envelope/ng-max", "g", "positive limit load factor (structure)")
ENVELOPE_NG_MIN = Property("envelope/ng-min", "g", "negative limit load factor (structure)")
ENVELOPE_BANK_MAX = Property("envelope/bank-max-deg", "deg", "largest bank the autopilot is shown to hold")
ENVELOPE_THRUST_MAX = Property("envelope/thrust-max-n", "N", "the motor's full-throttle thrust")
ENVELOPE_PROPERTIES = (ENVELOPE_NG_MAX, ENVELOPE_NG_MIN, ENVELOPE_BANK_MAX, ENVELOPE_THRUST_MAX)
# declared only by a foreign aircraft's generated copy (foreign.py), so names and not catalog
# properties (the catalog's exist in every airframe): the alpha range [deg] its model has lift
# data for (beyond it JSBSim holds the tables' end values)
ALPHA_DATA_PROPERTIES = ("envelope/alpha-data-min-deg", "envelope/alpha-data-max-deg")


@dataclass(frozen=True)
class Surface:
    """A control surface as the plant's faults use it: its servo's stuck malfunction, its
    position, the pilot input, the other inputs of its command summer (trim, autopilot), and
    its command in radians (an FCS gain whose value is the full-scale deflection)."""

    stuck: Property
    position: Property
    pilot: Property
    others: tuple[Property, ...]
    command_rad: Property


def _surface(name: str, position: Property, pilot: Property, trim: Property, autopilot: Property) -> Surface:
    return Surface(Property(f"fcs/{name}-servo/malfunction/fail_stuck", "1", f"1 holds the {name} servo's output"),
                   position, pilot, (trim, autopilot),
                   Property(f"fcs/{name}-cmd-rad", "rad", f"summed {name} command in radians"))


SURFACES = {"aileron": _surface("aileron", AILERON, AILERON_PILOT_CMD, ROLL_TRIM_CMD, AP_AILERON_CMD),
            "elevator": _surface("elevator", ELEVATOR, ELEVATOR_CMD, PITCH_TRIM_CMD, AP_ELEVATOR_CMD),
            "rudder": _surface("rudder", RUDDER, RUDDER_PILOT_CMD, YAW_TRIM_CMD, AP_RUDDER_CMD)}

CATALOG: dict[str, Property] = {p.name: p for p in globals().copy().values() if isinstance(p, Property)}
CATALOG.update({p.name: p for p in AP_INTEGRATORS})
CATALOG.update({p.name: p for s in SURFACES.values() for p in (s.stuck, s.command_rad)})


class PropertyNodes:
    """The property nodes of one ``FGFDMExec``, looked up once each and read and written in SI.

    A property that the loaded model does not have raises KeyError (JSBSim would create it
    on a write and hide the typo)."""

    def __init__(self, fdm):
        self._manager = fdm.get_property_manager()
        self._nodes: dict[str, object] = {}

    def node(self, prop: Property):
        """The cached ``FGPropertyNode`` of ``prop``."""
        node = self._nodes.get(prop.name)
        if node is None:
            node = self._manager.get_node(prop.name)
            if node is None:
                raise KeyError(f"JSBSim property {prop.name!r} does not exist")
            self._nodes[prop.name] = node
        return node

    def get(self, prop: Property) -> float:
        """The value of ``prop`` in SI (its ``unit``)."""
        return self.node(prop).get_double_value() * prop.to_si

    def set(self, prop: Property, value: float) -> None:
        """Write ``value`` (SI) to ``prop``."""
        self.node(prop).set_double_value(float(value) * prop.from_si)

    def getter(self, prop: Property) -> Callable[[], float]:
        """A function returning ``prop`` in SI; the node's own bound method when no conversion
        is needed, so a loop pays nothing for going through the catalog."""
        read = self.node(prop).get_double_value
        if prop.to_si == 1.0:
            return read
        to_si = prop.to_si
        return lambda: read() * to_si

    def setter(self, prop: Property) -> Callable[[float], None]:
        """A function writing ``prop`` from SI."""
        write = self.node(prop).set_double_value
        if prop.to_si == 1.0:
            return write
        from_si = prop.from_si
        return lambda value: write(value * from_si)

    def raw_getter(self, prop: Property) -> Callable[[], float]:
        """The node's bound reader in JSBSim's unit, for per-step comparisons with thresholds
        converted once by :meth:`Property.to_jsbsim` (the per-step loop stays a bare call)."""
        return self.node(prop).get_double_value


def aircraft_root() -> Path:
    """The folder that contains ``aircraft/``: the package itself in a wheel, else the repo."""
    package = Path(__file__).resolve().parents[2]
    if (package / "aircraft" / AIRCRAFT).is_dir():
        return package
    return package.parents[1]


# -- the declared envelope, read from the airframe file --------------------------------------
@dataclass(frozen=True)
class Envelope:
    """What an airframe can take, as it declares it (SI, bank in degrees)."""

    n_g_max: float
    n_g_min: float
    bank_max_deg: float
    thrust_max_n: float
    source: str  # the file that declares it


def declared_envelope(folder: str | Path | None = None) -> Envelope:
    """The envelope the airframe in ``folder`` (default: the shipped uav20) declares in its
    ``<name>.xml`` (``envelope/*`` properties), read from the file without JSBSim. Raises
    AircraftLoadError if the file cannot be read or a declaration is missing or not finite."""
    folder = Path(folder) if folder is not None else aircraft_root() / "aircraft" / AIRCRAFT
    path = folder / f"{folder.name}.xml"
    try:
        stat = path.stat()
    except OSError as exc:
        raise AircraftLoadError(f"cannot read the envelope of {path}: {exc}") from exc
    return _read_envelope(str(path), stat.st_mtime_ns, stat.st_size)


@functools.lru_cache(maxsize=32)
def _read_envelope(path: str, _mtime_ns: int, _size: int) -> Envelope:
    try:
        elements = list(ET.parse(path).getroot().iter("property"))
    except (OSError, ET.ParseError) as exc:
        raise AircraftLoadError(f"cannot read the envelope of {path}: {exc}") from exc
    declared = {e.text.strip(): e.get("value") for e in elements if e.text and e.text.strip().startswith("envelope/")}
    values = []
    for prop in ENVELOPE_PROPERTIES:
        try:
            value = float(declared[prop.name]) * prop.to_si
        except (KeyError, TypeError, ValueError):
            value = math.nan
        if not math.isfinite(value):
            raise AircraftLoadError(f"{path}: no finite value declared for {prop.name} (got {declared.get(prop.name)!r})")
        values.append(value)
    return Envelope(*values, source=path)
