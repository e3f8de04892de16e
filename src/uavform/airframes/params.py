"""The airframe parameter file (``aircraft/<name>/airframe.yaml``): its schema, loading and the
numbers derived from it (tail areas, neutral point, stability derivatives, mass properties).

The parameter file is the single source of an airframe: :mod:`uavform.airframes.build`
writes the JSBSim XML from :func:`derive`'s result, and the data sheet reads the same
result, so the model and its documentation cannot drift apart. Every derived quantity
carries the formula that produced it (``Derived.notes``), which the XML quotes in its
comments. SI units, radians unless a name says ``_deg``.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field

from uavform.schema import Strict, load_yaml, validate_file_model
from uavform.errors import InputError

Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
Finite = Annotated[float, Field(allow_inf_nan=False)]
Fraction = Annotated[float, Field(gt=0, le=1, allow_inf_nan=False)]
AlphaPoint = Annotated[list[Finite], Field(min_length=2, max_length=2)]


class Reference(Strict):
    """A source the parameter file cites (id, author, title, date)."""
    id: str
    author: str
    title: str
    date: str


class Planet(Strict):
    """A non-rotating sphere whose GM gives ``g_mps2`` at ``g_altitude_m``."""

    radius_m: Positive = 6378137.0
    g_mps2: Positive = 9.81
    g_altitude_m: Annotated[float, Field(ge=0, allow_inf_nan=False)] = 80.0


class Wing(Strict):
    """The wing's span, position and section properties; area and chord come from the reference."""
    area_m2: Positive
    span_m: Positive
    x_le_m: Finite
    z_m: Finite
    dihedral_deg: Finite = 0.0
    airfoil_efficiency: Fraction = 0.95


class HorizontalTail(Strict):
    """The horizontal tail, sized by its volume coefficient and arm."""
    volume: Positive
    arm_m: Positive
    aspect_ratio: Positive
    efficiency: Fraction = 0.9


class VerticalTail(Strict):
    """The fin, sized by its volume coefficient and arm."""
    volume: Positive
    arm_m: Positive
    aspect_ratio: Positive
    end_plate_factor: Positive = 1.0
    ac_z_m: Finite


class Fuselage(Strict):
    """The fuselage's size, for its destabilising pitch moment and its inertia. Its Cm_alpha is
    Munk's slender-body moment unless ``cm_alpha_kf_per_deg`` gives Raymer's empirical K_f."""
    length_m: Positive
    diameter_m: Positive
    volume_fraction: Fraction = 0.8
    cm_alpha_kf_per_deg: Annotated[float, Field(ge=0, allow_inf_nan=False)] | None = None


class Geometry(Strict):
    """The lifting surfaces and the fuselage."""
    wing: Wing
    horizontal_tail: HorizontalTail
    vertical_tail: VerticalTail
    fuselage: Fuselage


class Component(Strict):
    """A mass item: its centroid and the shape its own inertia is computed from."""

    name: str
    mass_kg: Positive
    x_m: Finite | Literal["balance"]
    z_m: Finite
    shape: Literal["wing", "horizontal_tail", "vertical_tail", "fuselage"] | None = None
    box: Annotated[list[Positive], Field(min_length=3, max_length=3)] | None = None


class Mass(Strict):
    """The mass build-up: point or box components (one may be placed by ``balance`` for the static margin)."""
    components: Annotated[list[Component], Field(min_length=1)]
    ixx_factor: Positive = 1.0


class Aerodynamics(Strict):
    """The polar, the lift curve with its stall, the static margin and the damping and control derivatives' inputs."""
    cd0: Positive
    k: Positive
    cl0: Finite
    static_margin: Annotated[float, Field(gt=0, lt=0.5, allow_inf_nan=False)]
    cl_zero_elevator: Finite
    linear_alpha_deg: Annotated[list[Finite], Field(min_length=2, max_length=2)]
    stall_lift: Annotated[list[AlphaPoint], Field(min_length=2)]
    stall_drag: Annotated[list[AlphaPoint], Field(min_length=2)]
    alpha_limits_deg: Annotated[list[Finite], Field(min_length=2, max_length=2)]
    cm_alpha_hold_deg: Positive = 30.0
    pitch_damping_factor: Positive = 1.1
    roll_damping_wing: Annotated[float, Field(lt=0, allow_inf_nan=False)]
    roll_damping_horizontal_tail: Annotated[float, Field(le=0, allow_inf_nan=False)] = 0.0
    aileron_roll_power: Positive
    adverse_yaw_k: Finite = -0.15
    wing_yaw_damping: Annotated[float, Field(le=0, allow_inf_nan=False)] = 0.0


