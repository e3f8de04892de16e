"""A JSBSim 6-DOF airframe (``aircraft/<name>``, default ``uav20``): loading, initial conditions, trim, stepping
and an SI state readout. This module is the one boundary where JSBSim's English units are
converted (with the constants of :mod:`uavform.plants.jsbsim.units`); everything it returns is SI, angles
in degrees where the field name says ``_deg``, radians otherwise.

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
from uavform.plants.jsbsim.units import FT_TO_M, LBF_TO_N, M_TO_FT, SLUG_TO_KG, SLUGFT2_TO_KGM2, SLUGFT3_TO_KGM3

# The banner is printed by the first FGFDMExec; this must be set before jsbsim creates one.
os.environ.setdefault("JSBSIM_DEBUG", "0")
import jsbsim  # noqa: E402

AIRCRAFT = "uav20"   # the default airframe, the paper's constants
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


def aircraft_root() -> Path:
    """The folder that contains ``aircraft/``: the package itself in a wheel, else the repo."""
    package = Path(__file__).resolve().parents[2]
    if (package / "aircraft" / AIRCRAFT).is_dir():
        return package
    return package.parents[1]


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
        self._nodes: dict[str, jsbsim.FGPropertyNode] = {}
        self._pm = self.fdm.get_property_manager()

    # -- property access -------------------------------------------------------------
    def node(self, name: str):
        """The cached property node ``name``; raises KeyError if the model has no such property
        (a typo would otherwise silently create a new one)."""
        node = self._nodes.get(name)
        if node is None:
            node = self._pm.get_node(name)
            if node is None:
                raise KeyError(f"JSBSim property {name!r} does not exist")
            self._nodes[name] = node
        return node

    def get(self, name: str) -> float:
        return self.node(name).get_double_value()

    def set(self, name: str, value: float) -> None:
        self.node(name).set_double_value(float(value))

    # -- initial conditions and trim ----------------------------------------------------
    def set_initial_conditions(self, altitude_m: float, speed_mps: float, gamma_deg: float = 0.0,
                               chi_deg: float = 0.0, bank_deg: float = 0.0,
                               lat_deg: float = 0.0, lon_deg: float = 0.0) -> None:
        """Still-air IC (heading = track) and ``run_ic``; engines started."""
        fdm = self.fdm
        fdm["ic/lat-geod-deg"] = lat_deg
        fdm["ic/long-gc-deg"] = lon_deg
        fdm["ic/h-sl-ft"] = altitude_m * M_TO_FT
        fdm["ic/vt-fps"] = speed_mps * M_TO_FT
        fdm["ic/gamma-deg"] = gamma_deg
        fdm["ic/psi-true-deg"] = chi_deg
        fdm["ic/phi-deg"] = bank_deg
        fdm["ic/beta-deg"] = 0.0
        if not fdm.run_ic():
            raise UavformError(f"JSBSim rejected the initial condition: {self._log.take()}")
        fdm["propulsion/set-running"] = -1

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
            self.fdm["simulation/do_simple_trim"] = mode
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
        pinned = [name for name, value in (("throttle", self.get("fcs/throttle-cmd-norm")),
                                           ("pitch trim", self.get("fcs/pitch-cmd-sum")),
                                           ("roll trim", self.get("fcs/roll-cmd-sum")),
                                           ("yaw trim", self.get("fcs/yaw-cmd-sum")))
                  if abs(value) >= 1.0 - 1e-6]
        if pinned:
            raise TrimError(f"cannot trim {condition}: {', '.join(pinned)} at its limit")
        return result

    def trim_result(self) -> TrimResult:
        """The current state as a TrimResult (meaningful right after a trim)."""
        g = self.get("accelerations/gravity-ft_sec2") * FT_TO_M
        mass = self.get("inertia/mass-slugs") * SLUG_TO_KG
        lift = self.get("forces/fwz-aero-lbs") * LBF_TO_N
        return TrimResult(
            speed_mps=self.get("velocities/vt-fps") * FT_TO_M,
            gamma_deg=self.get("flight-path/gamma-deg"),
            altitude_m=self.get("position/h-sl-ft") * FT_TO_M,
            alpha_deg=self.get("aero/alpha-deg"),
            beta_deg=self.get("aero/beta-deg"),
            theta_deg=self.get("attitude/theta-deg"),
            phi_deg=self.get("attitude/phi-deg"),
            psi_deg=(self.get("attitude/psi-deg") + 180.0) % 360.0 - 180.0,
            turn_rate_dps=math.degrees(self.get("velocities/psidot-rad_sec")),
            elevator_deg=math.degrees(self.get("fcs/elevator-pos-rad")),
            aileron_deg=math.degrees(self.get("fcs/left-aileron-pos-rad")),
            rudder_deg=math.degrees(self.get("fcs/rudder-pos-rad")),
            throttle=self.get("fcs/throttle-pos-norm"),
            thrust_n=self.thrust_n(),
            drag_n=self.get("forces/fwx-aero-lbs") * LBF_TO_N,
            lift_n=lift,
            side_force_n=self.get("forces/fwy-aero-lbs") * LBF_TO_N,
            load_factor=lift / (mass * g),
            weight_n=mass * g,
            mass_kg=mass,
            rho_kgm3=self.get("atmosphere/rho-slugs_ft3") * SLUGFT3_TO_KGM3,
            g_mps2=g,
            velocity_ned_mps=tuple(map(float, self.velocity_ned())),
            force_ned_n=tuple(map(float, self.force_ned())),
        )

    # -- running and readout ------------------------------------------------------------
    def step(self) -> None:
        """Advance one time step (one ``FGFDMExec.run``)."""
        if not self.fdm.run():
            raise UavformError("JSBSim stopped the simulation")

    def thrust_n(self) -> float:
        return self.get("propulsion/engine/thrust-lbs") * LBF_TO_N

    def velocity_ned(self) -> np.ndarray:
        return np.array([self.get("velocities/v-north-fps"), self.get("velocities/v-east-fps"),
                         self.get("velocities/v-down-fps")]) * FT_TO_M

    def body_to_ned(self) -> np.ndarray:
        """Rotation matrix from body to local NED axes (ZYX Euler angles)."""
        phi, theta, psi = (self.get("attitude/phi-rad"), self.get("attitude/theta-rad"),
                           self.get("attitude/psi-rad"))
        cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                                  math.cos(psi), math.sin(psi))
        return np.array([
            [ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
            [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp],
            [-st, sf * ct, cf * ct],
        ])

    def force_ned(self) -> np.ndarray:
        """Aerodynamic + propulsive force (everything but gravity) in NED, newtons."""
        body = np.array([self.get("forces/fbx-total-lbs"), self.get("forces/fby-total-lbs"),
                         self.get("forces/fbz-total-lbs")]) * LBF_TO_N
        return self.body_to_ned() @ body

    def state(self) -> AirframeState:
        mass = self.get("inertia/mass-slugs") * SLUG_TO_KG
        g = self.get("accelerations/gravity-ft_sec2") * FT_TO_M
        return AirframeState(
            time_s=self.get("simulation/sim-time-sec"),
            altitude_m=self.get("position/h-sl-ft") * FT_TO_M,
            latitude_deg=self.get("position/lat-geod-deg"),
            longitude_deg=self.get("position/long-gc-deg"),
            velocity_ned_mps=tuple(map(float, self.velocity_ned())),
            airspeed_mps=self.get("velocities/vt-fps") * FT_TO_M,
            phi_rad=self.get("attitude/phi-rad"),
            theta_rad=self.get("attitude/theta-rad"),
            psi_rad=self.get("attitude/psi-rad"),
            alpha_rad=self.get("aero/alpha-rad"),
            beta_rad=self.get("aero/beta-rad"),
            gamma_rad=self.get("flight-path/gamma-rad"),
            p_rps=self.get("velocities/p-rad_sec"),
            q_rps=self.get("velocities/q-rad_sec"),
            r_rps=self.get("velocities/r-rad_sec"),
            load_factor=self.get("forces/fwz-aero-lbs") * LBF_TO_N / (mass * g),
            nz_body=self.get("accelerations/Nz"),
            thrust_n=self.thrust_n(),
            throttle=self.get("fcs/throttle-pos-norm"),
        )

    def inertia_kgm2(self) -> dict[str, float]:
        """Ixx, Iyy, Izz, Ixz about the CG (JSBSim's positive-integral Ixz)."""
        return {k: self.get(f"inertia/{k}-slugs_ft2") * SLUGFT2_TO_KGM2
                for k in ("ixx", "iyy", "izz", "ixz")}


def trim_condition(speed_mps: float, gamma_deg: float = 0.0, bank_deg: float = 0.0,
                   altitude_m: float = 80.0, chi_deg: float = 0.0, dt: float = 1.0 / 120.0,
                   aircraft_dir: str | os.PathLike | None = None,
                   airframe: str | os.PathLike = AIRCRAFT) -> TrimResult:
    """Trim a fresh airframe at one steady state (see :meth:`Airframe.trim`)."""
    return Airframe(dt=dt, aircraft_dir=aircraft_dir, airframe=airframe).trim(
        speed_mps, gamma_deg, bank_deg, altitude_m, chi_deg)
