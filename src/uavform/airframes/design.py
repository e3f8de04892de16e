"""Inner-loop gains designed from the airframe's own JSBSim linearisation (docs/airframes.md).

At the reference speed of the airframe's envelope the bare airframe (autopilot disengaged)
is trimmed level and linearised with ``jsbsim.FGLinearization``; reduced models are taken
from the system matrix and each loop's gains placed on its model with the servo lag
(first order, tau_s) appended:

* roll rate: ``p' = L_p p + L_da da``; the aileron loop ``da = K (p_cmd - p)`` through the
  servo gives ``tau s^2 + (1 - L_p tau) s + (K L_da - L_p) = 0``: K is placed for a damping
  ratio ``ZETA_ROLL``; the bank loop (roll-rate command per rad of bank error) is a fifth of
  that closed roll-rate loop's natural frequency (time-scale separation), capped so that a
  60 deg step is not flown on the rate limit alone.
* pitch: the short-period model (alpha, q) with the elevator servo; the pitch damper (q to
  elevator) is the smallest gain that brings the short-period damping to ``ZETA_PITCH``
  (scanned on the linear model; the best-damped gain where none does), the elevator feed-forward per g the steady pull-up's
  elevator change (from the same linear model), the PI a fraction of it with its integral
  time tied to the closed short period, and the reference model's time constant that
  period's rise.
* yaw: the Dutch-roll model (beta, p, r) with the rudder servo; the yaw damper (r to rudder)
  is the gain bringing the Dutch-roll damping to ``ZETA_DUTCH``; the sideslip PI adds half
  the weathercock stiffness N_beta through the rudder power N_dr, integrating at 4 /s.

The design is repeated at every design speed of the envelope (:func:`design_schedule`): each
surface gain is written normalised at the reference dynamic pressure, as a table over the
design points' qbar; the autopilot multiplies it by ``qbar_ref / qbar``, so at a design point
the loop flies exactly the gain designed there, and between points the table interpolates
what the qbar scaling alone leaves (alpha-dependent derivatives, the servo lag's share of a
slower roll, the short period's frequency). ``uavform airframe build`` writes the tables into
``Systems/autopilot.xml``.

The roll-rate limit is the airframe's declared capability (``envelope.roll_rate_max_dps``),
lowered where the rudder could not coordinate it (:func:`coordinated_roll_rate_dps`: the
steady coordinated roll's moment balance on the linearisation, at the C_L of an
``N_COORDINATION`` g turn), and the bank loop's bandwidth cap follows from the declared rate:
the roll-rate command saturates for bank errors above ``BANK_RATE_SATURATION_DEG`` at the
declared rate, sooner where the limit is lower, so a large bank step is flown at the limit
and the last part of it on the linear loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uavform.errors import InputError
from uavform.airframes.params import Derived, Gains
from uavform.plants.jsbsim.properties import PSF_PER_PA as PA_TO_PSF

ZETA_ROLL = 0.7       # closed roll-rate loop with the servo
ZETA_PITCH = 0.75     # short period with the pitch damper
ZETA_DUTCH = 0.5      # Dutch roll with the yaw damper
ROLL_SEPARATION = 5.0  # roll-rate loop bandwidth / bank loop bandwidth
# bank error [deg] above which the roll-rate command sits on the declared limit: the bank
# loop's cap is limit / this (4 /s at 150 deg/s: a 60 deg step then rises in ~0.6 s)
BANK_RATE_SATURATION_DEG = 37.5
N_COORDINATION = 2.0   # g: the turn the roll must stay coordinated in (the paper's n limit)
RUDDER_SHARE = 0.5     # of the rudder's travel a steady roll may take (the rest: damper, beta PI, reversal)
NG_PI_FRACTION = 0.8  # PI proportional gain / feed-forward gain
NG_INTEGRAL_SEPARATION = 3.0  # closed short-period frequency / PI integral corner


@dataclass(frozen=True)
class Linear:
    """Reduced models at one trim: dimensional derivatives (per rad, rad/s, s)."""

    speed_mps: float
    qbar_pa: float
    a_lon: np.ndarray       # (alpha, q)
    b_lon: np.ndarray       # per rad of elevator
    a_lat: np.ndarray       # (beta, p, r)
    b_ail: np.ndarray       # per rad of aileron
    b_rud: np.ndarray       # per rad of rudder
    alpha_rad: float = 0.0  # the trim's angle of attack


def linearise(d: Derived, speed_mps: float, airframe, bank_deg: float = 0.0) -> Linear:
    """Trim the bare airframe at ``speed_mps`` (level, or the coordinated turn at Euler bank
    ``bank_deg``) and take JSBSim's linearisation. The surface inputs are the servo-position
    commands, so the models are the airframe's own."""
    import jsbsim  # noqa: PLC0415 (start-up time: JSBSim, only to linearise)

    from uavform.plants.jsbsim.airframe import Airframe  # noqa: PLC0415 (start-up time: JSBSim)

    model = Airframe(airframe=airframe)
    r = model.trim(speed_mps, bank_deg=bank_deg, altitude_m=d.params.envelope.altitude_m)
    lin = jsbsim.FGLinearization(model.fdm)
    a, b = np.asarray(lin.system_matrix), np.asarray(lin.input_matrix)
    x, u = list(lin.x_names), list(lin.u_names)

    def sub(rows, cols, m):
        return m[np.ix_([x.index(i) for i in rows], cols)]

    lon, lat = ("Alpha", "Q"), ("Beta", "P", "R")
    ix = [x.index(i) for i in lon]
    il = [x.index(i) for i in lat]
    # FGLinearization perturbs the normalised surface commands (DeCmd, DaCmd, DrCmd) with the
    # actuators bypassed: per rad of surface is per norm over the deflection limit
    s = d.params.surfaces
    col = {name: u.index(name) for name in u}
    de = b[:, col[_input(u, "decmd")]] / math.radians(s.elevator.max_deg)
    da = b[:, col[_input(u, "dacmd")]] / math.radians(s.aileron.max_deg)
    dr = b[:, col[_input(u, "drcmd")]] / math.radians(s.rudder.max_deg)
    return Linear(speed_mps, 0.5 * r.rho_kgm3 * speed_mps**2,
                  a[np.ix_(ix, ix)], de[ix], a[np.ix_(il, il)], da[il], dr[il], math.radians(r.alpha_deg))


