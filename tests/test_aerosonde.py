"""The aerosonde (aircraft/aerosonde) against Beard and McLain's own model of it.

The reference is the book's equations (ch. 3 rigid-body equations with its gamma inertia
terms, ch. 4 forces and moments with the sigmoid stall blend and the drag polar, the
2nd-edition addendum's motor/propeller torque balance), written here independently of the
JSBSim model and evaluated on the numbers of aircraft/aerosonde/airframe.yaml: its level trim
at Va = 25 m/s (the companion simulator's trim speed) by Newton's method, and its modes from a
central-difference Jacobian. JSBSim flies at the altitude whose ISA density is the book's
rho = 1.2682 kg/m^3 (-362.5 m), so both see the same dynamic pressure and thrust.

What differs, and is bounded below:
* the propeller's torque: the book's model rolls the airframe with it, JSBSim's direct
  thruster has none; the reference leaves it out too (it moves only the trim aileron);
* the phugoid's frequency: JSBSim's is 0.74 % higher at the same real part (0.4818 against
  0.4780 rad/s imaginary). In the (V, alpha, theta, q) matrices one entry differs,
  d(alpha-dot)/dV: -0.03125 against -0.03080 /m (1.4 %); every other agrees within 0.1 %
  (dV-dot/dtheta by JSBSim's g at the trim altitude, 9.8114 against 9.81). Not from gravity
  nor from the density gradient (the altitude state is left out of both); the cause is not
  found: bounded at 1.5 %;
* JSBSim's ixz is minus the product of inertia the book calls Jxz: with the book's sign
  written straight in, the Dutch roll moved to -1.430 +- 4.447j and the roll mode to -23.82
  /s, which are the book's modes with Jxz negated (published.py writes -Jxz).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from uavform.airframes.params import PARAMETER_FILE, load_params
from uavform.airframes.published import propeller_thrust_n
from uavform.errors import InputError
from uavform.plants.jsbsim.airframe import Airframe, aircraft_root

jsbsim = pytest.importorskip("jsbsim")

FOLDER = aircraft_root() / "aircraft" / "aerosonde"
RHO_BOOK = 1.2682          # [MS L41]
VA = 25.0                  # [MS L11]
G = 9.81
# ISA altitude of the book's density: T = 288.15 (rho / 1.225)^(1 / 4.255876), h = (288.15 - T) / 0.0065
ALT_BOOK = (288.15 - 288.15 * (RHO_BOOK / 1.225) ** (1 / 4.255876)) / 0.0065


@pytest.fixture(scope="module")
def params():
    return load_params(FOLDER / PARAMETER_FILE)


def _book_derivatives(p, x, u):
    """The book's state derivative: x = (u, v, w, phi, theta, psi, p, q, r), u = (de, da, dr, dt)."""
    a, m = p.aerodynamics, p.mass
    S, b, c = a.reference.area_m2, a.reference.span_m, a.reference.chord_m
    uu, v, w, phi, th, _, pp, q, r = x
    de, da, dr, dt = u
    va = math.sqrt(uu * uu + v * v + w * w)
    al, be = math.atan2(w, uu), math.asin(v / va)
    e1, e2 = math.exp(-a.M * (al - a.alpha0)), math.exp(a.M * (al + a.alpha0))
    sigma = (1 + e1 + e2) / ((1 + e1) * (1 + e2))
    lin = a.C_L_0 + a.C_L_alpha * al
    cl = (1 - sigma) * lin + sigma * 2 * math.copysign(1, al) * math.sin(al) ** 2 * math.cos(al)
    cd = a.C_D_p + lin**2 / (math.pi * a.oswald_e * b * b / S)
    cl += a.C_L_q * c * q / (2 * va) + a.C_L_delta_e * de
    cd += a.C_D_q * c * q / (2 * va) + a.C_D_delta_e * de
    qs = 0.5 * RHO_BOOK * va**2 * S
    fx = qs * (-cd * math.cos(al) + cl * math.sin(al)) + propeller_thrust_n(a.propeller, va, dt, RHO_BOOK)
    fz = qs * (-cd * math.sin(al) - cl * math.cos(al))
    bp, br, cq = b * pp / (2 * va), b * r / (2 * va), c * q / (2 * va)
    fy = qs * (a.C_Y_0 + a.C_Y_beta * be + a.C_Y_p * bp + a.C_Y_r * br + a.C_Y_delta_a * da + a.C_Y_delta_r * dr)
    ell = qs * b * (a.C_ell_0 + a.C_ell_beta * be + a.C_ell_p * bp + a.C_ell_r * br + a.C_ell_delta_a * da
                    + a.C_ell_delta_r * dr)
    mm = qs * c * (a.C_m_0 + a.C_m_alpha * al + a.C_m_q * cq + a.C_m_delta_e * de)
    n = qs * b * (a.C_n_0 + a.C_n_beta * be + a.C_n_p * bp + a.C_n_r * br + a.C_n_delta_a * da + a.C_n_delta_r * dr)
    mass = m.mass_kg
    fx -= mass * G * math.sin(th)
    fy += mass * G * math.cos(th) * math.sin(phi)
    fz += mass * G * math.cos(th) * math.cos(phi)
    jx, jy, jz, jxz = m.ixx_kgm2, m.iyy_kgm2, m.izz_kgm2, m.ixz_kgm2
    gam = jx * jz - jxz**2
    g1, g2 = jxz * (jx - jy + jz) / gam, (jz * (jz - jy) + jxz**2) / gam
    g3, g4, g5, g6 = jz / gam, jxz / gam, (jz - jx) / jy, jxz / jy
    g7, g8 = ((jx - jy) * jx + jxz**2) / gam, jx / gam
    return np.array([
        r * v - q * w + fx / mass, pp * w - r * uu + fy / mass, q * uu - pp * v + fz / mass,
        pp + math.sin(phi) * math.tan(th) * q + math.cos(phi) * math.tan(th) * r,
        math.cos(phi) * q - math.sin(phi) * r,
        (math.sin(phi) * q + math.cos(phi) * r) / math.cos(th),
        g1 * pp * q - g2 * q * r + g3 * ell + g4 * n,
        g5 * pp * r - g6 * (pp * pp - r * r) + mm / jy,
        g7 * pp * q - g1 * q * r + g4 * ell + g8 * n])


