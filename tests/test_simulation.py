"""Runs of the two idealized levels: determinism, the paper's Section V.A outcomes, faults
that end a run with its history kept, and the gust (67) the point mass flies in."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import paper_dict
from uavform.sim.metrics import compute_metrics
from uavform.config.scenario import scenario_from_dict
from uavform.sim.loop import simulate
from uavform.guidance.wind import GustField

LEVELS = ("double-integrator", "point-mass")


@pytest.fixture(scope="module")
def paper_a_runs(reference_run):
    """The full 100 s run of paper_a per level, with its metrics (the session's shared flight)."""
    return {level: (r := reference_run("paper_a", level), r.metrics) for level in LEVELS}


@pytest.fixture(scope="module")
def short_a(paper_a):
    return paper_a.with_changes(timing={"duration_s": 8.0})


def _same_history(a, b):
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k], equal_nan=True) for k in a)


# --- determinism -------------------------------------------------------------------------
@pytest.mark.parametrize("level", LEVELS)
def test_same_scenario_and_seed_give_a_bit_identical_history(short_a, level):
    assert _same_history(simulate(short_a, level, seed=5).history, simulate(short_a, level, seed=5).history)


def test_logged_rows_take_the_row_assignments_for_a_value_to_broadcast(short_a):
    """A tick's (n,) rows are logged with one copy into their block; a plant extra that is not
    an (n,) row (here a scalar) takes the rows' own assignments: broadcast over the UAVs, the
    other histories the block's, and every history handed out contiguous."""
    from uavform.plants import make_plant
    from uavform.setup import resolve
    from uavform.sim.loop import Simulation

    setup = resolve(short_a, "point-mass", 5)
    inner = make_plant("point-mass", setup.plant_spec, GustField(short_a.gust, short_a.n_uav, 5), 5)

    class ScalarExtra:  # the point mass with one more logged value, a scalar
        level, extra_names = inner.level, inner.extra_names + ("constant",)

        def __getattr__(self, name):
            return getattr(inner, name)

        def state(self):
            state = inner.state()
            state.extras = {**state.extras, "constant": 2.5}
            return state

    flown = Simulation(setup, plant=ScalarExtra()).run().history
    plain = simulate(short_a, "point-mass", seed=5).history
    assert flown.pop("constant").tolist() == [[2.5] * short_a.n_uav] * len(plain["t"])
    assert _same_history(flown, plain) and len(plain["t"]) > 100
    assert all(value.flags.c_contiguous for value in (*flown.values(), *plain.values()))


def test_the_seed_changes_the_point_mass_through_the_gust_only(short_a):
    pm5, pm6 = simulate(short_a, "point-mass", seed=5), simulate(short_a, "point-mass", seed=6)
    assert not np.array_equal(pm5.history["wind_along"], pm6.history["wind_along"])
    assert not np.array_equal(pm5.history["p"], pm6.history["p"])
    calm = short_a.with_changes(gust={"enabled": False})
    assert _same_history(simulate(calm, "point-mass", seed=5).history, simulate(calm, "point-mass", seed=6).history)


# --- Section V.A outcomes (the paper's Figs. 5-10) ---------------------------------------
@pytest.mark.parametrize("level", LEVELS)
def test_paper_a_forms_the_rhombus_and_tracks_the_reference(paper_a_runs, level):
    result, m = paper_a_runs[level]
    hist = result.history
    assert result.status == "ok" and result.end_time_s == 100.0 and not m["collision"]
    assert len(hist["t"]) == 2001 and np.isfinite(hist["p"]).all()
    # Reference at h = 80 m and [60, 0, 0] m/s; every offset has +1 m of height, UAV 1 tracks
    # p_ref itself, so all end near 80 m. The slowest closed-loop mode decays with a time
    # constant of ~24 s, so after 100 s a few per cent of the initial errors remain.
    for h in m["final_altitude_m"].values():
        assert abs(h - 80.0) < 2.0
    for v in m["final_velocity_mps"].values():
        np.testing.assert_allclose(v, [60.0, 0.0, 0.0], atol=0.5)
    initial_error = np.linalg.norm(hist["p"][0, 0] - np.array(result.scenario.reference.start_m))  # 100.5 m
    assert m["tracking_error_final_m"] < 0.05 * initial_error
    assert m["tracking_velocity_error_final_mps"] < 0.5
    assert m["formation_error_final_m"] < 5.0
    # the errors decay: half-way they were larger
    half = len(hist["t"]) // 2
    p_ref_half = np.array(result.scenario.reference.start_m) + np.array(result.scenario.reference.velocity_mps) * hist["t"][half]
    assert np.linalg.norm(hist["p"][half, 0] - p_ref_half) > m["tracking_error_final_m"]


