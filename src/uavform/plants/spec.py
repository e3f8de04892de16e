"""What a plant is built from, resolved once per run: the scenario's airframe choice made
concrete (:class:`ResolvedAirframe`: its folder, fitted polar, constants, declared envelope)
and the :class:`PlantSpec` every level is constructed with, ``Plant(spec, wind, seed)``.

The scenario (``uavform.config``) is pure data; everything here reads the airframe's files
(and, for a polar or a generated airframe, runs JSBSim), so it is done once, when a run is
set up (``uavform.setup.resolve``), and only as far as the run needs it: the paper's
scenarios state every point-mass constant, so a double-integrator or point-mass run of them
never loads JSBSim.
"""

from __future__ import annotations

import types
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from uavform.config.constants import AirframeConstants, ControlLimits
from uavform.errors import AircraftLoadError, InputError

SHIPPED_DEFAULT = "uav20"


class ResolvedAirframe:
    """The scenario's ``airframe`` section resolved: each value computed on first use and then
    kept, so a run (and a comparison's levels, which share it) fits a polar or generates an
    airframe at most once."""

    def __init__(self, section):
        """``section``: the scenario's :class:`~uavform.config.scenario.Airframe`."""
        self.section = section
        self._roll_in: dict = {}  # level, or (level, limits), to seconds

    def roll_in_s(self, level: str, measure, limits=None) -> float:
        """The airframe's roll-in time at ``level``, s: ``measure(level)`` the first time it is
        asked for (for another airframe than the uav20 a short JSBSim flight), then kept, per
        ``limits`` where given (the flight steps to the limits' level turn: UAVs sharing an
        airframe with limits of their own are measured each with theirs)."""
        key = level if limits is None else (level, limits)
        if key not in self._roll_in:
            self._roll_in[key] = float(measure(level))
        return self._roll_in[key]

    @property
    def name(self) -> str:
        """The airframe as the scenario names it (a shipped name or a folder)."""
        return self.section.jsbsim

    @property
    def is_shipped_default(self) -> bool:
        """The shipped uav20 without overrides: known without reading or generating anything."""
        return self.section.jsbsim == SHIPPED_DEFAULT and not self.section.params

    @cached_property
    def folder(self) -> Path:
        """The folder of the airframe the 6-DOF level loads (generated when ``params`` is set)."""
        # deferred for start-up time: generating an airframe imports the whole toolchain
        from uavform.airframes.polar import materialize  # noqa: PLC0415

        return materialize(self.section.jsbsim, self.section.params)

    @cached_property
    def own_constants(self) -> AirframeConstants:
        """The airframe's own mass, wing area and fitted polar (k_n = 1: k_d is its k)."""
        # deferred for start-up time: the fit trims the airframe in JSBSim
        from uavform.airframes.polar import fit_polar  # noqa: PLC0415

        fit = fit_polar(self.folder)
        return AirframeConstants(mass_kg=fit.mass_kg, wing_area_m2=fit.wing_area_m2, cd0=fit.cd0, k_d=fit.k,
                                 k_n=1.0, rho_kgm3=self.section.rho_kgm3, g_mps2=self.section.g_mps2)

    @cached_property
    def constants(self) -> AirframeConstants:
        """The point-mass constants the run flies: the scenario's where stated, else the airframe's."""
        af = self.section
        return af.constants(self.own_constants if af.follows_airframe() else None)

    @cached_property
    def envelope(self):
        """What the airframe declares it can take (:class:`~uavform.plants.jsbsim.properties.Envelope`)."""
        # deferred for start-up time: only a non-default airframe needs the toolchain
        from uavform.plants.jsbsim.properties import declared_envelope  # noqa: PLC0415

        af = self.section
        if self.is_shipped_default:
            return declared_envelope()   # read from its XML without JSBSim
        from uavform.airframes.foreign import resolve_folder  # noqa: PLC0415 (the toolchain: only for another airframe)
        from uavform.airframes.build import envelope  # noqa: PLC0415 (the toolchain: only for another airframe)
        from uavform.airframes.params import PARAMETER_FILE, load_params  # noqa: PLC0415 (the toolchain: only for another airframe)

        folder = resolve_folder(af.jsbsim)
        return (envelope(load_params(folder / PARAMETER_FILE, af.params), str(folder / PARAMETER_FILE))
                if af.params else declared_envelope(folder))