def _input(names, word):
    for name in names:
        if word in name.lower():
            return name
    raise KeyError(f"no {word} input in JSBSim's linearisation: {names}")


def _with_servo(a, b, k_feedback, tau):
    """Closed loop of ``x' = a x + b u``, servo ``u' = (u_c - u)/tau``, ``u_c = -k . x``."""
    n = a.shape[0]
    m = np.zeros((n + 1, n + 1))
    m[:n, :n] = a
    m[:n, n] = b
    m[n, :n] = -np.asarray(k_feedback) / tau
    m[n, n] = -1.0 / tau
    return np.linalg.eigvals(m)


def _damping_of(eigs, near):
    """Damping ratio of the complex pair closest to ``near`` (1 if that pair went real)."""
    pairs = [e for e in eigs if e.imag > 1e-6]
    if not pairs:
        return 1.0
    e = min(pairs, key=lambda z: abs(z - near))
    return -e.real / abs(e)


def _scan(gains, damping):
    """The smallest gain whose damping reaches the target (the last one otherwise)."""
    for g in gains:
        if damping(g):
            return g
    return gains[-1]


def _least_damping(eigs) -> float:
    """Damping ratio of the least-damped oscillatory mode of ``eigs`` (1 if none oscillates)."""
    pairs = [e for e in eigs if e.imag > 1e-6]
    return min((-e.real / abs(e) for e in pairs), default=1.0)


def _pitch_damper(a_sp, b_sp, tau, gains) -> float:
    """The smallest q-to-elevator gain whose closed short period with the servo has every
    oscillatory mode damped to ``ZETA_PITCH``; where no gain reaches it, the gain of the best
    damping. The damper and the servo lag couple: past a gain the short period's pair goes
    real and the servo's pole and one of them become a new, less damped pair (the aerosonde
    at 25-30 m/s peaks at zeta 0.67-0.74), so the largest gain scanned is not the best."""
    damping = [_least_damping(_with_servo(a_sp, b_sp, [0.0, -g], tau)) for g in gains]
    for g, z in zip(gains, damping):
        if z >= ZETA_PITCH:
            return float(g)
    return float(gains[int(np.argmax(damping))])


@dataclass(frozen=True)
class PointDesign:
    """The gains designed at one speed, in physical units (rad of surface per unit)."""

    speed_mps: float
    roll_kp_rad: float      # aileron rad per rad/s of roll-rate error
    roll_wn: float
    bank_kp: float
    pitch_damp_rad: float   # elevator rad per rad/s
    short_period_wn: float
    short_period_zeta: float
    elevator_per_g_rad: float
    yaw_damp_rad: float     # rudder rad per rad/s
    dutch_zeta: float
    beta_kp_rad: float      # rudder rad per rad of beta
    roll_rate_max_rps: float


