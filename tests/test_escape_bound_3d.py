"""The escape bound in three dimensions (``uavform.laws.escape.escape_bound_3d``) checked from
both sides: its level candidate is the planar bound, no random admissible manoeuvre of the
point mass (4) beats it, a direct optimiser of piecewise-constant controls does not beat it,
and its own extremal, flown as a law through the pipeline, reaches it."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

from conftest import paper_dict
from uavform.config.scenario import scenario_from_dict
from uavform.guidance.inverse_map import AirframeConstants, ControlLimits, drag_coefficients
from uavform.laws import escape
from uavform.laws.escape import (_fly_3d, _object_ahead, bound_for, bound_for_3d, escape_bound, escape_bound_3d,
                                 first_sight)

LIMITS, AIRFRAME, G = ControlLimits(), AirframeConstants(), 9.81
EXAMPLES = int(os.environ.get("UAVFORM_FUZZ_EXAMPLES", "1000"))
# (speed, offset, horizontal start distance, vertical offset, altitude, reading): paper_b's UAV 3
# at its first sight of obstacle 1, a larger offset, an object dead ahead seen low (the ground
# binds), and the horizontal reading (a cylinder).
GEOMETRIES = [(58.5, 2.9, 112.2, 4.0, 80.0, False), (57.0, 10.0, 115.0, 0.0, 80.0, False),
              (50.0, 0.0, 115.0, -5.0, 35.0, False), (58.5, 2.9, 112.2, 4.0, 80.0, True)]


@pytest.mark.parametrize("speed,offset,start,roll_in,wind", [(58.5, 2.9, 112.2, 0.65, 2.0), (57.0, 10.0, 115.0, 0.0, 0.0),
                                                             (62.0, 25.0, 115.0, 1.2, -1.0)])
def test_the_level_candidate_is_the_planar_bound(speed, offset, start, roll_in, wind):
    """The 3-D integration flying the level turn (its lift averaged over the roll-in) is the
    planar bound's manoeuvre: the same miss to a few millimetres."""
    ox, oy = _object_ahead(offset, start)
    flown = _fly_3d(speed, 0.0, np.array([ox, oy, 0.0]), np.array([-1.0]), np.zeros(1), np.ones(1, bool), LIMITS,
                    AIRFRAME, roll_in, wind, 0.0, math.inf, 0.0, True)[0][0]
    assert flown == pytest.approx(escape_bound(speed, offset, start, LIMITS, AIRFRAME, roll_in, wind).miss_m, abs=5e-3)


@pytest.mark.parametrize("geometry", GEOMETRIES)
@pytest.mark.parametrize("roll_in", [0.0, 0.65])
def test_the_3d_bound_is_at_least_the_planar_one(geometry, roll_in):
    speed, offset, start, dh, alt, horizontal = geometry
    b = escape_bound_3d(speed, offset, start, dh, roll_in_s=roll_in, altitude_m=alt, horizontal=horizontal)
    assert b.miss_m >= b.planar_miss_m - 5e-3
    assert b.lowest_altitude_m >= 0.0


def test_under_the_horizontal_reading_the_bound_is_the_steepest_descending_turn():
    """A cylinder: only the sideways acceleration counts, and n = 2 at 80 deg of bank gives
    2 g sin 80 = 1.97 g sideways (0.65 g down) against the level turn's g sqrt(3) = 1.73 g."""
    b = escape_bound_3d(58.5, 2.9, 112.2, 4.0, altitude_m=80.0, horizontal=True)
    assert b.manoeuvre == "descending" and b.load_factor == 2.0 and b.bank_deg == pytest.approx(80.0)
    assert b.miss_m > b.planar_miss_m + 2.0
    never = escape_bound_3d(58.5, 130.0, 115.0, 4.0, altitude_m=80.0)
    assert never.manoeuvre == "none" and never.miss_m == pytest.approx(math.hypot(130.0, 4.0))