def _level(alpha, va=VA):
    return [va * math.cos(alpha), 0.0, va * math.sin(alpha), 0.0, alpha, 0.0, 0.0, 0.0, 0.0]


@pytest.fixture(scope="module")
def book(params):
    """The book model's level trim at 25 m/s and its longitudinal and lateral eigenvalues."""
    def residual(z):
        al, de, dt = z
        d = _book_derivatives(params, _level(al), [de, 0.0, 0.0, dt])
        return np.array([d[0], d[2], d[7]])
    z = np.array([0.05, -0.1, 0.7])
    for _ in range(50):
        f = residual(z)
        jac = np.column_stack([(residual(z + h) - residual(z - h)) / 2e-7 for h in np.eye(3) * 1e-7])
        z = z - np.linalg.solve(jac, f)
        if np.max(np.abs(f)) < 1e-12:
            break
    x, u = np.array(_level(z[0])), [z[1], 0.0, 0.0, z[2]]
    a = np.column_stack([(_book_derivatives(params, x + h, u) - _book_derivatives(params, x - h, u)) / 2e-6
                         for h in np.eye(9) * 1e-6])
    lon, lat = [0, 2, 7, 4], [1, 6, 8, 3]   # (u, w, q, theta), (v, p, r, phi)
    return dict(alpha=z[0], de=z[1], dt=z[2], lon=np.linalg.eigvals(a[np.ix_(lon, lon)]),
                lat=np.linalg.eigvals(a[np.ix_(lat, lat)]))


@pytest.fixture(scope="module")
def ours():
    """The JSBSim aerosonde trimmed level at 25 m/s at the book's density, and its modes."""
    model = Airframe(airframe=FOLDER)
    r = model.trim(VA, altitude_m=ALT_BOOK)
    fdm = model.fdm
    lin = jsbsim.FGLinearization(fdm)
    a, names = np.asarray(lin.system_matrix), list(lin.x_names)
    lon = [names.index(k) for k in ("Vt", "Alpha", "Theta", "Q")]
    lat = [names.index(k) for k in ("Beta", "P", "R", "Phi")]
    return dict(rho=r.rho_kgm3, alpha=math.radians(r.alpha_deg), de=fdm["fcs/elevator-pos-rad"],
                dt=fdm["fcs/throttle-cmd-norm"], thrust=r.thrust_n, speed=r.speed_mps,
                lon=np.linalg.eigvals(a[np.ix_(lon, lon)]), lat=np.linalg.eigvals(a[np.ix_(lat, lat)]))


def _pair(eigs, fast: bool):
    pairs = sorted((e for e in eigs if e.imag > 1e-6), key=abs)
    return pairs[-1] if fast else pairs[0]