class InertiaMass(Strict):
    """The mass properties stated directly (a published airframe): mass and body-axis inertias
    about the CG, ``ixz_kgm2`` the integral of x z dm (x forward, z down)."""
    mass_kg: Positive
    ixx_kgm2: Positive
    iyy_kgm2: Positive
    izz_kgm2: Positive
    ixz_kgm2: Finite = 0.0
    ixx_factor: Positive = 1.0


class ReferenceGeometry(Strict):
    """The reference lengths a published set of coefficients is normalised by."""
    area_m2: Positive
    span_m: Positive
    chord_m: Positive


class Propeller(Strict):
    """A published motor and propeller model (Beard and McLain's, its 2nd-edition addendum):
    the motor's back-EMF/torque constant KQ [V s/rad = N m/A], resistance, no-load current and
    the battery voltage at full throttle; the propeller's diameter and its thrust and torque
    coefficients as quadratics in the advance ratio J = 2 pi Va / (Omega D). The throttle sets
    the voltage ``V_max delta_t``; the shaft speed balances motor and propeller torque."""
    kq_nm_per_a: Positive
    resistance_ohm: Positive
    no_load_current_a: Annotated[float, Field(ge=0, allow_inf_nan=False)]
    voltage_max_v: Positive
    diameter_m: Positive
    c_t: Annotated[list[Finite], Field(min_length=3, max_length=3)]   # [C_T0, C_T1, C_T2]
    c_q: Annotated[list[Finite], Field(min_length=3, max_length=3)]   # [C_Q0, C_Q1, C_Q2]


class PublishedAerodynamics(Strict):
    """A published set of stability and control derivatives (the Beard and McLain form), an
    alternative to the geometry-derived ``Aerodynamics``: body-axis moments about the CG, lift
    and drag in the stability frame, angles in rad, rates normalised by b/2V (lateral) and
    c/2V (longitudinal). Lift blends the linear curve into a flat plate's
    2 sign(alpha) sin^2(alpha) cos(alpha) with the sigmoid of rate ``M`` about +-``alpha0``;
    drag is the polar ``C_D_p + (C_L_0 + C_L_alpha alpha)^2 / (pi e AR)`` (``drag: polar``) or
    ``C_D_0 + C_D_alpha alpha`` (``drag: linear``), each plus its q and elevator terms."""
    form: Literal["derivatives"]
    reference: ReferenceGeometry
    oswald_e: Fraction
    drag: Literal["polar", "linear"] = "polar"
    M: Positive
    alpha0: Positive
    C_L_0: Finite
    C_L_alpha: Positive
    C_L_q: Finite = 0.0
    C_L_delta_e: Finite = 0.0
    C_D_0: Finite = 0.0
    C_D_alpha: Finite = 0.0
    C_D_p: Finite = 0.0
    C_D_q: Finite = 0.0
    C_D_delta_e: Finite = 0.0
    C_m_0: Finite = 0.0
    C_m_alpha: Annotated[float, Field(lt=0, allow_inf_nan=False)]
    C_m_q: Finite = 0.0
    C_m_delta_e: Finite
    C_Y_0: Finite = 0.0
    C_Y_beta: Finite = 0.0
    C_Y_p: Finite = 0.0
    C_Y_r: Finite = 0.0
    C_Y_delta_a: Finite = 0.0
    C_Y_delta_r: Finite = 0.0
    C_ell_0: Finite = 0.0
    C_ell_beta: Finite = 0.0
    C_ell_p: Annotated[float, Field(lt=0, allow_inf_nan=False)]
    C_ell_r: Finite = 0.0
    C_ell_delta_a: Annotated[float, Field(gt=0, allow_inf_nan=False)]
    C_ell_delta_r: Finite = 0.0
    C_n_0: Finite = 0.0
    C_n_beta: Finite = 0.0
    C_n_p: Finite = 0.0
    C_n_r: Finite = 0.0
    C_n_delta_a: Finite = 0.0
    C_n_delta_r: Annotated[float, Field(lt=0, allow_inf_nan=False)]
    propeller: Propeller | None = None

    # the stall protection's and trim's attached-flow range: where the blend has moved 5 %
    # of the way to the flat plate (sigma = e^-3 about alpha0 - 3/M)
    @property
    def linear_alpha_deg(self) -> list[float]:
        """The attached-flow range [deg]: +-(alpha0 - 3/M), where the blend is 5 % flat plate."""
        a = math.degrees(self.alpha0 - 3.0 / self.M)
        return [-a, a]

    @property
    def alpha_limits_deg(self) -> list[float]:
        """Trim searches alpha within +-alpha0 (the blend's midpoint)."""
        return [-math.degrees(self.alpha0), math.degrees(self.alpha0)]

    @property
    def cl0(self) -> float:
        """C_L at zero alpha (the stall protection's lift line)."""
        return self.C_L_0


