"""A JSBSim 6-DOF airframe (``aircraft/<name>``, default ``uav20``): loading, initial conditions,
trim, stepping, turbulence and an SI state readout. Every property it touches comes from the
catalog :mod:`uavform.plants.jsbsim.properties`, the one boundary where JSBSim's names and
English units are converted; everything here is SI, angles in degrees where the field name
says ``_deg``, radians otherwise.

Frames: local NED for velocities and forces, JSBSim Euler angles (ZYX from NED). The load
factor reported is aerodynamic lift / weight (``L / (m g)``), the n of the paper's drag (66);
thrust is along the body x axis, so in the 6-DOF airframe ``T sin(alpha)`` also carries weight.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from uavform.errors import AircraftLoadError, TrimError, UavformError
from uavform.plants.jsbsim import properties as props
from uavform.plants.jsbsim.properties import AIRCRAFT, Property, PropertyNodes, aircraft_root

# The banner is printed by the first FGFDMExec; this must be set before jsbsim creates one.
os.environ.setdefault("JSBSIM_DEBUG", "0")
import jsbsim  # noqa: E402

TRIM_FULL = 1   # straight flight: longitudinal + lateral (phi, aileron, rudder, beta)
TRIM_TURN = 5   # steady turn at ic/phi-deg (climbing turn with ic/gamma-deg)
# What JSBSim's "<axis> doesn't appear to be trimmable" means for this airframe.
_TRIM_HINTS = {
    "udot": "thrust cannot balance drag and weight: needs more than the motor's maximum or less than idle",
    "wdot": "lift cannot balance weight: the lift coefficient needed is beyond C_Lmax (stall)",
    "qdot": "the elevator cannot balance the pitching moment",
    "pdot": "the ailerons cannot balance the rolling moment",
    "rdot": "the rudder cannot balance the yawing moment",
}


# MIL-F-8785C's reference intensities (JSBSim's FGWinds notes): W20 of light, moderate and
# severe turbulence and the probability-of-exceedance curve ("severity") paired with each.
_TURBULENCE_SEVERITIES = ((7.62, 3), (15.24, 4), (22.86, 6))  # (W20 m/s, severity)


def airframe_folder(airframe: str | os.PathLike = AIRCRAFT) -> Path:
    """The folder of an airframe: a name of the shipped ones (``uav20``) or a folder path
    (anything with a path separator, or an existing folder) holding ``<folder name>.xml``."""
    text = os.fspath(airframe)
    path = Path(text)
    if os.sep in text or "/" in text or path.is_dir():
        return path
    return aircraft_root() / "aircraft" / text


def shipped_airframes() -> list[str]:
    """Names of the airframes in the repository's ``aircraft/`` folder."""
    root = aircraft_root() / "aircraft"
    return sorted(d.name for d in root.iterdir() if (d / f"{d.name}.xml").is_file())


class _CapturingLogger(jsbsim.FGLogger):
    """Collects JSBSim's log records (trim reasons, load errors) instead of printing them."""

    def __init__(self):
        super().__init__()
        self.records: list[str] = []
        self._current: list[str] = []

    def set_level(self, level):
        self._current = []

    def file_location(self, filename, line):
        self._current.append(f"{filename}:{line}: ")

    def message(self, message):
        self._current.append(message)

    def format(self, fmt):
        pass

    def flush(self):
        text = "".join(self._current).strip()
        if text:
            self.records.append(text)
        self._current = []

    def take(self) -> str:
        """Everything logged since the last call, one record per line."""
        text = "\n".join(self.records)
        self.records = []
        return text


def _logger() -> _CapturingLogger:
    # JSBSim loggers are thread-local: install one per thread, once.
    current = jsbsim.get_logger()
    if not isinstance(current, _CapturingLogger):
        current = _CapturingLogger()
        jsbsim.set_logger(current)
    return current


@dataclass(frozen=True)
class AirframeState:
    """Instantaneous state in SI units."""

    time_s: float
    altitude_m: float
    latitude_deg: float
    longitude_deg: float
    velocity_ned_mps: tuple[float, float, float]
    airspeed_mps: float
    phi_rad: float
    theta_rad: float
    psi_rad: float
    alpha_rad: float
    beta_rad: float
    gamma_rad: float
    p_rps: float
    q_rps: float
    r_rps: float
    load_factor: float          # aerodynamic lift / weight
    nz_body: float              # body-axis normal specific force / g (+1 in level flight)
    thrust_n: float
    throttle: float             # position after the spool lag, 0..1