def full_aileron_roll_rate_dps(d: Derived, lin: Linear) -> float:
    """The steady roll rate at full aileron on the roll-rate model: -L_da da_max / L_p."""
    l_p, l_da = lin.a_lat[1, 1], lin.b_ail[1]
    return math.degrees(-l_da * math.radians(d.params.surfaces.aileron.max_deg) / l_p)


def steady_roll_surfaces(lin: Linear) -> tuple[float, float]:
    """Aileron and rudder [rad] per rad/s of a steady, coordinated roll about the velocity
    (stability axis: body ``p = p_s cos alpha``, ``r = p_s sin alpha``, beta 0) on the lateral
    model of ``lin``: ``p' = 0`` and ``r' = 0`` solved for the two surfaces. The linearisation's
    derivatives carry the product of inertia, which drops out of a steady state, so this is the
    moment balance of the coefficients: the aileron against the roll damping C_l_p, the rudder
    against the yaw from roll rate C_n_p, the aileron's adverse yaw C_n_da and the yaw
    damping C_n_r at the roll's yaw rate."""
    a, b_a, b_r = lin.a_lat, lin.b_ail, lin.b_rud
    rates = np.array([math.cos(lin.alpha_rad), math.sin(lin.alpha_rad)])
    m = np.array([[b_a[1], b_r[1]], [b_a[2], b_r[2]]])
    da, dr = np.linalg.solve(m, -a[1:, 1:] @ rates)
    return float(da), float(dr)


def coordinated_roll_rate_dps(d: Derived, speed_mps: float, lin_turn: Linear) -> float:
    """The roll rate the rudder can still coordinate at ``speed_mps`` in the ``N_COORDINATION``
    g turn (the C_L at which C_n_p and C_n_da are largest), from ``lin_turn``, the level trim
    with that C_L (:func:`turn_equivalent_speed`): the rate whose steady rudder
    (:func:`steady_roll_surfaces`, rescaled from that trim's b / 2V to this speed's) is
    ``RUDDER_SHARE`` of the rudder's travel (the rest stays for the yaw damper, the sideslip
    PI and the yaw acceleration of a reversal), and whose steady aileron is within the
    aileron's travel."""
    s = d.params.surfaces
    da, dr = (x * lin_turn.speed_mps / speed_mps for x in steady_roll_surfaces(lin_turn))
    rudder = RUDDER_SHARE * math.radians(s.rudder.max_deg) / abs(dr)
    aileron = math.radians(s.aileron.max_deg) / abs(da)
    return math.degrees(min(rudder, aileron))


def roll_rate_limit_dps(d: Derived, speed_mps: float, lin_turn: Linear) -> float:
    """The roll-rate command limit at ``speed_mps``: the declared capability, or less where
    the rudder could not coordinate it (low speed, high C_L)."""
    return min(d.params.envelope.roll_rate_max_dps, coordinated_roll_rate_dps(d, speed_mps, lin_turn))


def turn_equivalent_speed(speed_mps: float) -> float:
    """The level-flight speed with the C_L of the ``N_COORDINATION`` g turn at ``speed_mps``,
    ``V / sqrt(N)``. The steady roll's surfaces per unit of the non-dimensional rate p b / 2V
    depend only on C_L (and its alpha), so the level trim there stands for the turn:
    JSBSim 1.3.3's FGLinearization returns NaN about a trimmed turn."""
    return speed_mps / math.sqrt(N_COORDINATION)