class Surface(Strict):
    """One control surface: its deflection limit and effectiveness."""
    max_deg: Annotated[float, Field(gt=0, le=45, allow_inf_nan=False)]
    effectiveness: Fraction = 1.0


class Servo(Strict):
    """The surface servos' first-order lag and rate limit."""
    tau_s: Positive
    rate_dps: Positive


class Surfaces(Strict):
    """Elevator, aileron and rudder with their common servo."""
    elevator: Surface
    aileron: Surface
    rudder: Surface
    servo: Servo
    # the autopilot also feeds forward the wing's cross moments that grow with C_L: rudder
    # against the yaw from roll rate (C_n_p = -C_L/8), aileron against the roll from the turn's
    # yaw rate (C_l_r, C_L/4 of it the wing's) (docs/airframes.md, 'Coordination at high C_L')
    lift_cross_feedforward: bool = False


class Motor(Strict):
    """The motor's maximum thrust, spool lag and position."""
    thrust_max_n: Positive
    spool_tau_s: Positive
    x_m: Finite = 0.0


class Envelope(Strict):
    """The speeds the airframe is designed and declared for, and its declared capabilities."""
    speed_min_mps: Positive
    speed_max_mps: Positive
    design_speeds_mps: Annotated[list[Positive], Field(min_length=1)]
    reference_speed_mps: Positive
    altitude_m: Positive = 80.0
    # declared manoeuvre capability: the stability-axis roll rate the autopilot may command
    # (structure, gyro range, payload); the bank loop's bandwidth cap follows from it
    roll_rate_max_dps: Positive = 150.0


class Limits(Strict):
    """What the airframe can take: the most a scenario's ``limits`` may ask of it (a scenario
    asking more is refused at load). The thrust limit is the motor's ``thrust_max_n``; stall
    is the lift curve, watched in flight."""

    n_g_max: Positive                                                  # positive limit load factor [g]
    n_g_min: Annotated[float, Field(lt=0, allow_inf_nan=False)]       # negative limit load factor [g]
    bank_max_deg: Annotated[float, Field(gt=0, le=90, allow_inf_nan=False)]   # the autopilot holds


class Gains(Strict):
    """Inner-loop gains, normalised surface command per unit error at the reference qbar."""

    ng_ff: Finite
    ng_model_length_m: Positive
    ng_kp: Finite
    ng_ki: Finite
    pitch_damp: Finite
    bank_kp: Positive
    roll_rate_max_rps: Positive
    roll_kp: Finite
    bank_ki: Finite
    bank_integ_window_rad: Positive
    yaw_damp: Finite
    beta_kp: Finite
    beta_ki: Finite


class AirframeParams(Strict):
    """The whole parameter file."""

    name: Annotated[str, Field(min_length=1, pattern=r"^[A-Za-z0-9_-]+$")]
    description: str
    references: list[Reference] = []
    planet: Planet = Planet()
    geometry: Geometry | None = None          # the geometry-derived form needs it
    mass: Mass | InertiaMass
    aerodynamics: Aerodynamics | PublishedAerodynamics
    surfaces: Surfaces
    motor: Motor
    envelope: Envelope
    limits: Limits
    autopilot: Gains | None = None
    notes: dict[str, str] = {}   # free text quoted in the XML comments (wing, horizontal_tail, servo, lift)

    @property
    def published(self) -> bool:
        """Whether the aerodynamics are a published derivative set (not derived from geometry)."""
        return isinstance(self.aerodynamics, PublishedAerodynamics)

    @property
    def mass_kg(self) -> float:
        """The airframe's mass: its components' sum, or the stated mass."""
        m = self.mass
        return m.mass_kg if isinstance(m, InertiaMass) else sum(c.mass_kg for c in m.components)

    @property
    def wing_area_m2(self) -> float:
        """The reference wing area."""
        return self.aerodynamics.reference.area_m2 if self.published else self.geometry.wing.area_m2