@pytest.mark.parametrize("level", LEVELS)
def test_paper_a_uavs_2_and_3_enter_each_others_detection_region(paper_a_runs, level):
    result, m = paper_a_runs[level]
    pairs = {(e["uav"], e["object"]) for e in m["detection_events"]}
    assert {(2, "UAV 3"), (3, "UAV 2")} <= pairs
    # avoidance then acted on them: a nonzero avoidance acceleration while in range
    det = result.history["in_detection"][:, 1, 2]
    assert det.any() and np.abs(result.history["accel_avoid"][det, 1]).max() > 0
    # and they stayed outside each other's collision region by far (R + r = 101.5 m)
    assert m["min_separation_pair"] == [2, 3] and m["min_separation_m"] > 50.0


def test_paper_a_levels_agree(paper_a_runs):
    """The point mass with feedback linearisation (6) flies the law's accelerations, so it
    ends where the double integrator does. The residual (measured: 1.0 m, 0.08 m/s) comes
    from the saturated first ~3 s, which the double integrator does not have."""
    di, pm = paper_a_runs["double-integrator"][0].history, paper_a_runs["point-mass"][0].history
    assert pm["saturated"][pm["t"] > 5.0].sum() == 0
    np.testing.assert_allclose(pm["p"][-1], di["p"][-1], atol=2.0)
    np.testing.assert_allclose(pm["v"][-1], di["v"][-1], atol=0.2)


def test_point_mass_realises_the_commanded_acceleration_when_unsaturated(paper_a_runs):
    """Feedback linearisation: over an unsaturated tick the velocity change is the law's
    acceleration, up to the change of (V, gamma, chi) within the 0.05 s tick."""
    hist = paper_a_runs["point-mass"][0].history
    dt = np.diff(hist["t"])[:, None, None]
    realised = np.diff(hist["v"], axis=0) / dt
    free = ~hist["saturated"][:-1].any(axis=2)
    err = np.linalg.norm(realised - hist["accel_cmd"][:-1], axis=2)[free]
    assert free.mean() > 0.5
    assert np.median(err) < 0.05 and np.percentile(err, 99) < 0.5


def test_point_mass_logged_airspeed_is_ground_speed_minus_wind(paper_a_runs):
    hist = paper_a_runs["point-mass"][0].history
    np.testing.assert_allclose(hist["airspeed_mps"], hist["V"] - hist["wind_along"], atol=1e-9)


# --- faults ------------------------------------------------------------------------------
def _check_truncated_history(result):
    hist = result.history
    n = len(hist["t"])
    assert all(len(v) == n for v in hist.values())
    assert np.isfinite(hist["p"]).all() and np.isfinite(hist["v"]).all()
    dt = 1.0 / result.scenario.timing.guidance_rate_hz
    assert result.end_time_s < result.scenario.timing.duration_s
    # ticks at k dt up to the tick at (or just after) the fault
    np.testing.assert_allclose(hist["t"][:-1], np.arange(n - 1) * dt, atol=1e-9)
    assert hist["t"][-2] < result.end_time_s <= hist["t"][-1] + 1e-9


@pytest.mark.parametrize("level", LEVELS)
def test_steep_descent_from_low_altitude_ends_in_ground_contact(level):
    """UAV 1 at 5 m descending at gamma = -30 deg (20 m/s down at 40 m/s): the law pulls up
    but cannot cancel 20 m/s of sink within 5 m (that needs 40 m/s^2 at once)."""
    data = paper_dict()
    data["uavs"][0].update(position_m=[0.0, -200.0, 5.0], gamma_deg=-30.0)
    result = simulate(scenario_from_dict(data), level)
    assert result.status == "ground_contact" and result.fault_uav == 0
    _check_truncated_history(result)
    h = result.history["p"][:, 0, 2]
    assert h[-1] <= 0.0 < h[-2] and np.all(h[:-1] > 0)
    # 0.25 s at a constant sink; the pull-up (unbounded on the double integrator) delays it
    assert 0.25 <= result.end_time_s == result.history["t"][-1] < 1.0
    assert compute_metrics(result)["status"] == "ground_contact"