def design_point(d: Derived, lin: Linear, lin_turn: Linear) -> PointDesign:
    """Every loop's gains placed on the reduced models of one level trim ``lin``; the
    roll-rate limit from the turn's ``lin_turn`` (physical units)."""
    p = d.params
    tau = p.surfaces.servo.tau_s
    # roll: p' = L_p p + L_da da
    l_p, l_da = lin.a_lat[1, 1], lin.b_ail[1]
    wn = (1 - l_p * tau) / (2 * ZETA_ROLL * tau)
    k_roll = (tau * wn**2 + l_p) / l_da
    rate_limit = math.radians(roll_rate_limit_dps(d, lin.speed_mps, lin_turn))
    # the cap follows the declared rate, not the coordination limit: where the rudder lowers the
    # limit, the command saturates at smaller bank errors, but the linear loop keeps its stiffness
    # (a stiffness cut with the limit would leave the turn's steady aileron as a bank error)
    declared = math.radians(p.envelope.roll_rate_max_dps)
    bank_kp = min(wn / ROLL_SEPARATION, declared / math.radians(BANK_RATE_SATURATION_DEG))
    # pitch: short period + servo; elevator positive = nose down, so q feedback is +K q
    a_sp, b_sp = lin.a_lon, lin.b_lon
    sp0 = [e for e in np.linalg.eigvals(a_sp) if e.imag > 0]
    near = sp0[0] if sp0 else complex(-5, 5)
    gains = np.linspace(0.0, 0.5, 501)
    k_q = _pitch_damper(a_sp, b_sp, tau, gains)
    closed = [e for e in _with_servo(a_sp, b_sp, [0.0, -k_q], tau) if e.imag > 1e-6]
    sp = min(closed, key=lambda z: abs(z - near)) if closed else near
    # steady pull-up: alpha' = 0, q' = 0 with q = g dn / V, solved for the elevator per g
    g = p.planet.g_mps2
    q_per_g = g / lin.speed_mps
    # [a_sp | b_sp] [alpha, de] = -a_sp[:, 1] q
    m = np.column_stack([a_sp[:, 0], b_sp])
    alpha_de = np.linalg.solve(m, -a_sp[:, 1] * q_per_g)
    de_per_g = float(alpha_de[1])
    # yaw: Dutch roll + rudder servo; rudder positive = nose left, so r feedback is +K r
    a_dr, b_dr = lin.a_lat, lin.b_rud
    dr0 = [e for e in np.linalg.eigvals(a_dr) if e.imag > 0]
    near_dr = dr0[0] if dr0 else complex(-1, 5)
    k_r = _scan(gains, lambda k: _damping_of(_with_servo(a_dr, b_dr, [0.0, 0.0, -k], tau), near_dr) >= ZETA_DUTCH)
    zeta_dr = _damping_of(_with_servo(a_dr, b_dr, [0.0, 0.0, -k_r], tau), near_dr)
    # sideslip: rudder per rad of beta adding half the weathercock stiffness N_beta through the
    # rudder power N_dr (N_beta > 0 restores; N_dr < 0 for the nose-left positive rudder)
    n_beta, n_dr = a_dr[2, 0], b_dr[2]
    beta_kp = 0.5 * n_beta / n_dr
    return PointDesign(lin.speed_mps, k_roll, wn, bank_kp, k_q, abs(sp), -sp.real / abs(sp),
                       de_per_g, k_r, zeta_dr, beta_kp, rate_limit)


@dataclass(frozen=True)
class GainSchedule:
    """The autopilot's gains at each design point: ``gains[i]`` normalised at the reference
    qbar (the autopilot multiplies by qbar_ref / qbar), tabulated over ``qbar_psf[i]``."""

    speeds_mps: tuple[float, ...]
    qbar_psf: tuple[float, ...]
    gains: tuple[Gains, ...]


def point_gains(d: Derived, pt: PointDesign, qbar_pa: float, qbar_ref_pa: float) -> Gains:
    """The normalised surface gains of one design point: the physical gains designed at
    ``qbar_pa`` times qbar / qbar_ref, so that the autopilot's qbar_ref / qbar scaling gives
    them back exactly at that point."""
    p = d.params
    s = p.surfaces
    de, da, dr = (math.radians(x.max_deg) for x in (s.elevator, s.aileron, s.rudder))
    at_ref = qbar_pa / qbar_ref_pa
    ng_ff = pt.elevator_per_g_rad / de * at_ref
    t_rise = 1.8 / pt.short_period_wn + s.servo.tau_s
    roll_kp = pt.roll_kp_rad / da * at_ref
    return Gains(
        ng_ff=ng_ff, ng_model_length_m=t_rise * pt.speed_mps,
        ng_kp=NG_PI_FRACTION * ng_ff, ng_ki=NG_PI_FRACTION * ng_ff * pt.short_period_wn / NG_INTEGRAL_SEPARATION,
        pitch_damp=pt.pitch_damp_rad / de * at_ref,
        bank_kp=pt.bank_kp, roll_rate_max_rps=pt.roll_rate_max_rps, roll_kp=roll_kp,
        bank_ki=pt.bank_kp * roll_kp,
        bank_integ_window_rad=0.05,
        yaw_damp=pt.yaw_damp_rad / dr * at_ref, beta_kp=pt.beta_kp_rad / dr * at_ref,
        beta_ki=4.0 * pt.beta_kp_rad / dr * at_ref)