def test_the_integration_is_converged_at_its_step(monkeypatch):
    coarse = escape_bound_3d(58.5, 2.9, 112.2, 4.0, roll_in_s=0.65, altitude_m=80.0)
    monkeypatch.setattr(escape, "ESCAPE_3D_STEP_S", escape.ESCAPE_3D_STEP_S / 4)
    fine = escape_bound_3d(58.5, 2.9, 112.2, 4.0, roll_in_s=0.65, altitude_m=80.0)
    assert coarse.manoeuvre == fine.manoeuvre and abs(coarse.miss_m - fine.miss_m) < 0.15  # the pull-out starts at a step


def _random_controls(rng, count):
    """Random admissible piecewise-constant (n, phi, T) over segments of 0.05 to 1 s: n and T at a
    limit half the time, and half the samples near the extremal descending turn or push-over
    away from the object (-y), jittered."""
    seg = 200
    switch = np.cumsum(rng.integers(10, 201, size=(count, seg)) * 0.005, axis=1)
    n = np.where(rng.random((count, seg)) < 0.5, rng.choice([LIMITS.n_g_min, LIMITS.n_g_max], size=(count, seg)),
                 rng.uniform(LIMITS.n_g_min, LIMITS.n_g_max, size=(count, seg)))
    phi = rng.uniform(-LIMITS.bank_max_rad, LIMITS.bank_max_rad, size=(count, seg))
    thrust = np.where(rng.random((count, seg)) < 0.5, 0.0, rng.uniform(0.0, LIMITS.thrust_max_n, size=(count, seg)))
    near = rng.random(count) < 0.5
    push = rng.random(count) < 0.5
    n[near] = np.where(push[near, None], LIMITS.n_g_min, LIMITS.n_g_max) + rng.normal(0, 0.05, (near.sum(), seg))
    phi[near] = np.where(push[near, None], np.radians(40.0), -np.radians(80.0)) + rng.normal(0, 0.15, (near.sum(), seg))
    thrust[near] = 0.0
    return (np.clip(n, LIMITS.n_g_min, LIMITS.n_g_max), np.clip(phi, -LIMITS.bank_max_rad, LIMITS.bank_max_rad),
            thrust, switch)