PARAMETER_FILE = "airframe.yaml"


def load_params(path, overrides: dict | None = None) -> AirframeParams:
    """Read and validate a parameter file; ``overrides`` maps dotted field paths
    (``mass.ixx_factor``) to values replacing the file's."""
    path = Path(path)
    data = load_yaml(path)
    if overrides:
        data = apply_overrides(data, overrides, path)
    params = validate_file_model(AirframeParams, data, path, "airframe")
    _check(params, path)
    return params


def apply_overrides(data: dict, overrides: dict, source) -> dict:
    """A copy of ``data`` with each dotted path in ``overrides`` set (the path must exist; a
    number indexes a list: ``mass.components.0.mass_kg``)."""
    data = copy.deepcopy(data)
    for dotted, value in overrides.items():
        node = data
        parts = str(dotted).split(".")
        for k, part in enumerate(parts):
            if isinstance(node, list) and part.isdigit() and int(part) < len(node):
                key = int(part)
            elif isinstance(node, dict) and part in node:
                key = part
            else:
                raise InputError(source, str(dotted), "a path to a field of the airframe parameter file")
            if k == len(parts) - 1:
                node[key] = value
            else:
                node = node[key]
    return data


def _check(p: AirframeParams, source) -> None:
    e = p.envelope
    if not e.speed_min_mps < e.speed_max_mps:
        raise InputError(source, "envelope.speed_max_mps", f"greater than speed_min_mps = {e.speed_min_mps}")
    if p.published:
        if isinstance(p.mass, Mass):
            raise InputError(source, "mass", "mass_kg and the inertias (ixx_kgm2 ...) with published aerodynamics")
        return
    if p.geometry is None:
        raise InputError(source, "geometry", "the wing, tails and fuselage (geometry-derived aerodynamics)")
    if isinstance(p.mass, InertiaMass):
        raise InputError(source, "mass", "the component build-up (components: ...) with geometry-derived aerodynamics")
    balance = [k for k, c in enumerate(p.mass.components) if c.x_m == "balance"]
    if len(balance) > 1:
        raise InputError(source, f"mass.components[{balance[1]}].x_m", "at most one component placed by 'balance'")
    for k, c in enumerate(p.mass.components):
        if (c.shape is None) == (c.box is None):
            raise InputError(source, f"mass.components[{k}]", "exactly one of 'shape' or 'box'")
    lo, hi = p.aerodynamics.linear_alpha_deg
    if not lo < 0 < hi:
        raise InputError(source, "aerodynamics.linear_alpha_deg", f"[min < 0, max > 0] (got {[lo, hi]})")
    for name in ("stall_lift", "stall_drag"):
        alphas = [a for a, _ in getattr(p.aerodynamics, name)]
        if alphas != sorted(alphas) or len(set(alphas)) != len(alphas):
            raise InputError(source, f"aerodynamics.{name}", "points in increasing angle of attack")
        if any(lo < a < hi for a in alphas):
            raise InputError(source, f"aerodynamics.{name}",
                             f"points outside the attached-flow range {lo:g} .. {hi:g} deg")


# -- derivation ------------------------------------------------------------------------------
def helmbold(aspect_ratio: float, efficiency: float) -> float:
    """Lift-curve slope of an unswept wing [1/rad] (Helmbold's equation)."""
    a = aspect_ratio
    return 2 * math.pi * a / (2 + math.sqrt((a / efficiency) ** 2 + 4))


def lifting_line_roll(aspect_ratio: float, efficiency: float, alpha_of_eta, n: int = 40) -> float:
    """Rolling moment coefficient (per S b, positive right wing down) of an untapered, unswept
    wing whose sections see the angle of attack ``alpha_of_eta(eta)`` [rad] at eta = 2y/b
    (y right): Prandtl's lifting line solved by Glauert's series collocated at ``n`` stations
    (Anderson, Fundamentals of Aerodynamics, sec. 5.3; section slope 2 pi ``efficiency``).
    A linear twist 2y/b gives the wing's roll damping C_l_p; a step sign(y) the dihedral
    effect per radian of dihedral and sideslip."""
    import numpy as np  # noqa: PLC0415 (numpy only for the derivation)

    theta = (np.arange(1, n + 1) - 0.5) * math.pi / n
    eta = np.cos(theta)                                        # right tip at theta = 0
    mu = 2 * math.pi * efficiency / (4 * aspect_ratio)         # a0 c / (4 b)
    k = np.arange(1, n + 1)
    m = np.sin(np.outer(theta, k)) * (np.sin(theta)[:, None] + k[None, :] * mu)
    coef = np.linalg.solve(m, mu * np.asarray(alpha_of_eta(eta), dtype=float) * np.sin(theta))
    # rolling moment -int rho V Gamma y dy over q S b: the series' second term alone
    return float(-math.pi * aspect_ratio * coef[1] / 4)