@pytest.mark.parametrize("level", LEVELS)
def test_head_on_pair_without_avoidance_collides(level):
    """Two UAVs 30 m apart closing at 100 m/s, the same formation slot, a detection radius
    of 2 m (avoidance only inside 3.5 m): the consensus term alone cannot stop them."""
    data = paper_dict()
    data["uavs"] = [{"id": 1, "position_m": [0.0, 0.0, 80.0], "speed_mps": 50.0},
                    {"id": 2, "position_m": [30.0, 0.0, 80.0], "speed_mps": 50.0, "chi_deg": 180.0}]
    data["graph"] = {"edges": [[1, 2]]}
    data["formation_offsets_m"] = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    data["reference"].update(start_m=[0.0, 0.0, 80.0], access=[1])
    data["obstacles"] = []
    data["radii"]["detection_m"] = 2.0
    result = simulate(scenario_from_dict(data), level)
    assert result.status == "collision" and result.fault_uav in (0, 1)
    _check_truncated_history(result)
    assert result.end_time_s < 30.0 / 50.0  # before they would meet at half the closing speed
    # independent check of the between-tick detection: on the last logged segment the
    # linearly interpolated separation dips to 2r = 3 m or less, on none before it
    sep = result.history["p"][:, 0] - result.history["p"][:, 1]
    s = np.linspace(0.0, 1.0, 2001)[:, None]
    last = np.linalg.norm(sep[-2] + s * (sep[-1] - sep[-2]), axis=1)
    assert last.min() <= 3.0 and np.all(np.linalg.norm(sep[:-1], axis=1) > 3.0)
    assert compute_metrics(result)["collision"]


# --- gust (67) ---------------------------------------------------------------------------
def _gust(paper_a, **changes):
    return GustField(paper_a.gust.model_copy(update=changes), 3, seed=1)


def test_gust_67_mean_speed_at_80_m(paper_a):
    # 0.215 * 4 * log10(80) + 0.285 * 4 = 0.86 * 1.90309 + 1.14 = 2.7767 m/s
    wind = _gust(paper_a, turbulence_sigma_mps=0.0)
    np.testing.assert_allclose(wind.speed(3.0, np.array([80.0, 10.0, 1000.0])),
                               [2.7767, 0.86 + 1.14, 0.86 * 3 + 1.14], atol=1e-4)


def test_gust_turbulence_is_seeded_held_and_has_the_stated_spread(paper_a):
    wind = _gust(paper_a)
    hold, sigma = paper_a.gust.turbulence_hold_s, paper_a.gust.turbulence_sigma_mps
    samples = np.array([wind.turbulence(k * hold + 0.3 * hold) for k in range(3000)])
    assert samples.std() == pytest.approx(sigma, rel=0.05) and abs(samples.mean()) < 0.05
    np.testing.assert_array_equal(wind.turbulence(7 * hold), wind.turbulence(7.99 * hold))  # held
    np.testing.assert_array_equal(_gust(paper_a).turbulence(42.0), wind.turbulence(42.0))  # seeded
    assert not np.array_equal(GustField(paper_a.gust, 3, seed=2).turbulence(42.0), wind.turbulence(42.0))


@pytest.mark.parametrize("direction_deg,velocity,sign", [
    (0.0, [60.0, 0.0, 0.0], +1),   # air moving north, UAV flying north: tailwind
    (0.0, [-60.0, 0.0, 0.0], -1),  # flying south: headwind
    (0.0, [0.0, 60.0, 0.0], 0),    # flying east: crosswind, no along-track part
    (90.0, [0.0, 60.0, 0.0], +1),  # air moving east, flying east
    (180.0, [60.0, 0.0, 0.0], -1),
])
def test_wind_along_track_sign(paper_a, direction_deg, velocity, sign):
    wind = _gust(paper_a, direction_deg=direction_deg, turbulence_sigma_mps=0.0)
    v = np.tile(velocity, (3, 1))
    along = wind.along_track(0.0, np.full(3, 80.0), v / np.linalg.norm(v, axis=1, keepdims=True))
    np.testing.assert_allclose(along, sign * 2.7767, atol=1e-4)


def test_tailwind_lowers_the_point_mass_airspeed(paper_a_runs):
    """paper_a's gust blows toward +x along the track: airspeed = V - V_w < V."""
    hist = paper_a_runs["point-mass"][0].history
    assert np.all(hist["wind_along"][1:] > 1.0)
    assert np.all(hist["airspeed_mps"][1:] < hist["V"][1:])
