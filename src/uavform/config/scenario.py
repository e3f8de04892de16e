"""Scenario files: schema, loading and validation.

A scenario holds everything one run needs: the UAVs' initial states, the communication
graph, the formation offsets, the reference, the obstacles, the law's weights and radii,
the control limits, the point-mass airframe constants, the wind, the time steps and the
readings (the named interpretations of the paper's ambiguities).

Validation uses pydantic (strict types, unknown keys rejected, no NaN/inf) for the shape
of the file, then checks that need several fields at once: the graph (connected, undirected,
ids that exist), offsets per UAV, the paper's weight condition (21), that nobody starts
inside a collision region (as the law's distance reading defines it), and that a run's size
stays bounded. Repeated YAML keys are rejected rather than silently overwritten. Every failure is an :class:`~uavform.errors.InputError` naming
the file, the field and what was expected.

Pure data: this module imports nothing of the laws, plants or simulation. What a scenario's
names mean (its law and params, its airframe's files, fitted polar and envelope) is looked up
when the scenario is resolved for a run (:func:`uavform.setup.resolve`), which checks them with
the same one-line errors; ``uavform.load_scenario`` loads and checks both.

A scenario file may name a ``base:`` scenario file (relative to itself; a complete scenario,
checked on its own) and give only what differs: its sections are laid over the base's key by
key. A ``formation:`` section (``n``, ``shape``, ``graph``, ``spacing_m``, ...; see
:class:`Formation`) generates the UAVs, the graph and the offsets at load time
(config/generators.py); the scenario a run records is the expanded one. See docs/studies.md.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Annotated, ClassVar, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_serializer, model_validator

from uavform.config.faults import Faults, check_fault_events
from uavform.config.generators import GRAPHS, SHAPES, generated_structure
from uavform.config.ranges import (FORMATION_OFFSET, AirDensity, AirPosition, AirspeedSigma, AngleSigma,
                                   BankLimit, DetectionRadius, DrydenW20, Duration, FormationOffset, GnssRate, Gravity,
                                   GuidanceRate, Heading, FlightPathAngle, InducedDrag, IntegrationStep,
                                   JsbsimRate, Latency, LinkRate, LoadFactorEffect, LoadFactorMax,
                                   LoadFactorMin, LoadFactorSigma, Mass, MeanWind, ObjectSigma,
                                   ObjectSigmaPerM, ObstaclePosition, ObstacleRadius, PositionSigma,
                                   Probability, ProbabilityNonzero, Range, RateSigma, SafeRadius, SensorRange, Speed,
                                   ThrustMax,
                                   ThrustMin, TurbulenceHold, TurbulenceSigma, UavRadius, Velocity,
                                   VelocitySigma, WingArea, ZeroLiftDrag)
from uavform.errors import InputError, UavformError
# the shared schema helpers, importable from here as before
from uavform.schema import Strict, load_yaml, validate_file_model  # noqa: F401
from uavform.config.constants import PAPER_LIMITS, AirframeConstants, ControlLimits

# Every physical quantity has its plausible range in config/ranges.py (documented in
# docs/scenario.md). Laplacian entries are not physical: they are bounded only so that their
# squares and sums stay finite floats (1e308 passed as finite, then overflowed to inf).
MAX_MAGNITUDE = 1e7
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
Bounded = Annotated[float, Field(ge=-MAX_MAGNITUDE, le=MAX_MAGNITUDE, allow_inf_nan=False)]
MAX_GENERATED_UAVS = 1000  # a formation section's n: beyond it the n x n law would not finish


class UAV(Strict):
    """One UAV's id and initial state: position [north, east, up] m, speed, flight-path angle and
    heading; in a mixed formation also its own ``airframe`` (a whole ``airframe`` section: the
    6-DOF model and its point-mass constants) and its own ``limits`` (fields replacing the
    scenario's), each unset for the scenario's."""

    id: Annotated[int, Field(ge=0)]
    position_m: AirPosition
    speed_mps: Speed
    gamma_deg: FlightPathAngle = 0.0
    chi_deg: Heading = 0.0
    airframe: "Airframe | None" = None
    limits: "UavLimits | None" = None

    @model_serializer(mode="wrap")
    def _unset_left_out(self, handler):
        # a UAV that names no airframe or limits of its own dumps as before (run folders, digests)
        data = handler(self)
        for key in ("airframe", "limits"):
            if data.get(key) is None:
                data.pop(key, None)
        return data


class Graph(Strict):
    """Undirected communication graph: an edge list of UAV ids, or a Laplacian matrix."""

    edges: list[Annotated[list[int], Field(min_length=2, max_length=2)]] | None = None
    laplacian: list[list[Bounded]] | None = None


class Reference(Strict):
    """The reference the UAVs in ``access`` track: p_ref(t) = start_m + velocity_mps t."""

    start_m: AirPosition
    velocity_mps: Velocity
    access: Annotated[list[int], Field(min_length=1)]


class Obstacle(Strict):
    """A spherical obstacle: centre [north, east, up] m and radius."""

    center_m: ObstaclePosition
    radius_m: ObstacleRadius


class Weights(Strict):
    """The law's weights: w_p, w_v, w_c of the consensus, w_tp, w_tv of the tracking
    (condition (21) is checked at load)."""

    w_p: Positive
    w_v: Positive
    w_c: Positive
    w_tp: Positive
    w_tv: Positive


class Radii(Strict):
    """The law's radii: the UAV's r, the detection radius R and the safety radius r_safe
    (from an object's surface), and an optional longer sensor range."""

    uav_m: UavRadius  # r
    detection_m: DetectionRadius  # R
    safe_m: SafeRadius  # r_safe
    # how far from an object's surface a UAV sees it; none: R, the paper's detection region
    sensor_range_m: SensorRange | None = None


class LawSection(Strict):
    """The formation law: a built-in law's short name or ``"package.module:Class"``, and
    its params (validated by the law, see uavform.laws)."""

    name: Annotated[str, Field(min_length=1)] = "wang_xin_2013"
    params: dict = {}


class Limits(Strict):
    """The control limits, at every level the only ones flown; no wider than the 6-DOF
    airframe declares it can take (its ENVELOPE, from its ``airframe.yaml``), checked at load."""

    thrust_max_n: ThrustMax = PAPER_LIMITS["thrust_max_n"]
    thrust_min_n: ThrustMin = PAPER_LIMITS["thrust_min_n"]
    n_g_min: LoadFactorMin = PAPER_LIMITS["n_g_min"]
    n_g_max: LoadFactorMax = PAPER_LIMITS["n_g_max"]
    bank_max_deg: BankLimit = PAPER_LIMITS["bank_max_deg"]

    def to_control_limits(self) -> ControlLimits:
        """The limits as the inverse map's :class:`ControlLimits` (bank in radians)."""
        return ControlLimits(thrust_max_n=self.thrust_max_n, thrust_min_n=self.thrust_min_n,
                             n_g_min=self.n_g_min, n_g_max=self.n_g_max,
                             bank_max_rad=math.radians(self.bank_max_deg))


class UavLimits(Strict):
    """One UAV's limits in a mixed formation: each field set replaces the scenario's ``limits``."""

    thrust_max_n: ThrustMax | None = None
    thrust_min_n: ThrustMin | None = None
    n_g_min: LoadFactorMin | None = None
    n_g_max: LoadFactorMax | None = None
    bank_max_deg: BankLimit | None = None


_PAPER_AIRFRAME = AirframeConstants()  # the paper's values, defined once in config/constants.py


class Airframe(Strict):
    """The 6-DOF airframe (``jsbsim``: a shipped name or a folder, with parameter-file
    overrides ``params`` for studies) and the point-mass constants of the paper's model (4),
    (66). A constant left unset (``mass_kg``, ``wing_area_m2``, ``cd0``, ``k_d``) follows the
    chosen airframe: its mass and area as JSBSim reads them and the polar fitted to its trims
    (``uavform.plants.jsbsim.polar``); a stated one is the scenario's (the paper's scenarios
    state the paper's values, so they fly exactly those). A stated mass or wing area that is
    not the chosen airframe's is refused at load (the scenario names another aircraft than it
    flies) unless ``constants: stated`` says the scenario means it."""

    # the YAML key is ``constants`` (the attribute's name is taken by the method constants())
    model_config = ConfigDict(**Strict.model_config, populate_by_name=True)

    jsbsim: Annotated[str, Field(min_length=1)] = "uav20"
    params: dict[str, bool | int | float | str] = {}
    mass_kg: Mass | None = None
    wing_area_m2: WingArea | None = None
    cd0: ZeroLiftDrag | None = None
    k_d: InducedDrag | None = None
    k_n: LoadFactorEffect = _PAPER_AIRFRAME.k_n
    rho_kgm3: AirDensity = _PAPER_AIRFRAME.rho_kgm3
    g_mps2: Gravity = _PAPER_AIRFRAME.g_mps2
    # "checked": a stated mass_kg / wing_area_m2 must be the 6-DOF airframe's; "stated": fly them as stated
    stated_constants: Literal["checked", "stated"] = Field("checked", alias="constants")

    FOLLOWED: ClassVar[tuple[str, ...]] = ("mass_kg", "wing_area_m2", "cd0", "k_d")

    def follows_airframe(self) -> list[str]:
        """The point-mass constants taken from the 6-DOF airframe (unset in the scenario)."""
        return [name for name in self.FOLLOWED if getattr(self, name) is None]

    def constants(self, own: AirframeConstants | None = None) -> AirframeConstants:
        """The point-mass constants: the scenario's where stated, else the airframe's ``own``
        (its mass, wing area and fitted polar with k_n = 1, which resolving the scenario gives:
        ``uavform.setup.resolve(scenario).airframe.constants``). Pure data: without ``own``
        only a scenario that states every constant has them."""
        values = self.model_dump(exclude={"jsbsim", "params", "stated_constants"})
        missing = self.follows_airframe()
        if missing:
            if own is None:
                raise UavformError(f"airframe constants {', '.join(missing)} follow the 6-DOF airframe "
                                   f"{self.jsbsim!r}: resolve the scenario (uavform.setup.resolve) for them")
            values.update({name: getattr(own, name) for name in missing})
            if "k_d" in missing:   # the airframe's k is k_d k_n^2
                values["k_d"] = own.k_d / self.k_n**2
        return AirframeConstants(**values)


UAV.model_rebuild()


class Gust(Strict):
    """The paper's gust (67): a wind along ``direction_deg`` (the heading the air moves
    toward, clockwise from north) of speed 0.215 V_m log10(h) + 0.285 V_m (h in metres, the
    formula as printed), plus a seeded Gaussian turbulence of ``turbulence_sigma_mps`` along
    the same direction, redrawn every ``turbulence_hold_s``."""

    enabled: bool = True
    mean_wind_mps: MeanWind = 4.0  # V_m
    turbulence_sigma_mps: TurbulenceSigma = 0.36  # 0.09 V_m
    turbulence_hold_s: TurbulenceHold = 0.1
    direction_deg: Heading = 0.0


class Turbulence(Strict):
    """JSBSim Dryden turbulence (MIL-F-8785C) for the 6-DOF level only, seeded per UAV.

    ``wind_at_20ft_mps`` is the milspec's W20, the wind speed 20 ft (6.1 m) above the ground
    that sets the turbulence intensity at low altitude: light 7.7, moderate 15.4, severe
    23.2 m/s (the milspec's 15, 30 and 45 knots); 0 switches the turbulence off."""

    wind_at_20ft_mps: DrydenW20 = 0.0

    @model_validator(mode="before")
    @classmethod
    def _renamed(cls, data):
        if isinstance(data, dict) and "w20_kt" in data:
            raise ValueError("'w20_kt' (knots) is now 'wind_at_20ft_mps', in m/s")
        return data


class Loss(Strict):
    """Packet loss per message: none, Bernoulli(probability), or Gilbert-Elliott bursts
    (per-link good/bad chain; loss probability ``probability`` when good, ``loss_in_burst``
    when bad)."""

    model: Literal["none", "bernoulli", "gilbert_elliott"] = "none"
    probability: Probability = 0.0
    burst_enter_probability: Probability = 0.0
    burst_exit_probability: ProbabilityNonzero = 1.0
    loss_in_burst: Probability = 1.0


class Communication(Strict):
    """Neighbour information over the graph's links (see comm.py); off: the paper's perfect links."""

    enabled: bool = False
    update_rate_hz: LinkRate = 20.0
    latency_s: Latency = 0.0
    latency_jitter_s: Latency = 0.0
    loss: Loss = Loss()
    hold: Literal["last", "extrapolate"] = "last"
    reference_link: bool = True


class Sensing(Strict):
    """Navigation errors of each UAV's own state, range-dependent object errors and, at the
    6-DOF level, the errors of what the inner-loop autopilots measure (sensing.py)."""

    enabled: bool = False
    gnss_rate_hz: GnssRate = 5.0
    position_sigma_m: PositionSigma = 1.5
    vertical_sigma_m: PositionSigma = 3.0
    velocity_sigma_mps: VelocitySigma = 0.1
    object_sigma_m: ObjectSigma = 0.5
    object_sigma_per_m: ObjectSigmaPerM = 0.01
    # the autopilots' sensors; the sigmas are white noise per JSBSim sample
    attitude_sigma_deg: AngleSigma = 0.1
    attitude_bias_sigma_deg: AngleSigma = 0.5
    rate_sigma_dps: RateSigma = 0.1
    airdata_angle_sigma_deg: AngleSigma = 0.5
    airspeed_sigma_mps: AirspeedSigma = 0.5
    load_factor_sigma_g: LoadFactorSigma = 0.01


class Readings(Strict):
    """Named interpretations of the paper's ambiguities; each option and why it exists:
    docs/model.md, 'Readings'."""

    tangent_side: Literal["literal", "mirrored"] = "literal"
    tangent_reference: Literal["x_axis", "heading"] = "x_axis"
    avoidance_distance: Literal["3d", "horizontal"] = "3d"
    avoid_uavs: Literal["all_in_range", "neighbours"] = "all_in_range"
    objects_behind: Literal["act", "ignore"] = "act"
    bank_branch: Literal["atan", "atan2"] = "atan"
    drag_airspeed: Literal["true", "still_air"] = "true"
    saturation: Literal["independent", "lift_first"] = "independent"
    thrust_drag_load: Literal["raw", "saturated"] = "raw"


class Timing(Strict):
    """The run's duration and rates: guidance (zero-order hold), the idealized plants' RK4 step, JSBSim's step."""

    duration_s: Duration
    guidance_rate_hz: GuidanceRate = 20.0
    integration_step_s: IntegrationStep = 0.01  # RK4 step of the idealized plants
    jsbsim_rate_hz: JsbsimRate = 120.0


_SLOT_SPACING = Range(0.0, FORMATION_OFFSET.high, "m", "neighbouring slots apart by at most the offset bound",
                      low_open=True)
_START_JITTER = Range(0.0, FORMATION_OFFSET.high, "m", "the starts' scatter about their slots, within the offset bound")


class Formation(Strict):
    """A generated formation (config/generators.py): ``n`` UAVs in ``shape`` with a ``graph``;
    at load time it becomes the scenario's ``uavs``, ``graph``, ``formation_offsets_m`` and
    ``reference.access`` (UAV 1 holds the reference; starts near the slots, seeded jitter)."""

    n: Annotated[int, Field(ge=1, le=MAX_GENERATED_UAVS)]
    shape: Literal[SHAPES]
    graph: Literal[GRAPHS] = "k_nearest"
    spacing_m: _SLOT_SPACING.type() = 100.0
    altitude_offset_m: FORMATION_OFFSET.type() = 1.0
    start_jitter_m: _START_JITTER.type() = 20.0
    seed: Annotated[int, Field(ge=0)] = 0
    k: Annotated[int, Field(ge=1)] = 2  # neighbours per UAV of the k_nearest graph
    extra_edge_probability: Annotated[float, Field(ge=0, le=1, allow_inf_nan=False)] = 0.2  # random graph


class _GeneratorInput(BaseModel):
    """What the formation generator reads from a scenario (the rest is validated after)."""

    model_config = ConfigDict(strict=True, extra="ignore", allow_inf_nan=False, frozen=True)
    formation: Formation
    reference: Reference


class Scenario(Strict):
    """Everything one run needs (see docs/scenario.md for every field, unit, default and range)."""

    name: Annotated[str, Field(min_length=1)]
    description: str = ""
    seed: Annotated[int, Field(ge=0)] = 0
    timing: Timing
    uavs: Annotated[list[UAV], Field(min_length=1)]
    graph: Graph
    formation_offsets_m: list[FormationOffset]
    reference: Reference
    obstacles: list[Obstacle] = []
    weights: Weights
    radii: Radii
    limits: Limits = Limits()
    airframe: Airframe = Airframe()
    gust: Gust = Gust()
    turbulence: Turbulence = Turbulence()
    communication: Communication = Communication()
    sensing: Sensing = Sensing()
    readings: Readings = Readings()
    law: LawSection = LawSection()
    faults: Faults = Faults()  # on a collision, and scripted faults in flight (config/faults.py)

    # --- arrays for the numerical code, in UAV order -------------------------------------
    @property
    def n_uav(self) -> int:
        """The number of UAVs."""
        return len(self.uavs)

    def uav_index(self) -> dict[int, int]:
        """UAV id -> its index in the arrays (scenario order)."""
        return {u.id: i for i, u in enumerate(self.uavs)}

    def laplacian(self) -> np.ndarray:
        """The graph's Laplacian (n, n), from the edge list or as given."""
        if self.graph.laplacian is not None:
            return np.array(self.graph.laplacian, dtype=float)
        index = self.uav_index()
        lap = np.zeros((self.n_uav, self.n_uav))
        for a, b in self.graph.edges or []:
            i, j = index[a], index[b]
            lap[i, j] = lap[j, i] = -1.0
        np.fill_diagonal(lap, -lap.sum(axis=1))
        return lap

    def initial_positions(self) -> np.ndarray:
        """Initial positions (n, 3) [north, east, up] m."""
        return np.array([u.position_m for u in self.uavs], dtype=float)

    def initial_velocities(self) -> np.ndarray:
        """Initial inertial velocities (n, 3) m/s from speed, gamma and chi."""
        speed = np.array([u.speed_mps for u in self.uavs])
        gamma = np.radians([u.gamma_deg for u in self.uavs])
        chi = np.radians([u.chi_deg for u in self.uavs])
        return speed[:, None] * np.stack(
            [np.cos(gamma) * np.cos(chi), np.cos(gamma) * np.sin(chi), np.sin(gamma)], axis=1)

    def offsets(self) -> np.ndarray:
        """The formation offsets sigma (n, 3) m."""
        return np.array(self.formation_offsets_m, dtype=float)

    def reference_mask(self) -> np.ndarray:
        """(n,) bool: the UAVs with access to the reference."""
        index = self.uav_index()
        mask = np.zeros(self.n_uav, dtype=bool)
        mask[[index[a] for a in self.reference.access]] = True
        return mask

    def obstacle_centers(self) -> np.ndarray:
        """Obstacle centres (n_obs, 3) m."""
        return np.array([o.center_m for o in self.obstacles], dtype=float).reshape(-1, 3)

    def obstacle_radii(self) -> np.ndarray:
        """Obstacle radii (n_obs,) m."""
        return np.array([o.radius_m for o in self.obstacles], dtype=float)

    def sensor_range_m(self) -> float:
        """How far from an object's surface a UAV sees it (``radii.sensor_range_m``, else R)."""
        r = self.radii
        return r.detection_m if r.sensor_range_m is None else r.sensor_range_m

    # --- mixed formations: each UAV's airframe and limits ------------------------------------
    @property
    def mixed(self) -> bool:
        """Whether any UAV names its own airframe or limits (a mixed formation)."""
        return any(u.airframe is not None or u.limits is not None for u in self.uavs)

    def uav_airframe(self, i: int) -> Airframe:
        """UAV ``i``'s airframe section: its own, else the scenario's."""
        own = self.uavs[i].airframe
        return self.airframe if own is None else own

    def uav_limits(self, i: int) -> Limits:
        """UAV ``i``'s limits: the scenario's with the fields its own ``limits`` set replaced."""
        own = self.uavs[i].limits
        if own is None:
            return self.limits
        return self.limits.model_copy(update=own.model_dump(exclude_none=True))

    def as_flown_by(self, i: int) -> "Scenario":
        """The scenario as UAV ``i`` flies it: its own airframe and limits in the scenario's
        place (the scenario itself when the formation is not mixed), for what is computed per
        airframe (the roll-in time, the escape bounds)."""
        if not self.mixed:
            return self
        return self.model_copy(update={"airframe": self.uav_airframe(i), "limits": self.uav_limits(i)})

    def to_dict(self) -> dict:
        """The scenario as plain data (every default filled in), as a run folder records it."""
        return self.model_dump(mode="python", by_alias=True)

    def with_changes(self, source: str = "<modified scenario>", **changes) -> "Scenario":
        """A re-validated copy with top-level sections replaced (dicts are merged)."""
        data = self.to_dict()
        for key, value in changes.items():
            if isinstance(value, dict) and isinstance(data.get(key), dict):
                data[key] = {**data[key], **value}
            else:
                data[key] = value
        return scenario_from_dict(data, source)


def _is_connected(lap: np.ndarray) -> bool:
    n = len(lap)
    seen, frontier = {0}, [0]
    while frontier:
        i = frontier.pop()
        for j in np.flatnonzero(lap[i] != 0):
            if j not in seen:
                seen.add(int(j))
                frontier.append(int(j))
    return len(seen) == n


# Run-size guards: beyond these a run would take days or exhaust memory rather than fail.
MAX_GUIDANCE_TICKS = 5e6
MAX_PLANT_STEPS = 5e7
MAX_TURBULENCE_SAMPLES = 1e6


def _check_graph(sc: Scenario, source) -> np.ndarray:
    ids = sc.uav_index()
    g = sc.graph
    if (g.edges is None) == (g.laplacian is None):
        raise InputError(source, "graph", "exactly one of 'edges' or 'laplacian'")
    if g.edges is not None:
        seen = set()
        for k, (a, b) in enumerate(g.edges):
            for end in (a, b):
                if end not in ids:
                    raise InputError(source, f"graph.edges[{k}]",
                                     f"UAV ids from {sorted(ids)} (got {end})")
            if a == b:
                raise InputError(source, f"graph.edges[{k}]", f"two different UAVs (got a self-loop on {a})")
            pair = frozenset((a, b))
            if pair in seen:
                raise InputError(source, f"graph.edges[{k}]", f"each edge once (got {a}-{b} again)")
            seen.add(pair)
    else:
        lap = np.array(g.laplacian, dtype=float) if all(
            len(row) == sc.n_uav for row in g.laplacian) else None
        if lap is None or lap.shape != (sc.n_uav, sc.n_uav):
            raise InputError(source, "graph.laplacian", f"a {sc.n_uav}x{sc.n_uav} matrix (one row per UAV)")
        # the same sparsity both ways (a one-way link is a directed edge however small)
        if not (np.array_equal(lap != 0, lap.T != 0) and np.allclose(lap, lap.T, rtol=1e-9, atol=0)):
            raise InputError(source, "graph.laplacian", "a symmetric matrix (the graph must be undirected)")
        off = lap - np.diag(np.diag(lap))
        if np.any(off > 0) or not np.allclose(lap.sum(axis=1), 0.0):
            raise InputError(source, "graph.laplacian",
                             "a Laplacian: off-diagonal entries <= 0 and rows summing to 0")
    lap = sc.laplacian()
    if sc.n_uav > 1 and not _is_connected(lap):
        raise InputError(source, "graph", "a connected graph (some UAVs cannot reach the others)")
    return lap


def _check(sc: Scenario, source) -> None:
    ids = [u.id for u in sc.uavs]
    if len(set(ids)) != len(ids):
        dup = next(i for i in ids if ids.count(i) > 1)
        raise InputError(source, "uavs", f"unique UAV ids (got {dup} twice)")
    lap = _check_graph(sc, source)
    if len(sc.formation_offsets_m) != sc.n_uav:
        raise InputError(source, "formation_offsets_m",
                         f"one offset per UAV: {sc.n_uav} (got {len(sc.formation_offsets_m)})")
    for k, a in enumerate(sc.reference.access):
        if a not in sc.uav_index():
            raise InputError(source, f"reference.access[{k}]", f"a UAV id from {sorted(ids)} (got {a})")
    lim = sc.limits
    if lim.n_g_min >= lim.n_g_max:
        raise InputError(source, "limits.n_g_min", f"less than limits.n_g_max = {lim.n_g_max} (got {lim.n_g_min})")
    if lim.thrust_min_n >= lim.thrust_max_n:
        raise InputError(source, "limits.thrust_min_n",
                         f"less than limits.thrust_max_n = {lim.thrust_max_n} (got {lim.thrust_min_n})")
    w = sc.weights
    # the law uses w_c^2, w_tv^2, w_p/w_c, w_v/w_c: each must be a finite, nonzero float
    for name, value in w.model_dump().items():
        if not 0.0 < value * value < math.inf:
            raise InputError(source, f"weights.{name}",
                             f"a weight whose square is a finite nonzero float (got {value!r})")
    if not math.isfinite(w.w_p / w.w_c) or not math.isfinite(w.w_v / w.w_c):
        raise InputError(source, "weights.w_c", "finite gains w_p/w_c and w_v/w_c")
    try:
        eig = np.linalg.eigvalsh(lap)
    except np.linalg.LinAlgError:
        raise InputError(source, "graph.laplacian", "a matrix whose eigenvalues can be computed") from None
    # connected (checked above): exactly one zero eigenvalue, the smallest; a tiny but nonzero
    # algebraic connectivity must still satisfy (21), which it fails for e < 2 w_p w_c / w_v^2
    with np.errstate(over="ignore", invalid="ignore"):
        for e in eig[1:]:
            if not w.w_v**2 * e > 2 * w.w_p * w.w_c:  # (21) divided by e > 0; NaN fails
                raise InputError(source, "weights",
                                 f"condition (21) w_v^2 e^2 - 2 w_p w_c e > 0 for every nonzero Laplacian "
                                 f"eigenvalue e (fails at e = {e:.4g}: need w_v^2 > {2 * w.w_p * w.w_c / e:.4g})")
    t = sc.timing
    if t.integration_step_s > 1.0 / t.guidance_rate_hz + 1e-12:
        raise InputError(source, "timing.integration_step_s",
                         f"at most one guidance period 1/guidance_rate_hz = {1 / t.guidance_rate_hz:.4g} s")
    if t.duration_s * t.guidance_rate_hz > MAX_GUIDANCE_TICKS:
        raise InputError(source, "timing", f"at most {MAX_GUIDANCE_TICKS:.0e} guidance ticks (duration_s x guidance_rate_hz)")
    if t.duration_s / t.integration_step_s > MAX_PLANT_STEPS:
        raise InputError(source, "timing.integration_step_s",
                         f"at most {MAX_PLANT_STEPS:.0e} integration steps (duration_s / integration_step_s)")
    if t.duration_s * t.jsbsim_rate_hz > MAX_PLANT_STEPS:
        raise InputError(source, "timing.jsbsim_rate_hz",
                         f"at most {MAX_PLANT_STEPS:.0e} JSBSim steps (duration_s x jsbsim_rate_hz)")
    if sc.gust.enabled and t.duration_s / sc.gust.turbulence_hold_s > MAX_TURBULENCE_SAMPLES:
        raise InputError(source, "gust.turbulence_hold_s",
                         f"at most {MAX_TURBULENCE_SAMPLES:.0e} turbulence samples per UAV (duration_s / turbulence_hold_s)")
    check_fault_events(sc.faults, ids, t.duration_s, source)
    if sc.radii.detection_m <= sc.radii.uav_m:
        raise InputError(source, "radii.detection_m",
                         f"greater than radii.uav_m = {sc.radii.uav_m} (got {sc.radii.detection_m})")
    if sc.radii.sensor_range_m is not None and sc.radii.sensor_range_m < sc.radii.detection_m:
        raise InputError(source, "radii.sensor_range_m", f"at least radii.detection_m = {sc.radii.detection_m}: "
                         f"a sensor range longer than the detection region, or none (got {sc.radii.sensor_range_m})")
    _check_start(sc, source)


def _check_start(sc: Scenario, source) -> None:
    """The checks of :func:`_check` that read the UAVs' initial states: each start outside every
    collision region."""
    ids = [u.id for u in sc.uavs]
    r = sc.radii.uav_m
    pos = sc.initial_positions()  # above the ground: the schema's altitude range
    # the collision regions as the law reads them: balls, or vertical cylinders for the
    # horizontal reading (the law is undefined inside either)
    horizontal = sc.readings.avoidance_distance == "horizontal"
    kind = "horizontal distance" if horizontal else "distance"

    def distance(a, b):
        return float(np.linalg.norm((a - b)[:2] if horizontal else a - b))

    centers, radii = sc.obstacle_centers(), sc.obstacle_radii()
    # every start clear of every region by more than the last bits of a distance (taken here
    # all at once, in another order): the checks one by one below would not refuse any
    axes = slice(0, 2) if horizontal else slice(0, 3)
    i_up, j_up = np.triu_indices(sc.n_uav, 1)
    pair_d = np.sqrt(np.sum((pos[i_up, axes] - pos[j_up, axes]) ** 2, axis=-1))
    obstacle_d = np.sqrt(np.sum((pos[:, None, axes] - centers[None, :, axes]) ** 2, axis=-1))
    clear = (np.all(pair_d > 2 * r * (1 + 1e-9))
             and np.all(obstacle_d > (r + np.asarray(radii, dtype=float)) * (1 + 1e-9)))
    for i in range(0 if clear else sc.n_uav):
        for j in range(i + 1, sc.n_uav):
            d = distance(pos[i], pos[j])
            if d <= 2 * r:
                raise InputError(source, f"uavs[{j}].position_m",
                                 f"a start outside UAV {ids[i]}'s collision region ({kind} {d:.3g} m <= 2r = {2 * r} m)")
    for k in range(len(centers)):
        for i in range(0 if clear else sc.n_uav):
            d = distance(pos[i], centers[k])
            if d <= r + radii[k]:
                raise InputError(source, f"obstacles[{k}]",
                                 f"no UAV inside its collision region at the start (UAV {ids[i]} at {kind} {d:.3g} m <= r + r_k = {r + radii[k]} m)")
        for m in range(k + 1, len(centers)):
            d = float(np.linalg.norm(centers[k] - centers[m]))
            if d <= radii[k] + radii[m]:
                raise InputError(source, f"obstacles[{m}]", f"an obstacle not overlapping obstacles[{k}] (centres {d:.3g} m apart)")


GENERATED_SECTIONS = ("uavs", "graph", "formation_offsets_m")  # what a formation section writes


def expand_formation(data, source="<scenario>"):
    """Scenario data with its ``formation:`` section expanded through the generators into
    ``uavs``, ``graph``, ``formation_offsets_m`` and ``reference.access``; data without one
    is returned as it is."""
    if not isinstance(data, dict) or "formation" not in data:
        return data
    given = [k for k in GENERATED_SECTIONS if k in data]
    if given:
        raise InputError(source, "formation", f"either a formation section or {', '.join(GENERATED_SECTIONS)} "
                                              f"(got formation and {given[0]})")
    spec = validate_file_model(_GeneratorInput, data, source, "scenario")
    f = spec.formation
    out = {k: v for k, v in data.items() if k != "formation"}
    out.update(generated_structure(spec.reference.model_dump(), f.n, f.shape, f.graph, f.spacing_m,
                                   f.altitude_offset_m, f.start_jitter_m, f.seed, f.k, f.extra_edge_probability))
    return out


def _deep_merge(base: dict, over: dict) -> dict:
    out = copy.deepcopy(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def merge_scenario(base: dict, over: dict) -> dict:
    """``over`` laid on scenario data ``base`` (sections merged key by key, lists and values
    replaced); a formation section and explicit UAVs replace each other, the layer on top
    winning."""
    dropped = (GENERATED_SECTIONS if "formation" in over
               else ("formation",) if any(k in over for k in GENERATED_SECTIONS) else ())
    return _deep_merge({k: v for k, v in base.items() if k not in dropped}, over)


def scenario_from_dict(data, source="<scenario>") -> Scenario:
    """Validate scenario data (a ``formation:`` section is expanded first)."""
    sc = validate_file_model(Scenario, expand_formation(data, source), source, "scenario")
    _check(sc, source)
    return sc


def scenario_like(data, source, like: Scenario, like_data) -> Scenario:
    """``scenario_from_dict(data, source)`` of data that differ from ``like_data`` (which
    validated as ``like``) only in the seed and in their UAVs' fields other than the ids (a
    Monte Carlo's samples of one study: their initial states): only those are validated (each
    UAV as the schema's UAV, each start outside every collision region, the seed), every other
    section is ``like``'s (frozen: shared). Any other data, or data that fail here, are
    validated whole, so that an error is scenario_from_dict's own."""
    if _differs_only_in_uavs(data, like_data):
        try:
            update = {"uavs": [UAV.model_validate(u) for u in data["uavs"]]}
            if "seed" in data:
                update["seed"] = data["seed"]
            if "seed" not in data or (type(data["seed"]) is int and data["seed"] >= 0):  # the seed's schema
                sc = like.model_copy(update=update)
                _check_start(sc, source)
                return sc
        except (ValidationError, InputError):
            pass  # validated whole below: the error as scenario_from_dict words it
    return scenario_from_dict(data, source)


def _differs_only_in_uavs(data, like_data) -> bool:
    """Whether scenario data equal ``like_data`` but for the seed and the UAVs' fields other
    than their ids (the same number of UAVs, with the same ids and the same keys)."""
    if not (isinstance(data, dict) and isinstance(like_data, dict) and "formation" not in data
            and data.keys() == like_data.keys()):
        return False
    uavs, like_uavs = data.get("uavs"), like_data.get("uavs")
    if not (isinstance(uavs, list) and isinstance(like_uavs, list) and len(uavs) == len(like_uavs)):
        return False
    if not all(isinstance(u, dict) and isinstance(w, dict) and u.keys() == w.keys() and "id" in u
               and type(u["id"]) is type(w["id"]) and u["id"] == w["id"] for u, w in zip(uavs, like_uavs)):
        return False
    return all(data[k] == like_data[k] for k in data if k not in ("seed", "uavs"))


def resolve_path(path, name, field: str) -> Path:
    """File ``name`` as a file's field gives it: relative to that file's folder."""
    try:
        target = (Path(path).parent / name).resolve()
        found = target.is_file()
    except (OSError, ValueError):  # e.g. a NUL byte in the name
        target, found = name, False
    if not found:
        raise InputError(path, field, f"an existing scenario file (no file {target})")
    return target


def load_scenario_data(path, _chain=()) -> object:
    """A scenario file's data with its ``base:`` resolved (the base file, itself a complete
    scenario, with this file's sections laid on it), the formation section not yet expanded."""
    path = Path(path)
    data = load_yaml(path)
    if not isinstance(data, dict) or "base" not in data:
        return data
    if not isinstance(data["base"], str) or not data["base"]:
        raise InputError(path, "base", f"the path of a scenario file, relative to this one (got {data['base']!r})")
    base_path = resolve_path(path, data["base"], "base")
    chain = (*_chain, path.resolve())
    if base_path in chain:
        cycle = " -> ".join(p.name for p in chain[chain.index(base_path):] + (base_path,))
        raise InputError(path, "base", f"a chain of bases without a cycle (got {cycle})")
    base = load_scenario_data(base_path, chain)
    scenario_from_dict(base, base_path)  # a broken base is reported against its own file
    return merge_scenario(base, {k: v for k, v in data.items() if k != "base"})


def load_scenario(path) -> Scenario:
    """Load and validate a scenario file (``base:`` resolved, ``formation:`` expanded)."""
    return scenario_from_dict(load_scenario_data(path), Path(path))