def datcom_downwash(aspect_ratio: float, tail_arm_m: float, tail_height_m: float, span_m: float,
                    taper: float = 1.0) -> float:
    """Downwash gradient at the horizontal tail of an unswept wing, low speed (USAF DATCOM
    sec. 4.4.1, Roskam Airplane Design part VI eq. 8.45): 4.44 (K_A K_lambda K_H)^1.19 with
    K_A = 1/A - 1/(1 + A^1.7), K_lambda = (10 - 3 lambda)/7, K_H = (1 - |h_H/b|) / (2 l_H/b)^(1/3);
    l_H the tail's arm from the wing's quarter chord, h_H its height above the wing's chord plane."""
    k_a = 1 / aspect_ratio - 1 / (1 + aspect_ratio**1.7)
    k_l = (10 - 3 * taper) / 7
    k_h = (1 - abs(tail_height_m / span_m)) / (2 * tail_arm_m / span_m) ** (1 / 3)
    return 4.44 * (k_a * k_l * k_h) ** 1.19


def munk_k2_minus_k1(fineness: float) -> float:
    """Munk's apparent-mass factor k2 - k1 of a prolate spheroid of length/diameter ``fineness``
    (Lamb, Hydrodynamics, ch. VI; the factor Nelson sec. 2.4 plots for Multhopp's method)."""
    e = math.sqrt(1 - 1 / fineness**2)
    log = math.log((1 + e) / (1 - e))
    alpha0 = 2 * (1 - e * e) / e**3 * (0.5 * log - e)
    beta0 = 1 / (e * e) - (1 - e * e) / (2 * e**3) * log
    return beta0 / (2 - beta0) - alpha0 / (2 - alpha0)


def tail_height_m(p: "AirframeParams") -> float:
    """The horizontal tail's height in the structural frame: its mass component's, else the
    fuselage axis."""
    return next((c.z_m for c in p.mass.components if c.shape == "horizontal_tail"), 0.0)


@dataclass
class MassRow:
    """One component of the build-up, its inertia about the total CG (body axes)."""

    name: str
    mass_kg: float
    x_m: float
    z_m: float
    ixx: float
    iyy: float
    izz: float
    ixz: float


@dataclass
class Derived:
    """Everything the XML and the data sheet need, computed from the parameter file."""

    params: AirframeParams
    values: dict[str, float] = field(default_factory=dict)
    mass_rows: list[MassRow] = field(default_factory=list)

    def __getitem__(self, key: str) -> float:
        return self.values[key]


def _own_inertia(c: Component, g: dict) -> tuple[float, float, float]:
    m = c.mass_kg
    if c.box is not None:
        lx, ly, lz = c.box
        return m * (ly**2 + lz**2) / 12, m * (lx**2 + lz**2) / 12, m * (lx**2 + ly**2) / 12
    if c.shape in ("wing", "horizontal_tail"):       # thin plate in x-y: span along y
        span, chord = (g["b"], g["c"]) if c.shape == "wing" else (g["b_h"], g["c_h"])
        return m * span**2 / 12, m * chord**2 / 12, m * (span**2 + chord**2) / 12
    if c.shape == "vertical_tail":                    # thin plate in x-z: height along z
        h, chord = g["h_v"], g["c_v"]
        return m * h**2 / 12, m * (h**2 + chord**2) / 12, m * chord**2 / 12
    r, length = g["r_f"], g["L_f"]                    # solid cylinder along x
    return m * r**2 / 2, m * (3 * r**2 + length**2) / 12, m * (3 * r**2 + length**2) / 12