def _real(eigs, fast: bool):
    reals = sorted((e.real for e in eigs if abs(e.imag) < 1e-9), key=abs)
    return reals[-1] if fast else reals[0]


def test_flown_at_the_books_density(ours):
    assert ours["rho"] == pytest.approx(RHO_BOOK, rel=1e-4)
    assert ours["speed"] == pytest.approx(VA, rel=1e-6)


def test_trim_is_the_books(book, ours):
    """alpha, elevator and the book's throttle delta_t (JSBSim's pilot/trim throttle drives the
    published propeller model): measured 0.04971 / -0.12395 / 0.77351 against the book
    model's 0.04970 / -0.12392 / 0.77351; bounded by ten times JSBSim's trim residual."""
    assert ours["alpha"] == pytest.approx(book["alpha"], abs=1e-4)
    assert ours["de"] == pytest.approx(book["de"], abs=3e-4)
    assert ours["dt"] == pytest.approx(book["dt"], abs=1e-3)
    # the thrust JSBSim delivers is the propeller's at that throttle
    assert ours["thrust"] == pytest.approx(propeller_thrust_n(
        load_params(FOLDER / PARAMETER_FILE).aerodynamics.propeller, VA, ours["dt"], RHO_BOOK), rel=1e-3)


def test_longitudinal_modes_are_the_books(book, ours):
    """Short period -4.895 +- 9.870j in both (0.005 %); phugoid -0.1426 +- 0.4818j against
    -0.1426 +- 0.4780j (frequency 0.8 % high, module docstring)."""
    sp, sp_book = _pair(ours["lon"], True), _pair(book["lon"], True)
    assert abs(sp - sp_book) <= 1e-3 * abs(sp_book)
    ph, ph_book = _pair(ours["lon"], False), _pair(book["lon"], False)
    assert ph.real == pytest.approx(ph_book.real, rel=0.01)
    assert abs(ph) == pytest.approx(abs(ph_book), rel=0.015)


def test_lateral_modes_are_the_books(book, ours):
    """Roll -22.445 against -22.443 /s, Dutch roll -1.1398 +- 4.6555j against -1.1397 +- 4.6553j,
    spiral +0.0893 against +0.0892 /s (unstable in both)."""
    assert _real(ours["lat"], True) == pytest.approx(_real(book["lat"], True), rel=2e-3)
    dr, dr_book = _pair(ours["lat"], True), _pair(book["lat"], True)
    assert abs(dr - dr_book) <= 2e-3 * abs(dr_book)
    spiral, spiral_book = _real(ours["lat"], False), _real(book["lat"], False)
    assert spiral_book > 0
    assert spiral == pytest.approx(spiral_book, rel=0.02)


def test_propeller_function_in_the_xml_is_the_model(params):
    """The thrust JSBSim's throttle channel computes is :func:`propeller_thrust_n` at the same
    throttle, airspeed and density (off trim: 20 and 30 m/s, throttle 0.3 and 1)."""
    prop = params.aerodynamics.propeller
    for speed, throttle in ((20.0, 0.3), (30.0, 1.0)):
        model = Airframe(airframe=FOLDER)
        model.set_initial_conditions(80.0, speed, 0.0, 0.0, 0.0, 0.0, 0.0)
        fdm = model.fdm
        fdm["fcs/throttle-cmd-norm"] = throttle
        fdm.run_ic()   # runs the FCS once at the initial airspeed
        rho = fdm["atmosphere/rho-slugs_ft3"] * 515.378818
        va = fdm["velocities/vt-fps"] * 0.3048
        expected = propeller_thrust_n(prop, va, throttle, rho) / params.motor.thrust_max_n
        assert fdm["fcs/prop-thrust-fraction"] == pytest.approx(expected, rel=1e-5)


def test_published_aerodynamics_with_a_component_build_up_is_refused(tmp_path):
    text = (FOLDER / PARAMETER_FILE).read_text().replace(
        "mass:\n  mass_kg: 11.0", "mass:\n  components: [{name: all, mass_kg: 11.0, x_m: 0.0, z_m: 0.0, box: [1, 1, 1]}]\n  _x: 11.0")
    text = text.replace("  _x: 11.0        # [MS L32]\n  ixx_kgm2: 0.8244     # Jx [MS L33]\n  iyy_kgm2: 1.135      # Jy [MS L34]\n"
                        "  izz_kgm2: 1.759      # Jz [MS L35]\n  ixz_kgm2: 0.1204     # Jxz [MS L36]\n", "")
    path = tmp_path / "airframe.yaml"
    path.write_text(text)
    with pytest.raises(InputError) as exc:
        load_params(path)
    assert exc.value.field == "mass"
    assert "published aerodynamics" in str(exc.value)