@dataclass(frozen=True)
class TrimResult:
    """A trimmed steady state (SI, degrees) and the forces that hold it."""

    speed_mps: float            # true airspeed (= ground speed: trim is in still air)
    gamma_deg: float
    altitude_m: float
    alpha_deg: float
    beta_deg: float
    theta_deg: float
    phi_deg: float
    psi_deg: float
    turn_rate_dps: float        # heading rate psi-dot
    elevator_deg: float
    aileron_deg: float
    rudder_deg: float
    throttle: float
    thrust_n: float
    drag_n: float
    lift_n: float
    side_force_n: float
    load_factor: float          # aerodynamic lift / weight, the n of drag (66)
    weight_n: float             # m g with JSBSim's g at this altitude
    mass_kg: float
    rho_kgm3: float
    g_mps2: float
    velocity_ned_mps: tuple[float, float, float]
    force_ned_n: tuple[float, float, float]   # aerodynamic + thrust force (no gravity), NED


class Airframe:
    """One JSBSim airframe instance (a fresh ``FGFDMExec``; JSBSim cannot reload a model).

    ``dt`` is latched by the FCS filters at load time, so it is fixed per instance.
    """

    def __init__(self, dt: float = 1.0 / 120.0, aircraft_dir: str | os.PathLike | None = None,
                 airframe: str | os.PathLike = AIRCRAFT):
        """``airframe``: a shipped name or a folder (see :func:`airframe_folder`);
        ``aircraft_dir``: instead, a root folder holding ``aircraft/<airframe>/``."""
        self.dt = float(dt)
        self._log = _logger()
        self._log.take()
        if aircraft_dir is not None:
            folder = Path(aircraft_dir) / "aircraft" / os.fspath(airframe)
        else:
            folder = airframe_folder(airframe)
        self.folder = folder
        self.name = folder.name
        model_file = folder / f"{folder.name}.xml"
        root = folder.parent.parent if aircraft_dir is None else Path(aircraft_dir)
        try:
            self.fdm = jsbsim.FGFDMExec(str(root))
        except OSError as exc:  # JSBSim refuses a root folder that does not exist
            raise AircraftLoadError(f"cannot load {model_file}: {exc}") from exc
        self.fdm.set_dt(self.dt)
        try:
            # an absolute aircraft path: the folder need not sit in an aircraft/ tree
            self.fdm.set_aircraft_path(str(folder.parent.absolute()))
            loaded = self.fdm.load_model(folder.name)
        except jsbsim.BaseError as exc:
            raise AircraftLoadError(f"cannot load {model_file}: {exc} {self._log.take()}") from exc
        if not loaded:
            raise AircraftLoadError(f"cannot load {model_file}: {self._log.take() or 'JSBSim gave no reason'}")
        self._log.take()
        self.properties = PropertyNodes(self.fdm)

    # -- property access (SI, through the catalog) ------------------------------------
    def node(self, prop: Property):
        """The cached property node of ``prop``; KeyError if the model has no such property."""
        return self.properties.node(prop)

    def get(self, prop: Property) -> float:
        """``prop`` in SI."""
        return self.properties.get(prop)

    def set(self, prop: Property, value: float) -> None:
        """Write ``value`` (SI) to ``prop``."""
        self.properties.set(prop, value)

    # -- initial conditions and trim ----------------------------------------------------
    def set_initial_conditions(self, altitude_m: float, speed_mps: float, gamma_deg: float = 0.0,
                               chi_deg: float = 0.0, bank_deg: float = 0.0,
                               lat_deg: float = 0.0, lon_deg: float = 0.0) -> None:
        """Still-air IC (heading = track) and ``run_ic``; engines started."""
        set_ = self.set
        set_(props.IC_LATITUDE, lat_deg)
        set_(props.IC_LONGITUDE, lon_deg)
        set_(props.IC_ALTITUDE, altitude_m)
        set_(props.IC_AIRSPEED, speed_mps)
        set_(props.IC_GAMMA, gamma_deg)
        set_(props.IC_HEADING, chi_deg)
        set_(props.IC_BANK, bank_deg)
        set_(props.IC_SIDESLIP, 0.0)
        if not self.fdm.run_ic():
            raise UavformError(f"JSBSim rejected the initial condition: {self._log.take()}")
        set_(props.ENGINES_RUNNING, -1)

    def trim(self, speed_mps: float, gamma_deg: float = 0.0, bank_deg: float = 0.0,
             altitude_m: float = 80.0, chi_deg: float = 0.0,
             lat_deg: float = 0.0, lon_deg: float = 0.0) -> TrimResult:
        """Trim a steady state: straight (bank 0) or a coordinated, possibly climbing, turn at
        Euler bank ``bank_deg``. Raises TrimError naming the condition and JSBSim's reason."""
        condition = (f"V = {speed_mps:g} m/s, gamma = {gamma_deg:g} deg, bank = {bank_deg:g} deg, "
                     f"h = {altitude_m:g} m")
        self.set_initial_conditions(altitude_m, speed_mps, gamma_deg, chi_deg, bank_deg, lat_deg, lon_deg)
        self._log.take()
        mode = TRIM_TURN if bank_deg != 0.0 else TRIM_FULL
        try:
            # through the executive, which turns JSBSim's trim failure into TrimFailureError
            self.fdm[props.DO_SIMPLE_TRIM.name] = mode
        except jsbsim.TrimFailureError as exc:
            log = self._log.take().splitlines()
            # Keep JSBSim's verdicts ("Sorry, udot doesn't appear to be trimmable"), not the
            # iteration numbers it logs along the way.
            reason = " ".join(line for line in log if "trim" in line.lower()) or str(exc)
            hints = [hint for axis, hint in _TRIM_HINTS.items() if axis in reason]
            raise TrimError(f"cannot trim {condition}: {reason}"
                            + (f" ({'; '.join(hints)})" if hints else "")) from exc
        self._log.take()
        result = self.trim_result()
        # JSBSim's trim clips controls silently; a pinned control means no real trim.
        pinned = [name for name, value in (("throttle", self.get(props.THROTTLE_CMD)),
                                           ("pitch trim", self.get(props.PITCH_CMD_SUM)),
                                           ("roll trim", self.get(props.ROLL_CMD_SUM)),
                                           ("yaw trim", self.get(props.YAW_CMD_SUM)))
                  if abs(value) >= 1.0 - 1e-6]
        if pinned:
            raise TrimError(f"cannot trim {condition}: {', '.join(pinned)} at its limit")
        return result

    def trim_result(self) -> TrimResult:
        """The current state as a TrimResult (meaningful right after a trim)."""
        get = self.get
        g = get(props.GRAVITY)
        mass = get(props.MASS)
        lift = get(props.LIFT)
        return TrimResult(
            speed_mps=get(props.AIRSPEED),
            gamma_deg=get(props.GAMMA_DEG),
            altitude_m=get(props.ALTITUDE),
            alpha_deg=get(props.ALPHA_DEG),
            beta_deg=get(props.BETA_DEG),
            theta_deg=get(props.THETA_DEG),
            phi_deg=get(props.PHI_DEG),
            psi_deg=(get(props.PSI_DEG) + 180.0) % 360.0 - 180.0,
            turn_rate_dps=math.degrees(get(props.PSI_DOT)),
            elevator_deg=math.degrees(get(props.ELEVATOR)),
            aileron_deg=math.degrees(get(props.AILERON)),
            rudder_deg=math.degrees(get(props.RUDDER)),
            throttle=get(props.THROTTLE),
            thrust_n=self.thrust_n(),
            drag_n=get(props.DRAG),
            lift_n=lift,
            side_force_n=get(props.SIDE_FORCE),
            load_factor=lift / (mass * g),
            weight_n=mass * g,
            mass_kg=mass,
            rho_kgm3=get(props.RHO),
            g_mps2=g,
            velocity_ned_mps=tuple(map(float, self.velocity_ned())),
            force_ned_n=tuple(map(float, self.force_ned())),
        )

    # -- running and readout ------------------------------------------------------------
    def step(self) -> None:
        """Advance one time step (one ``FGFDMExec.run``)."""
        if not self.fdm.run():
            raise UavformError("JSBSim stopped the simulation")

    def set_turbulence(self, wind_at_20ft_mps: float, seed: int) -> None:
        """Switch on JSBSim's Dryden turbulence (MIL-F-8785C, ``turb-type`` 3) of intensity
        W20 = ``wind_at_20ft_mps``, drawn from ``seed``.

        Below 1000 ft (305 m) above ground the milspec model takes its intensities from W20
        alone; above 2000 ft from the probability-of-exceedance curve ("severity"), and in
        between it blends the two. The severity is the one the milspec pairs with the nearest
        of its reference W20 (light 7.6, moderate 15.2, severe 22.9 m/s), so both describe
        the same turbulence at any altitude."""
        severity = min(_TURBULENCE_SEVERITIES, key=lambda ref: abs(ref[0] - wind_at_20ft_mps))[1]
        self.set(props.TURBULENCE_SEED, seed)
        self.set(props.TURBULENCE_TYPE, 3)
        self.set(props.TURBULENCE_W20, wind_at_20ft_mps)
        self.set(props.TURBULENCE_SEVERITY, severity)

    def thrust_n(self) -> float:
        """Engine thrust [N] after the motor's spool lag."""
        return self.get(props.THRUST)

    def velocity_ned(self) -> np.ndarray:
        """Inertial velocity in local NED [m/s]."""
        return np.array([self.get(props.V_NORTH), self.get(props.V_EAST), self.get(props.V_DOWN)])

    def body_to_ned(self) -> np.ndarray:
        """Rotation matrix from body to local NED axes (ZYX Euler angles)."""
        phi, theta, psi = self.get(props.PHI), self.get(props.THETA), self.get(props.PSI)
        cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                                  math.cos(psi), math.sin(psi))
        return np.array([
            [ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
            [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp],
            [-st, sf * ct, cf * ct],
        ])

    def force_ned(self) -> np.ndarray:
        """Aerodynamic + propulsive force (everything but gravity) in NED, newtons."""
        body = np.array([self.get(props.FORCE_BODY_X), self.get(props.FORCE_BODY_Y),
                         self.get(props.FORCE_BODY_Z)])
        return self.body_to_ned() @ body

    def state(self) -> AirframeState:
        """The current state in SI."""
        get = self.get
        mass = get(props.MASS)
        g = get(props.GRAVITY)
        return AirframeState(
            time_s=get(props.SIM_TIME),
            altitude_m=get(props.ALTITUDE),
            latitude_deg=get(props.LATITUDE_GEODETIC),
            longitude_deg=get(props.LONGITUDE),
            velocity_ned_mps=tuple(map(float, self.velocity_ned())),
            airspeed_mps=get(props.AIRSPEED),
            phi_rad=get(props.PHI),
            theta_rad=get(props.THETA),
            psi_rad=get(props.PSI),
            alpha_rad=get(props.ALPHA),
            beta_rad=get(props.BETA),
            gamma_rad=get(props.GAMMA),
            p_rps=get(props.ROLL_RATE),
            q_rps=get(props.PITCH_RATE),
            r_rps=get(props.YAW_RATE),
            load_factor=get(props.LIFT) / (mass * g),
            nz_body=get(props.NZ_BODY),
            thrust_n=self.thrust_n(),
            throttle=get(props.THROTTLE),
        )

    def inertia_kgm2(self) -> dict[str, float]:
        """Ixx, Iyy, Izz, Ixz about the CG (JSBSim's positive-integral Ixz)."""
        return {"ixx": self.get(props.IXX), "iyy": self.get(props.IYY),
                "izz": self.get(props.IZZ), "ixz": self.get(props.IXZ)}


def trim_condition(speed_mps: float, gamma_deg: float = 0.0, bank_deg: float = 0.0,
                   altitude_m: float = 80.0, chi_deg: float = 0.0, dt: float = 1.0 / 120.0,
                   aircraft_dir: str | os.PathLike | None = None,
                   airframe: str | os.PathLike = AIRCRAFT) -> TrimResult:
    """Trim a fresh airframe at one steady state (see :meth:`Airframe.trim`)."""
    return Airframe(dt=dt, aircraft_dir=aircraft_dir, airframe=airframe).trim(
        speed_mps, gamma_deg, bank_deg, altitude_m, chi_deg)