def derive_published(p: AirframeParams) -> Derived:
    """The values the autopilot and the data sheet read, for a published derivative set: the
    reference geometry, the stated mass properties (CG at the origin) and the derivatives
    under the geometry form's names. The geometry form's cross terms grow with C_L
    (C_n_da = Cn_da_per_CL C_L, C_n_p = Cn_p_per_CL C_L, C_l_r = Cl_r_0 + Cl_r_per_CL C_L with
    Cl_r_per_CL = 1/4 here) and the
    autopilot's feed-forwards scale with it; the published constants are matched, all three
    alike, at the level-flight C_L of the reference speed (``CL_ref``), so the feed-forwards
    are exact there and follow the geometry form's trend elsewhere."""
    a, m = p.aerodynamics, p.mass
    S, b, c = a.reference.area_m2, a.reference.span_m, a.reference.chord_m
    e = p.envelope
    t = 288.15 - 0.0065 * e.altitude_m
    rho = 1.225 * (t / 288.15) ** 4.255876   # ISA, as build.air_density
    cl_ref = m.mass_kg * p.planet.g_mps2 / (0.5 * rho * e.reference_speed_mps**2 * S)
    v = dict(S=S, b=b, c=c, AR=b * b / S, mass=m.mass_kg, x_cg=0.0, z_cg=0.0, ixx_buildup=m.ixx_kgm2,
             ixx=m.ixx_kgm2 * m.ixx_factor, iyy=m.iyy_kgm2, izz=m.izz_kgm2, ixz=m.ixz_kgm2, L_f=c,
             e_oswald=a.oswald_e, CL_alpha=a.C_L_alpha, CL_q=a.C_L_q, CL_de=a.C_L_delta_e,
             Cm_alpha=a.C_m_alpha, Cm_q=a.C_m_q, Cm_de=a.C_m_delta_e, Cm0=a.C_m_0,
             CY_beta=a.C_Y_beta, CY_p=a.C_Y_p, CY_r=a.C_Y_r, CY_dr=a.C_Y_delta_r,
             Cl_beta=a.C_ell_beta, Cl_p=a.C_ell_p, Cl_da=a.C_ell_delta_a, Cl_dr=a.C_ell_delta_r,
             Cn_beta=a.C_n_beta, Cn_r=a.C_n_r, Cn_dr=a.C_n_delta_r, CL_ref=cl_ref,
             Cn_da_per_CL=a.C_n_delta_a / cl_ref, Cn_p_per_CL=a.C_n_p / cl_ref, Cl_r_fin=a.C_ell_r - cl_ref / 4,
             Cl_r_per_CL=0.25, Cl_r_0=a.C_ell_r - cl_ref / 4)
    return Derived(p, v, [])