def check_airframe(scenario, source="<scenario>") -> ResolvedAirframe:
    """The scenario's airframe, resolved, once it is checked: it exists, its parameter
    overrides are fields of its parameter file, and the scenario's limits are within the
    envelope it declares; else InputError."""
    af = scenario.airframe
    if not (af.jsbsim == SHIPPED_DEFAULT and not af.params):
        # deferred for start-up time: the shipped default needs no lookup (and no JSBSim import)
        from uavform.plants.jsbsim.airframe import shipped_airframes  # noqa: PLC0415
        from uavform.airframes.foreign import resolve_folder  # noqa: PLC0415
        from uavform.airframes.params import PARAMETER_FILE, load_params  # noqa: PLC0415

        try:   # a foreign aircraft (JSBSim's library, a folder without airframe.yaml): its generated copy
            folder = resolve_folder(af.jsbsim)
        except AircraftLoadError as exc:
            raise InputError(source, "airframe.jsbsim",
                             f"an aircraft the testbed can fly; refused: {exc} (got {af.jsbsim!r})") from None
        if not (folder / f"{folder.name}.xml").is_file():
            raise InputError(source, "airframe.jsbsim", f"a shipped airframe ({', '.join(shipped_airframes())}), "
                                                        f"an aircraft of JSBSim's library "
                                                        f"or a folder holding <name>/<name>.xml (got {af.jsbsim!r})")
        if af.params:
            if not (folder / PARAMETER_FILE).is_file():
                raise InputError(source, "airframe.params",
                                 f"an airframe with a parameter file ({folder / PARAMETER_FILE})")
            load_params(folder / PARAMETER_FILE, af.params)
    resolved = ResolvedAirframe(af)
    check_envelope(scenario.limits, resolved, source)
    check_stated_constants(scenario, source)
    return resolved


def check_uav_airframes(scenario, source="<scenario>", shared: ResolvedAirframe | None = None) -> tuple | None:
    """A mixed formation's airframes, one per UAV (None for a scenario whose UAVs all fly the
    scenario's airframe and limits), each checked as :func:`check_airframe` checks the
    scenario's, against that UAV's limits (InputError at ``uavs[i].airframe`` / ``uavs[i].limits``);
    UAVs with the same section share one resolution, and ``shared`` is the scenario's own."""
    if not getattr(scenario, "mixed", False):   # a study's checked sections have no UAVs
        return None
    resolved: dict[str, ResolvedAirframe] = {}
    out = []
    for i, uav in enumerate(scenario.uavs):
        section, limits = scenario.uav_airframe(i), scenario.uav_limits(i)
        key = section.model_dump_json()
        if key not in resolved:
            resolved[key] = (shared if shared is not None and section == scenario.airframe
                             else ResolvedAirframe(section))
        where = f"uavs[{i}]"
        try:
            check_airframe(types.SimpleNamespace(airframe=section, limits=limits), source)
        except InputError as exc:
            field = exc.field.replace("airframe.", f"{where}.airframe.").replace("limits.", f"{where}.limits.")
            raise InputError(source, field, exc.expected) from None
        out.append(resolved[key])
    return tuple(out)


STATED_TOLERANCE = 0.01  # relative: a stated mass or wing area within 1 % is the airframe's own


def _mass_and_area(folder: Path, overrides: dict | None = None) -> tuple[float, float] | None:
    """An airframe's mass (its components' sum) and wing area, from its parameter file
    (None: it has none, an XML-only airframe)."""
    from uavform.airframes.params import PARAMETER_FILE, load_params  # noqa: PLC0415 (start-up time)

    if not (folder / PARAMETER_FILE).is_file():
        return None
    params = load_params(folder / PARAMETER_FILE, overrides)
    return params.mass_kg, params.wing_area_m2