@pytest.mark.parametrize("level", ["double-integrator", "point-mass", "jsbsim"])
def test_paper_a_scaled_to_the_aerosonde_flies(level):
    """scenarios/paper_a_aerosonde.yaml (s = 0.4) flies its 40 s at every level: no collision,
    the formation settles (< 5 m, < 1 m/s) and ends on the reference within a few metres
    (double integrator 0.61 m, point mass 0.80 m, 6-DOF 0.96 m) at about 80 m."""
    from uavform import simulate  # noqa: PLC0415

    run = simulate("scenarios/paper_a_aerosonde.yaml", level)
    m = run.metrics
    assert run.status == "ok" and not m["collision"]
    assert m["min_separation_m"] > 2 * 0.24
    assert m["formation_settle_time_s"] is not None and m["formation_settle_time_s"] < 30.0
    assert m["tracking_error_final_m"] < 2.0
    assert all(abs(h - 80.0) < 1.0 for h in m["final_altitude_m"].values())


def test_roll_in_is_measured_at_the_reference_speed_when_57_mps_is_out_of_reach():
    """The escape bound's fitted roll-in flies the airframe level at 57 m/s; the aerosonde
    cannot trim there (its propeller holds about 32 m/s), so it is flown at the scenario's
    reference speed (24 m/s): a roll-in time within the fit's 0-2 s grid, and the 57 m/s attempt
    is the TrimError it replaces."""
    from uavform.errors import TrimError  # noqa: PLC0415
    from uavform.laws.escape import _fitted_roll_in, fitted_roll_in  # noqa: PLC0415
    from uavform.setup import load_scenario  # noqa: PLC0415

    sc = load_scenario("scenarios/paper_a_aerosonde.yaml")
    with pytest.raises(TrimError):
        _fitted_roll_in(sc, 57.0, 3.0)
    roll_in = fitted_roll_in(sc)
    assert roll_in == _fitted_roll_in(sc, 24.0, 3.0)
    assert 0.0 < roll_in < 2.0


@pytest.mark.parametrize("speed", [22.0, 25.0, 30.0])
@pytest.mark.parametrize("target", [1.5, 0.5])
def test_load_factor_steps_meet_the_spec_at_the_design_speeds(speed, target):
    """The aerosonde's load-factor steps within the uav20's spec (rise <= 0.6 s, overshoot
    <= 15 %): at 25 and 30 m/s the pitch damper that the servo lag lets reach zeta 0.75 does
    not exist, and the design takes the best-damped gain (not the largest scanned, which
    overshot 15.8-19 %)."""
    from uavform.plants.jsbsim import step_response as apt  # noqa: PLC0415

    case = apt.Case("ng", speed, 1.0, target)
    m = apt.step_metrics(case, apt.fly(case, airframe="aerosonde"))
    assert m["rise_time_s"] <= 0.6
    assert m["overshoot_pct"] <= 15.0
    assert m["steady_error"] <= 0.02


def test_pitch_damper_is_the_best_damped_gain_where_zeta_075_is_out_of_reach():
    """At 30 m/s no q-to-elevator gain brings the short period with the 0.03 s servo to
    zeta 0.75 (on JSBSim's linearisation): the designed gain is the scan's best damping, and
    its closed short period is better damped than the largest gain's."""
    from uavform.airframes import design  # noqa: PLC0415
    from uavform.airframes.params import derive  # noqa: PLC0415

    p = load_params(FOLDER / PARAMETER_FILE)
    lin = design.linearise(derive(p), 30.0, FOLDER)
    tau = p.surfaces.servo.tau_s
    gains = np.linspace(0.0, 0.5, 501)
    zetas = [design._least_damping(design._with_servo(lin.a_lon, lin.b_lon, [0.0, -g], tau)) for g in gains]
    assert max(zetas) < design.ZETA_PITCH
    k = design._pitch_damper(lin.a_lon, lin.b_lon, tau, gains)
    assert 0.0 < k < 0.5
    best = design._least_damping(design._with_servo(lin.a_lon, lin.b_lon, [0.0, -k], tau))
    assert best == pytest.approx(max(zetas))
    assert best > design._least_damping(design._with_servo(lin.a_lon, lin.b_lon, [0.0, -0.5], tau)) + 0.05