def _flown_misses(controls, speed, offset, start, dh, altitude, horizontal, dt=0.005):
    """Misses of the piecewise-constant manoeuvres ``controls`` = (n, phi, T, switch times),
    each (count, segments), on the point mass (4), flown at once by RK4 with controls that act
    at once, until the object is abeam, then a wings-level pull-out at n_max out of any
    descent. A manoeuvre whose path goes below the ground is not admissible: NaN."""
    n, phi, thrust, switch = controls
    count, seg = n.shape
    c0, c1 = drag_coefficients(AIRFRAME)
    m = AIRFRAME.mass_kg
    ox, oy = _object_ahead(offset, start)
    obj = np.array([ox, oy, dh])
    p = np.zeros((count, 3))
    v, gam, chi = np.full(count, speed), np.zeros(count), np.zeros(count)
    miss, bad = np.full(count, np.inf), np.zeros(count, dtype=bool)
    after, done = np.zeros(count, dtype=bool), np.zeros(count, dtype=bool)
    dims = 2 if horizontal else 3
    t, rows = 0.0, np.arange(count)

    def rates(v, gam, chi, n_g, ph, th):
        d = c0 * v * v + c1 * n_g * n_g / (v * v)
        return (v * np.cos(gam) * np.cos(chi), v * np.cos(gam) * np.sin(chi), v * np.sin(gam),
                (th - d) / m - G * np.sin(gam), G * (n_g * np.cos(ph) - np.cos(gam)) / v,
                G * n_g * np.sin(ph) / (v * np.cos(gam)))

    while not done.all() and t < 12.0:
        k = np.minimum((switch <= t + 1e-9).sum(axis=1), seg - 1)
        n_g, ph, th = n[rows, k], phi[rows, k], thrust[rows, k]
        n_g = np.where(after, np.where(gam < 0, LIMITS.n_g_max, np.cos(gam)), n_g)  # the pull-out, then level
        ph, th = np.where(after, 0.0, ph), np.where(after, 0.0, th)
        state = (p[:, 0], p[:, 1], p[:, 2], v, gam, chi)
        k1 = rates(v, gam, chi, n_g, ph, th)
        s2 = [a + dt / 2 * b for a, b in zip(state, k1)]
        k2 = rates(s2[3], s2[4], s2[5], n_g, ph, th)
        s3 = [a + dt / 2 * b for a, b in zip(state, k2)]
        k3 = rates(s3[3], s3[4], s3[5], n_g, ph, th)
        s4 = [a + dt * b for a, b in zip(state, k3)]
        k4 = rates(s4[3], s4[4], s4[5], n_g, ph, th)
        new = [a + dt / 6 * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(state, k1, k2, k3, k4)]
        p1 = np.stack(new[:3], axis=1)
        r0, dr = (obj - p)[:, :dims], (p - p1)[:, :dims]
        s = np.clip(-np.sum(r0 * dr, axis=1) / np.maximum(np.sum(dr * dr, axis=1), 1e-12), 0.0, 1.0)
        live = ~done
        miss = np.where(live, np.minimum(miss, np.linalg.norm(r0 + s[:, None] * dr, axis=1)), miss)
        p = np.where(live[:, None], p1, p)
        v, gam, chi = (np.where(live, a, b) for a, b in zip(new[3:], (v, gam, chi)))
        bad |= live & (p[:, 2] + altitude < 0.0)
        vel = np.stack([v * np.cos(gam) * np.cos(chi), v * np.cos(gam) * np.sin(chi), v * np.sin(gam)], axis=1)
        abeam = np.sum((obj - p)[:, :dims] * vel[:, :dims], axis=1) <= 0.0
        after |= abeam
        done |= after & abeam & (gam >= 0.0)
        t += dt
    return np.where(bad | ~done, np.nan, miss)


def _random_misses(rng, count, speed, offset, start, dh, altitude, horizontal):
    return _flown_misses(_random_controls(rng, count), speed, offset, start, dh, altitude, horizontal)