def check_stated_constants(sc, source="<scenario>") -> None:
    """A scenario that states point-mass constants (``mass_kg``, ``wing_area_m2``) of one
    aircraft and names another as its 6-DOF airframe (``airframe.jsbsim``, or ``params`` that
    change its mass) would fly the guidance and the point mass with the first and the 6-DOF
    with the second: refused, naming both, unless ``constants: stated``."""
    af = sc.airframe
    stated = {name: getattr(af, name) for name in ("mass_kg", "wing_area_m2") if getattr(af, name) is not None}
    if not stated or af.stated_constants == "stated" or (af.jsbsim == "uav20" and not af.params):
        return  # nothing stated, meant as stated, or the shipped default whose constants the paper's are
    from uavform.plants.jsbsim.airframe import airframe_folder, shipped_airframes  # noqa: PLC0415 (start-up time)

    from uavform.airframes.foreign import resolve_folder  # noqa: PLC0415 (start-up time)

    own = _mass_and_area(resolve_folder(af.jsbsim), af.params)
    if own is None:
        return
    own_values = dict(zip(("mass_kg", "wing_area_m2"), own))
    if all(abs(v - own_values[k]) <= STATED_TOLERANCE * own_values[k] for k, v in stated.items()):
        return
    whose = [name for name in shipped_airframes()
             if (theirs := _mass_and_area(airframe_folder(name))) is not None
             and all(abs(v - dict(zip(("mass_kg", "wing_area_m2"), theirs))[k]) <= STATED_TOLERANCE * v
                     for k, v in stated.items())]
    said = ", ".join(f"{k} = {v:g}" for k, v in stated.items())
    of = f" ({whose[0]}'s)" if whose else ""
    flown = f"{af.jsbsim}" + (" with its params" if af.params else "")
    raise InputError(source, "airframe.jsbsim",
                     f"the airframe whose point-mass constants the scenario states: it states {said}{of}, "
                     f"but the 6-DOF airframe is {flown} ({own[0]:g} kg, {own[1]:g} m^2); leave airframe.mass_kg, "
                     f"wing_area_m2, cd0 and k_d unset to follow {af.jsbsim}, or set airframe.constants: stated "
                     f"to fly the stated ones with it (got {af.jsbsim!r})")


def check_envelope(limits, airframe: ResolvedAirframe, source="<scenario>") -> None:
    """Refuse scenario ``limits`` the 6-DOF airframe cannot honour (beyond what it declares)."""
    try:
        env = airframe.envelope
    except AircraftLoadError as exc:
        raise InputError(source, "airframe.jsbsim", f"an airframe that declares its envelope ({exc})") from None
    lim = limits
    declared = f"{airframe.name}'s envelope, {Path(env.source).name}"
    for field, value, within, bound in (
            ("n_g_max", lim.n_g_max, lim.n_g_max <= env.n_g_max, f"at most {env.n_g_max:g} g, the airframe's positive limit load factor"),
            ("n_g_min", lim.n_g_min, lim.n_g_min >= env.n_g_min, f"at least {env.n_g_min:g} g, the airframe's negative limit load factor"),
            ("bank_max_deg", lim.bank_max_deg, lim.bank_max_deg <= env.bank_max_deg,
             f"at most {env.bank_max_deg:g} deg, the largest bank the airframe's autopilot holds"),
            ("thrust_max_n", lim.thrust_max_n, lim.thrust_max_n <= env.thrust_max_n,
             f"at most {env.thrust_max_n:g} N, the airframe's full-throttle thrust")):
        if not within:
            raise InputError(source, f"limits.{field}", f"{bound} ({declared}) (got {value})")