def design_schedule(d: Derived, qbar_ref_psf: float, airframe=None) -> GainSchedule:
    """The autopilot's gain tables for the airframe ``d``: designed at every design speed of
    its envelope on the linearisation of the model in ``airframe`` (a folder; default the
    shipped one of its name), ordered by dynamic pressure, normalised at ``qbar_ref_psf``
    (the value the autopilot divides by)."""
    from uavform.plants.jsbsim.airframe import airframe_folder  # noqa: PLC0415 (start-up time: JSBSim)

    p = d.params
    folder = airframe if airframe is not None else airframe_folder(p.name)
    speeds = sorted(p.envelope.design_speeds_mps)
    lins = [linearise(d, v, folder) for v in speeds]
    turns = [linearise(d, turn_equivalent_speed(v), folder) for v in speeds]
    full_aileron = full_aileron_roll_rate_dps(d, lins[0])
    if p.envelope.roll_rate_max_dps > full_aileron:
        raise InputError(folder / "airframe.yaml", "envelope.roll_rate_max_dps",
                         f"at most the full-aileron steady roll rate at {lins[0].speed_mps:g} m/s, "
                         f"{full_aileron:.0f} deg/s (got {p.envelope.roll_rate_max_dps:g})")
    qbar_ref = qbar_ref_psf / PA_TO_PSF
    gains = tuple(point_gains(d, design_point(d, lin, turn), lin.qbar_pa, qbar_ref)
                  for lin, turn in zip(lins, turns))
    return GainSchedule(tuple(lin.speed_mps for lin in lins),
                        tuple(lin.qbar_pa * PA_TO_PSF for lin in lins), gains)


def design_report(d: Derived, airframe=None) -> list[PointDesign]:
    """The design at every design speed, in physical units (what the tables hold)."""
    from uavform.plants.jsbsim.airframe import airframe_folder  # noqa: PLC0415 (start-up time: JSBSim)

    folder = airframe if airframe is not None else airframe_folder(d.params.name)
    return [design_point(d, linearise(d, v, folder), linearise(d, turn_equivalent_speed(v), folder))
            for v in d.params.envelope.design_speeds_mps]


# -- the bank step's specification, from the airframe's roll physics ---------------------------
BANK_T90_S = 1.5           # the paper's class of UAV (step_response.SPEC): the floor of every airframe's
# what 1.5 s asks of the uav20 in its hardest bank step (60 -> -60 deg at 40 m/s: roll time
# 0.759 s at its 150 deg/s, roll mode 0.039 s): 1.5 / 0.759, so its spec stays 1.5 s everywhere
BANK_T90_ALLOWANCE = 1.97


def roll_time_s(bank_change_deg: float, rate_limit_rps: float, roll_tau_s: float) -> float:
    """The least time to 90 % of a bank change an airframe's roll allows: one roll-mode time
    constant to reach its roll-rate limit, then the limit (the rate its aileron gives with the
    margin the design keeps, lowered where the rudder cannot coordinate it)."""
    return roll_tau_s + 0.9 * math.radians(abs(bank_change_deg)) / rate_limit_rps


def bank_t90_spec_s(bank_change_deg: float, rate_limit_rps: float, roll_tau_s: float) -> float:
    """The bank step's rise-time specification: ``BANK_T90_S``, or ``BANK_T90_ALLOWANCE`` times
    the airframe's :func:`roll_time_s` where its roll physics cannot give that (a 1,000 kg
    aircraft at 1.5 times its stall speed rolls 60 deg in no less than 1.7 s)."""
    return max(BANK_T90_S, BANK_T90_ALLOWANCE * roll_time_s(bank_change_deg, rate_limit_rps, roll_tau_s))


def placeholder_gains(params) -> Gains:
    """Gains that only make the autopilot file loadable while the design linearises the bare
    airframe (disengaged: every surface command is 0 whatever the gains)."""
    return Gains(ng_ff=0.0, ng_model_length_m=10.0, ng_kp=0.0, ng_ki=0.0, pitch_damp=0.0,
                 bank_kp=1.0, roll_rate_max_rps=math.radians(params.envelope.roll_rate_max_dps),
                 roll_kp=0.0, bank_ki=0.0, bank_integ_window_rad=0.05, yaw_damp=0.0,
                 beta_kp=0.0, beta_ki=0.0)