def _fuzz(count):
    rng = np.random.default_rng(25)
    worst = []
    for speed, offset, start, dh, alt, horizontal in GEOMETRIES:
        bound = escape_bound_3d(speed, offset, start, dh, altitude_m=alt, horizontal=horizontal).miss_m
        misses = _random_misses(rng, count // len(GEOMETRIES), speed, offset, start, dh, alt, horizontal)
        assert np.isfinite(misses).mean() > 0.3  # many are admissible (35 m up, fewer): not vacuous
        worst.append((np.nanmax(misses), bound))
    return worst


def test_no_random_admissible_manoeuvre_beats_the_3d_bound():
    for best, bound in _fuzz(EXAMPLES):
        assert best <= bound + 0.05, (best, bound)


@pytest.mark.slow
def test_no_random_admissible_manoeuvre_of_ten_thousand_beats_the_3d_bound():
    for best, bound in _fuzz(10_000):
        assert best <= bound + 0.05, (best, bound)


def _fly_extremal(level="point-mass", reading="3d", **params):
    """paper_b, 34 s, UAV 3 flying ``law_probes:ExtremalEscape3D`` (by import path) from its
    first sight of obstacle 1: (clearance kept, the 3-D bound, the planar bound, lowest
    altitude, run status), in the reading's distance."""
    from uavform.sim.loop import simulate

    data = paper_dict("paper_b")
    data["timing"]["duration_s"] = 34.0
    data["readings"]["avoidance_distance"] = reading
    data["law"] = {"name": "law_probes:ExtremalEscape3D", "params": params}
    sc = scenario_from_dict(data)
    result = simulate(sc, level)
    hist = result.history
    rel = hist["p"][:, 2] - np.asarray(sc.obstacles[0].center_m)
    dist = np.linalg.norm(rel[:, :2] if reading == "horizontal" else rel, axis=-1)
    seen = first_sight(hist, sc, 2, 0)
    planar_roll_in = escape.roll_in_for(sc, level)
    bound = bound_for_3d(seen, sc, params.get("roll_in_s", 0.0), load_roll_in_s=params.get("load_roll_in_s"))
    return (dist.min() - 16.5, bound.clearance(16.5), bound_for(seen, sc, planar_roll_in).clearance(16.5),
            hist["p"][:, 2, 2].min(), result.status)


def test_the_extremal_flown_at_the_point_mass_reaches_the_3d_bound():
    """The bound's own extremal (a push-over turn on paper_b), flown open loop through the
    pipeline by a law loaded by import path, keeps the bound within 0.5 m, above the ground;
    the issue's probe (a descending turn at n = 2, 80 deg, then a wings-level pull-out) keeps
    22.0 m, within the 3-D bound and beyond the planar one."""
    kept, bound, planar, lowest, status = _fly_extremal()
    assert status == "ok" and lowest > 0.0
    assert bound - 0.5 <= kept <= bound + 0.05
    probe, bound_again, _, _, _ = _fly_extremal(bank_deg=80.0)
    assert bound_again == bound
    assert planar + 4.0 < probe < bound


@pytest.mark.slow
@pytest.mark.parametrize("geometry", GEOMETRIES)
def test_a_direct_optimiser_of_piecewise_constant_controls_does_not_beat_the_3d_bound(geometry):
    """Direct single shooting: (n, phi) on 8 segments of 0.25 s and the thrust at zero (the
    extremal's), optimised by Powell's method from three starts (the level turn, the steepest
    descending turn, a push-over turn), the ground a penalty. The best it finds is the bound,
    from below (it is the family's optimum, not a better one)."""
    from scipy.optimize import minimize

    speed, offset, start, dh, alt, horizontal = geometry
    bound = escape_bound_3d(speed, offset, start, dh, altitude_m=alt, horizontal=horizontal).miss_m
    seg = 8
    switch = np.append(np.arange(1, seg) * 0.25, 99.0)[None]

    def miss(x):
        n = np.clip(x[:seg], LIMITS.n_g_min, LIMITS.n_g_max)[None]
        phi = np.clip(x[seg:], -LIMITS.bank_max_rad, LIMITS.bank_max_rad)[None]
        value = _flown_misses((n, phi, np.zeros_like(n), switch), speed, offset, start, dh, alt, horizontal, dt=0.01)[0]
        return -value if np.isfinite(value) else 0.0

    best = 0.0
    for n0, phi0 in ((2.0, -math.radians(60.0)), (2.0, -math.radians(80.0)), (-1.5, math.radians(40.0))):
        x0 = np.concatenate([np.full(seg, n0), np.full(seg, phi0)])
        res = minimize(miss, x0, method="Powell", options={"maxfev": 1000, "xtol": 1e-3, "ftol": 1e-4})
        best = max(best, -res.fun)
    assert best <= bound + 0.1, (best, bound)
    assert best >= bound - 1.5  # eight segments come close: the search is not vacuous


def _model_step(n_cmd, phi_cmd, load_s, bank_s, seconds, speed, dt=0.001):
    """The 3-D bound's roll-in model flying a step command from level flight: the point mass (4)
    with the load factor and the bank each the moving average of its command over its time
    (a ramp), thrust zero; positions every 0.05 s."""
    c0, c1 = drag_coefficients(AIRFRAME)
    x, v, gam, chi, out = np.zeros(3), speed, 0.0, 0.0, []
    for k in range(int(round(seconds / dt)) + 1):
        t = k * dt
        if k % 50 == 0:
            out.append(x.copy())
        n = 1.0 + min(1.0, t / load_s) * (n_cmd - 1.0)
        phi = min(1.0, t / bank_s) * phi_cmd
        d = c0 * v * v + c1 * n * n / (v * v)
        x = x + dt * v * np.array([math.cos(gam) * math.cos(chi), math.cos(gam) * math.sin(chi), math.sin(gam)])
        v, gam, chi = (v + dt * (-d / AIRFRAME.mass_kg - G * math.sin(gam)),
                       gam + dt * G * (n * math.cos(phi) - math.cos(gam)) / v, chi + dt * G * n * math.sin(phi) / (v * math.cos(gam)))
    return np.array(out)


@pytest.mark.slow
def test_the_uav20_roll_in_channels_match_the_airframe():
    """Steps from level flight at 58 m/s to the level turn (2 g, 60 deg), the steepest descending
    turn (2 g, 80 deg), a push-over (-1.5 g) and a banked push-over (-1.5 g, 40 deg), thrust zero,
    flown by the 6-DOF airframe: the 3-D bound's model (load factor over UAV20_LOAD_ROLL_IN_S,
    bank over UAV20_BANK_ROLL_IN_S) follows each path across the track within 1.5 m over the
    1.8 s of an escape (the planar bound's single 0.65 s ramp of the lift is 5.8 m off the
    push-over)."""
    from uavform.guidance.wind import GustField
    from uavform.laws.escape import UAV20_BANK_ROLL_IN_S, UAV20_LOAD_ROLL_IN_S
    from uavform.plants import make_plant
    from uavform.plants.base import Command

    data = paper_dict("paper_b")
    data.update(uavs=[{"id": 1, "position_m": [0.0, 0.0, 80.0], "speed_mps": 58.0}], graph={"edges": []},
                formation_offsets_m=[[0.0, 0.0, 0.0]], obstacles=[],
                reference={"start_m": [0.0, 0.0, 80.0], "velocity_mps": [58.0, 0.0, 0.0], "access": [1]})
    data["gust"]["enabled"] = False
    sc = scenario_from_dict(data)
    dt = 1.0 / sc.timing.guidance_rate_hz
    for n_g, bank in ((2.0, 60.0), (2.0, 80.0), (-1.5, 0.0), (-1.5, 40.0)):
        plant = make_plant("jsbsim", sc, GustField(sc.gust, 1, 0), 0)
        path = []
        for k in range(int(round(1.8 / dt)) + 1):
            path.append(plant.state().p[0].copy())
            plant.advance(Command(np.zeros((1, 3)), np.array([n_g]), np.array([math.radians(bank)]), np.array([0.0])),
                          k * dt, dt)
        flown = np.array(path) - path[0]
        model = _model_step(n_g, math.radians(bank), UAV20_LOAD_ROLL_IN_S, UAV20_BANK_ROLL_IN_S, 1.8, 58.0)
        error = np.abs(model - flown)
        # across the track (the escape) within 1.5 m; along it the airframe's drag at zero thrust
        # is a little less than (66)'s, 1.7 m over the 1.8 s
        assert error[:, 1:].max() < 1.5 and error[:, 0].max() < 2.0, (n_g, bank, error.max(axis=0))


@pytest.mark.slow
def test_the_extremal_flown_at_the_6dof_level_reaches_the_3d_bound():
    """The same extremal flown on the uav20 airframe (6-DOF) from UAV 3's first sight of obstacle
    1 on paper_b keeps the 6-DOF 3-D bound (its two roll-in channels) within the roll-in model's
    1.5 m path error, above the ground; the planar 6-DOF bound is far below."""
    from uavform.laws.escape import UAV20_BANK_ROLL_IN_S, UAV20_LOAD_ROLL_IN_S

    kept, bound, planar, lowest, _ = _fly_extremal("jsbsim", roll_in_s=UAV20_BANK_ROLL_IN_S,
                                                   load_roll_in_s=UAV20_LOAD_ROLL_IN_S)
    assert lowest > 0.0
    assert abs(kept - bound) < 1.5
    assert kept > planar + 5.0


def test_under_the_horizontal_reading_clearance_and_bounds_are_horizontal():
    """Obstacle 1 raised 30 m, the `horizontal` reading (a vertical cylinder): the clearance
    metrics.json reports is the horizontal one (the height difference is no margin), and so
    are both bounds (the planar one adds no vertical offset; the 3-D one is the cylinder's)."""
    from uavform.sim.loop import simulate
    from uavform.sim.metrics import compute_metrics

    data = paper_dict("paper_b")
    data["timing"]["duration_s"] = 35.0
    data["readings"]["avoidance_distance"] = "horizontal"
    data["obstacles"][0]["center_m"][2] += 30.0
    data["law"] = {"name": "limit_aware"}
    sc = scenario_from_dict(data)
    result = simulate(sc, "point-mass")
    o = compute_metrics(result)["obstacle_distances_m"][0]
    horizontal = np.linalg.norm(result.history["p"][:, :, :2] - np.asarray(sc.obstacles[0].center_m[:2]), axis=-1)
    assert o["clearance_m"] == pytest.approx(horizontal.min() - 16.5)
    assert o["clearance_m"] < (result.history["distance"][:, :, 4].min() - 16.5) - 10.0  # 3-D would add the height
    seen = first_sight(result.history, sc, 2, 0)
    planar = escape_bound(seen.speed_mps, seen.offset_m, seen.start_distance_m, roll_in_s=0.0,
                          wind_along=seen.wind_along_mps)
    assert bound_for(seen, sc, 0.0).miss_m == pytest.approx(planar.miss_m)
    b3 = bound_for_3d(seen, sc, 0.0)
    assert b3.manoeuvre == "descending" and o["escape_bound_clearance_m"] == pytest.approx(b3.clearance(16.5))


# --- many encounters in one integration -------------------------------------------------------
# (speed, offset, horizontal start distance, vertical offset, altitude, flight-path angle, wind):
# GEOMETRIES' encounters and others that take other paths through the integration: no ground
# (infinite altitude), a climb and a descent at first sight, a tail and a head wind, an object
# dead ahead (the sides tie), one off to the side and never ahead, one seen 12 m above the ground.
ENCOUNTERS = [(58.5, 2.9, 112.2, 4.0, 80.0, 0.0, 0.0), (57.0, 10.0, 115.0, 0.0, 80.0, 0.0, 0.0),
              (50.0, 0.0, 115.0, -5.0, 35.0, 0.0, 0.0), (62.0, 25.0, 115.0, 8.0, math.inf, 0.05, 2.0),
              (45.0, -6.0, 100.0, -20.0, 12.0, -0.08, -1.5), (58.0, 130.0, 115.0, 4.0, 80.0, 0.0, 0.0),
              (59.0, -1.0, 114.0, 30.0, 90.0, -0.02, 1.0)]


def _same(a, b) -> bool:
    """Two bounds equal field by field, to the bit (NaN equal to NaN)."""
    import dataclasses

    return all(x == y or (isinstance(x, float) and math.isnan(x) and math.isnan(y))
               for x, y in zip(dataclasses.astuple(a), dataclasses.astuple(b)))


@pytest.mark.parametrize("roll_in,load_roll_in,horizontal", [(0.0, None, False), (0.65, None, False), (0.7, 0.3, False),
                                                            (0.7, 0.3, True)])
def test_a_batch_of_encounters_gives_each_the_bound_it_has_alone(roll_in, load_roll_in, horizontal):
    """escape_bounds_3d flies every encounter's candidates in one integration; what couples
    candidates (the coast step, the pruning, the time span) is per encounter, so each bound is
    the one escape_bound_3d gives that encounter alone, to the bit, whatever flies beside it
    (here the encounters in two orders)."""
    cols = [list(c) for c in zip(*ENCOUNTERS)]
    speed, offset, start, dh, alt, gamma, wind = cols
    alone = [escape_bound_3d(*e[:4], roll_in_s=roll_in, wind_along=e[6], altitude_m=e[4], horizontal=horizontal,
                             gamma_rad=e[5], load_roll_in_s=load_roll_in) for e in ENCOUNTERS]
    together = escape.escape_bounds_3d(speed, offset, start, dh, roll_in_s=roll_in, wind_along=wind, altitude_m=alt,
                                       horizontal=horizontal, gamma_rad=gamma, load_roll_in_s=load_roll_in)
    assert len(together) == len(ENCOUNTERS) and all(_same(a, b) for a, b in zip(alone, together))
    backwards = escape.escape_bounds_3d(speed[::-1], offset[::-1], start[::-1], dh[::-1], roll_in_s=roll_in,
                                        wind_along=wind[::-1], altitude_m=alt[::-1], horizontal=horizontal,
                                        gamma_rad=gamma[::-1], load_roll_in_s=load_roll_in)
    assert all(_same(a, b) for a, b in zip(alone, backwards[::-1]))
    paths = {(b.manoeuvre, None if math.isnan(b.elevation_deg) else b.elevation_deg, b.pull_out_factor) for b in alone}
    assert len(paths) >= 4  # not one path through the integration for all


def test_the_bounds_of_many_flown_encounters_are_each_encounters_own():
    """bound_for_3d_many: encounters of scenarios with different limits and readings and of
    different roll-ins, interleaved, are grouped into batches of shared constants and come
    back in their order, each bound_for_3d's of its encounter."""
    sc = scenario_from_dict(paper_dict("paper_b"))
    data = paper_dict("paper_b")
    data["readings"]["avoidance_distance"] = "horizontal"
    data["limits"]["n_g_max"] = 2.5
    other = scenario_from_dict(data)
    encounters = [escape.Encounter(0.0, e[0] * math.cos(e[5]), e[1], e[2], e[3], e[6], e[4], e[5]) for e in ENCOUNTERS]
    items = [(e, (sc, other)[j % 2], (0.0, 0.65)[j % 3 == 0], None) for j, e in enumerate(encounters)]
    many = escape.bound_for_3d_many(items)
    assert all(_same(b, bound_for_3d(e, s, r, load_roll_in_s=lr)) for b, (e, s, r, lr) in zip(many, items))
    assert escape.bound_for_3d_many([]) == []


def test_a_guessed_refinement_is_the_refinement(monkeypatch):
    """A batch of few encounters flies, beside the grid, the refinements around recent grid
    bests; one that turns out to be around this grid's best is used as its refinement. The bound
    is the same whether the guess hits (the encounter bounded again), misses (no recent bests,
    or only others') or none is flown."""
    geometry = dict(roll_in_s=0.0, altitude_m=80.0)
    monkeypatch.setattr(escape, "_RECENT_BESTS", [])
    missed = escape_bound_3d(58.5, 2.9, 112.2, 4.0, **geometry)
    assert len(escape._RECENT_BESTS) == 1  # its grid's best, refined after the grid
    hit = escape_bound_3d(58.5, 2.9, 112.2, 4.0, **geometry)
    monkeypatch.setattr(escape, "_RECENT_BESTS", [(-1.0, math.radians(30.0), 0.5), (1.0, 0.0, 1.0)])
    others = escape_bound_3d(58.5, 2.9, 112.2, 4.0, **geometry)
    monkeypatch.setattr(escape, "ESCAPE_3D_GUESSES", 0)
    none = escape_bound_3d(58.5, 2.9, 112.2, 4.0, **geometry)
    assert missed.manoeuvre == "push-over" and _same(missed, hit) and _same(missed, others) and _same(missed, none)