@dataclass(frozen=True, eq=False)
class PlantSpec:
    """Everything a plant is built from: the UAVs' initial states, the time steps, the
    resolved airframe and limits, the autopilots' sensing and the 6-DOF turbulence. Every
    level is constructed as ``Plant(spec, wind, seed)``."""

    level: str
    uavs: tuple  # the scenario's UAV entries (id, position_m, speed_mps, gamma_deg, chi_deg)
    positions_m: np.ndarray  # (n,3) initial positions [north, east, up]
    velocities_mps: np.ndarray  # (n,3) initial inertial velocities
    integration_step_s: float  # RK4 step of the idealized plants
    jsbsim_rate_hz: float
    limits: ControlLimits
    airframe: ResolvedAirframe
    sensing: object  # the scenario's Sensing section (the 6-DOF autopilots' sensors)
    wind_at_20ft_mps: float  # the 6-DOF Dryden turbulence's W20 (0: none)
    # a mixed formation: each UAV's resolved airframe and limits (None: every UAV flies the above)
    uav_airframes: tuple | None = None
    uav_limits: tuple | None = None

    @classmethod
    def of(cls, scenario, level: str, airframe: ResolvedAirframe | None = None,
           uav_airframes: tuple | None = None) -> "PlantSpec":
        """The spec of ``scenario`` at ``level`` (``airframe``: one resolved already, to share it;
        ``uav_airframes``: a mixed formation's, resolved already)."""
        airframe = airframe if airframe is not None else ResolvedAirframe(scenario.airframe)
        uav_limits = None
        if scenario.mixed:
            if uav_airframes is None:
                uav_airframes = tuple(airframe if scenario.uav_airframe(i) == scenario.airframe
                                      else ResolvedAirframe(scenario.uav_airframe(i)) for i in range(scenario.n_uav))
            uav_limits = tuple(scenario.uav_limits(i).to_control_limits() for i in range(scenario.n_uav))
        return cls(level=level, uavs=tuple(scenario.uavs), positions_m=scenario.initial_positions(),
                   velocities_mps=scenario.initial_velocities(), integration_step_s=scenario.timing.integration_step_s,
                   jsbsim_rate_hz=scenario.timing.jsbsim_rate_hz, limits=scenario.limits.to_control_limits(),
                   airframe=airframe, sensing=scenario.sensing, wind_at_20ft_mps=scenario.turbulence.wind_at_20ft_mps,
                   uav_airframes=uav_airframes, uav_limits=uav_limits)

    @property
    def mixed(self) -> bool:
        """Whether the UAVs fly airframes or limits of their own (a mixed formation)."""
        return self.uav_airframes is not None

    def airframe_of(self, i: int) -> ResolvedAirframe:
        """UAV ``i``'s resolved airframe."""
        return self.airframe if self.uav_airframes is None else self.uav_airframes[i]

    def limits_of(self, i: int) -> ControlLimits:
        """UAV ``i``'s control limits."""
        return self.limits if self.uav_limits is None else self.uav_limits[i]

    @property
    def n(self) -> int:
        """The number of UAVs."""
        return len(self.uavs)

    @property
    def uav_ids(self) -> list[int]:
        """The UAV ids, in the order of every per-UAV array."""
        return [u.id for u in self.uavs]

    def initial_positions(self) -> np.ndarray:
        """Initial positions (n, 3) [north, east, up] m (a copy)."""
        return self.positions_m.copy()

    def initial_velocities(self) -> np.ndarray:
        """Initial inertial velocities (n, 3) m/s (a copy)."""
        return self.velocities_mps.copy()


def as_spec(spec_or_scenario, level: str) -> PlantSpec:
    """A :class:`PlantSpec` as given, or that of a scenario (plants built as before, from one)."""
    if isinstance(spec_or_scenario, PlantSpec):
        return spec_or_scenario
    return PlantSpec.of(spec_or_scenario, level)


def airframe_constants(section) -> AirframeConstants:
    """The point-mass constants of a scenario's ``airframe`` section, resolved (a run reads
    them from its setup instead, resolved once)."""
    return ResolvedAirframe(section).constants