def derive(p: AirframeParams) -> Derived:
    """Geometry, neutral point, CG, mass properties and stability derivatives."""
    if p.published:
        return derive_published(p)
    w, ht, vt, fu = p.geometry.wing, p.geometry.horizontal_tail, p.geometry.vertical_tail, p.geometry.fuselage
    a = p.aerodynamics
    s = p.surfaces
    v: dict[str, float] = {}
    S, b = w.area_m2, w.span_m
    c = S / b
    ar = b * b / S
    v.update(S=S, b=b, c=c, AR=ar, x_le=w.x_le_m, x_ac=w.x_le_m + 0.25 * c)
    v["e_oswald"] = 1 / (math.pi * ar * a.k)
    # tails sized by their volume coefficients about the wing's aerodynamic centre
    S_h = ht.volume * S * c / ht.arm_m
    b_h = math.sqrt(ht.aspect_ratio * S_h)
    S_v = vt.volume * S * b / vt.arm_m
    h_v = math.sqrt(vt.aspect_ratio * S_v)
    v.update(S_h=S_h, b_h=b_h, c_h=S_h / b_h, x_ac_h=v["x_ac"] + ht.arm_m,
             S_v=S_v, h_v=h_v, c_v=S_v / h_v, x_ac_v=v["x_ac"] + vt.arm_m,
             L_f=fu.length_m, r_f=fu.diameter_m / 2)
    # lift slopes and the neutral point
    a_w = helmbold(ar, w.airfoil_efficiency)
    a_h = helmbold(ht.aspect_ratio, w.airfoil_efficiency)
    a_v = helmbold(vt.aspect_ratio * vt.end_plate_factor, w.airfoil_efficiency)
    # downwash at the tail from DATCOM's empirical gradient (the elliptic wing's far-field
    # 2 a_w / (pi AR) overstates it at a tail 1 span behind: 0.58 against a lifting surface's 0.47
    # for the uav20, docs/airframes.md)
    de_da = datcom_downwash(ar, ht.arm_m, tail_height_m(p) - w.z_m, b)
    tail_lift = ht.efficiency * (S_h / S) * a_h * (1 - de_da)
    cl_alpha = a_w + tail_lift
    vol_f = fu.volume_fraction * math.pi * (fu.diameter_m / 2) ** 2 * fu.length_m
    if fu.cm_alpha_kf_per_deg is None:
        # Munk's slender-body moment 2 (k2 - k1) Vol q alpha (NACA Report 184, 1924): the free
        # body's; the wing's upwash ahead of it and downwash behind roughly cancel on a body
        # whose wing sits near its middle
        cm_alpha_f = 2 * munk_k2_minus_k1(fu.length_m / fu.diameter_m) * vol_f / (S * c)
    else:
        cm_alpha_f = fu.cm_alpha_kf_per_deg * math.degrees(1.0) * fu.diameter_m**2 * fu.length_m / (c * S)
    h_n = (a_w * 0.25 + tail_lift * (v["x_ac_h"] - w.x_le_m) / c - cm_alpha_f) / cl_alpha
    x_np = w.x_le_m + h_n * c
    v.update(a_w=a_w, a_h=a_h, a_v=a_v, de_da=de_da, CL_alpha=cl_alpha, Cm_alpha_fus=cm_alpha_f,
             h_n=h_n, x_np=x_np, eta_h=ht.efficiency)
    # CG from the static margin: the 'balance' component is placed to put it there
    x_cg = x_np - a.static_margin * c
    comps = p.mass.components
    mass = sum(k.mass_kg for k in comps)
    fixed = sum(k.mass_kg * k.x_m for k in comps if k.x_m != "balance")
    xs = []
    for k in comps:
        if k.x_m == "balance":
            xs.append((x_cg * mass - fixed) / k.mass_kg)
        else:
            xs.append(float(k.x_m))
    x_cg = sum(k.mass_kg * x for k, x in zip(comps, xs)) / mass
    z_cg = sum(k.mass_kg * k.z_m for k in comps) / mass
    rows = []
    for k, x in zip(comps, xs):
        dx, dz = x - x_cg, k.z_m - z_cg
        ixx, iyy, izz = _own_inertia(k, v)
        rows.append(MassRow(k.name, k.mass_kg, x, k.z_m, k.mass_kg * dz**2 + ixx,
                            k.mass_kg * (dx**2 + dz**2) + iyy, k.mass_kg * dx**2 + izz, k.mass_kg * dx * dz))
    v.update(mass=mass, x_cg=x_cg, z_cg=z_cg, static_margin=(x_np - x_cg) / c,
             ixx_buildup=sum(r.ixx for r in rows), iyy=sum(r.iyy for r in rows),
             izz=sum(r.izz for r in rows), ixz=sum(r.ixz for r in rows))
    v["ixx"] = v["ixx_buildup"] * p.mass.ixx_factor
    # arms and tail volumes about the CG
    l_t = v["x_ac_h"] - x_cg
    l_v = v["x_ac_v"] - x_cg
    z_v = vt.ac_z_m - z_cg
    V_H = S_h * l_t / (S * c)
    V_V = S_v * l_v / (S * b)
    v.update(l_t=l_t, l_v=l_v, z_v=z_v, V_H_cg=V_H, V_V_cg=V_V)
    eta = ht.efficiency
    tau_e, tau_r = s.elevator.effectiveness, s.rudder.effectiveness
    # longitudinal
    # pitch-rate lift: the tail's 2 eta V_H a_h and the wing's, whose sections see the rotation's
    # angle of attack at their three-quarter chord (Pistolesi's theorem, thin-aerofoil theory;
    # Katz & Plotkin, Low-Speed Aerodynamics sec. 5.3): 2 a_w (x_3c/4 - x_cg) / c
    v["CL_q_tail"] = 2 * eta * V_H * a_h
    v["CL_q_wing"] = 2 * a_w * (w.x_le_m + 0.75 * c - x_cg) / c
    v["CL_q"] = v["CL_q_tail"] + v["CL_q_wing"]
    v["CL_alphadot"] = v["CL_q_tail"] * de_da
    v["CL_de"] = eta * (S_h / S) * a_h * tau_e
    v["Cm_alpha"] = -cl_alpha * a.static_margin
    v["Cm0"] = a.static_margin * (a.cl_zero_elevator - a.cl0)
    v["Cm_q"] = -2 * eta * V_H * a_h * (l_t / c) * a.pitch_damping_factor
    v["Cm_alphadot"] = -2 * eta * V_H * a_h * de_da * (l_t / c)
    v["Cm_de"] = -eta * V_H * a_h * tau_e
    # fin: Nelson's empirical sidewash/dynamic pressure factor eta_v (1 + d sigma / d beta)
    z_w_over_d = -w.z_m / fu.diameter_m   # Nelson's z_w: wing root below the body axis, positive down
    eta_v = 0.724 + 3.06 * (S_v / S) / 2 + 0.4 * z_w_over_d + 0.009 * ar
    cy_beta_v = -eta_v * (S_v / S) * a_v
    cy_beta_f = -2 * math.pi * v["r_f"] ** 2 / S
    v.update(eta_v=eta_v, CY_beta_v=cy_beta_v, CY_beta_f=cy_beta_f, CY_beta=cy_beta_v + cy_beta_f)
    v["CY_p"] = 2 * (z_v / b) * cy_beta_v
    v["CY_r"] = -2 * (l_v / b) * cy_beta_v
    v["CY_dr"] = eta_v * (S_v / S) * a_v * tau_r
    # roll
    # dihedral: the antisymmetric step sign(y) Gamma beta in angle of attack, by lifting line
    # (strip theory's -a_w Gamma / 4 ignores the induced angle of the antisymmetric loading:
    # 1.4 times too large at AR 4.2)
    v["Cl_beta_dihedral_per_rad"] = lifting_line_roll(ar, w.airfoil_efficiency, lambda e: 2.0 * (e > 0) - 1.0)
    v["Cl_beta_dihedral"] = v["Cl_beta_dihedral_per_rad"] * math.radians(w.dihedral_deg)
    v["Cl_beta_wing_position"] = -1.2 * math.sqrt(ar) * (w.z_m / b) * (2 * fu.diameter_m / b)
    v["Cl_beta_fin"] = cy_beta_v * z_v / b
    v["Cl_beta"] = v["Cl_beta_dihedral"] + v["Cl_beta_wing_position"] + v["Cl_beta_fin"]
    v["Cl_p_fin"] = 2 * (z_v / b) ** 2 * cy_beta_v
    v["Cl_p"] = a.roll_damping_wing + a.roll_damping_horizontal_tail + v["Cl_p_fin"]
    v["Cl_r_fin"] = -2 * (z_v / b) * (l_v / b) * cy_beta_v
    v["Cl_da"] = a.aileron_roll_power
    v["Cl_dr"] = (z_v / b) * v["CY_dr"]
    # yaw
    v["Cn_beta_fin"] = eta_v * V_V * a_v
    v["Cn_beta_fus"] = -1.3 * vol_f / (S * b)
    v["Cn_beta"] = v["Cn_beta_fin"] + v["Cn_beta_fus"]
    v["Cn_r"] = -2 * eta_v * V_V * (l_v / b) * a_v + a.wing_yaw_damping
    v["Cn_da_per_CL"] = 2 * a.adverse_yaw_k * a.aileron_roll_power
    v["Cn_p_per_CL"] = -0.125   # the wing's yaw from roll rate, -C_L/8 (strip theory)
    v["Cn_dr"] = -eta_v * V_V * a_v * tau_r
    v["vol_f"] = vol_f
    # roll from yaw rate, C_l_r = Cl_r_0 + Cl_r_per_CL C_L in the body axes the XML applies it in.
    # The wing's in stability axes, lifting line: the yaw rate's dynamic-pressure change on the
    # elliptic loading, C_L/8, and its angle-of-attack change alpha (2y/b) r b/2V, which the
    # roll-damping solution answers, -C_l_p,wing alpha with alpha = C_L/a_w. Rotated to body axes
    # at alpha = (C_L - C_L0)/C_L_alpha it gains (C_l_p - C_n_r) alpha (Etkin & Reid, the axis
    # transformation of the derivatives): the strip theory's C_L/4 applied in body axes grew
    # twice as fast with C_L as the lifting surface's.
    wing_r = 0.125 + (-a.roll_damping_wing) / a_w
    rot = (v["Cl_p"] - v["Cn_r"]) / cl_alpha
    v.update(Cl_r_wing_per_CL=wing_r, Cl_r_per_CL=wing_r + rot, Cl_r_0=v["Cl_r_fin"] - rot * a.cl0)
    return Derived(p, v, rows)
