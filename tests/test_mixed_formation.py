"""Mixed formations (uavs[i].airframe, uavs[i].limits): the point mass and the inverse map fly
each UAV with its own constants and limits, the double integrator is unchanged, the 6-DOF
level loads each UAV's airframe, and scenarios/paper_a_mixed.yaml (aerosonde, uav7, uav20,
uav20) flies at every level."""

from __future__ import annotations

import numpy as np
import pytest

from uavform import simulate
from uavform.config.scenario import load_scenario as load_data
from uavform.errors import InputError
from uavform.guidance.inverse_map import InverseMap, Saturation, drag
from uavform.guidance.wind import GustField
from uavform.plants.base import Command
from uavform.plants.point_mass import PointMass
from uavform.setup import load_scenario, resolve

MIXED = "scenarios/paper_a_mixed.yaml"
AIRFRAMES = ["aerosonde", "uav7", "uav20", "uav20"]


@pytest.fixture(scope="module")
def setup():
    return resolve(load_scenario(MIXED), "point-mass")


def test_each_uav_resolves_its_own_airframe_and_limits(setup):
    assert [a.name for a in setup.uav_airframes] == AIRFRAMES
    assert setup.uav_airframes[2] is setup.uav_airframes[3] is setup.airframe   # one resolution shared
    masses = [c.mass_kg for c in setup.uav_constants()]
    assert masses == pytest.approx([11.0, 7.0, 20.0, 20.0])
    assert [lim.thrust_max_n for lim in setup.uav_limits()] == [36.4, 60.0, 125.0, 125.0]
    assert np.degrees(setup.uav_limits()[0].bank_max_rad) == pytest.approx(70.0)


def test_law_context_carries_each_uavs_constants_limits_and_roll_in(setup):
    """A law is built with each UAV's own constants, limits and roll-in time (a law that reads
    only the scenario-level ones sees the first airframe's for all)."""
    ctx = setup.law_context
    assert ctx.mixed
    assert [ctx.constants_of(i).mass_kg for i in range(4)] == pytest.approx([11.0, 7.0, 20.0, 20.0])
    assert [ctx.control_limits_of(i).thrust_max_n for i in range(4)] == [36.4, 60.0, 125.0, 125.0]
    assert all(ctx.roll_in_s_of(i) == 0.0 for i in range(4))   # the point mass answers at once
    # as UAV i flies it: the scenario with that UAV's airframe and limits in its place
    aerosonde = setup.scenario.as_flown_by(0)
    assert aerosonde.airframe.jsbsim == "aerosonde" and aerosonde.limits.thrust_max_n == 36.4
    single = resolve(load_scenario("scenarios/paper_a.yaml"), "point-mass")
    assert not single.law_context.mixed
    assert single.law_context.constants_of(3) is single.law_context.airframe_constants
    assert single.scenario.as_flown_by(2) is single.scenario


def test_point_mass_flies_each_uav_with_its_own_mass_and_drag(setup):
    """Level flight, wings level, 1 g, the same 20 N thrust for all: over a short tick each UAV's
    speed changes by (T - D_i(V, 1 g)) / m_i, its own drag (66) and mass."""
    sc = setup.scenario.with_changes(gust={"enabled": False})
    spec = resolve(sc, "point-mass").plant_spec
    plant = PointMass(spec, GustField(sc.gust, sc.n_uav, 0))
    v0 = plant.speed.copy()
    n = sc.n_uav
    dt = 1e-3
    plant.advance(Command(np.zeros((n, 3)), np.ones(n), np.zeros(n), np.full(n, 20.0)), 0.0, dt)
    for i, c in enumerate(setup.uav_constants()):
        expected = (20.0 - float(drag(np.array([v0[i]]), np.array([1.0]), c)[0])) / c.mass_kg
        assert (plant.speed[i] - v0[i]) / dt == pytest.approx(expected, rel=1e-3)
    # the UAVs differ: a single airframe's constants would not give these
    rates = (plant.speed - v0) / dt
    assert len(set(np.round(rates, 3))) == n


def test_inverse_map_and_saturation_use_each_uavs_constants_and_limits(setup):
    """The run's map on a common demand equals each UAV's own map row by row; the thrust is
    clipped at each UAV's own limit (36.4 N for the aerosonde, 125 N for a uav20)."""
    from uavform.guidance.pipeline import Guidance  # noqa: PLC0415

    sc = setup.scenario
    g = Guidance(sc, sc.seed, setup=setup)
    n = sc.n_uav
    accel = np.tile([3.0, 1.0, 0.5], (n, 1))
    velocity = np.tile([28.0, 0.0, 0.0], (n, 1))
    cmd = g.inverse_map(accel, velocity, 0.0)
    r = sc.readings
    for i, c in enumerate(setup.uav_constants()):
        own = InverseMap(c, r.bank_branch, r.drag_airspeed)(accel[i:i + 1], velocity[i:i + 1])
        assert cmd.thrust_n[i] == own.thrust_n[0] and cmd.n_g[i] == own.n_g[0] and cmd.phi_rad[i] == own.phi_rad[0]
    big = type(cmd)(n_g=np.ones(n), phi_rad=np.full(n, 1.5), thrust_n=np.full(n, 500.0))
    out = g.saturate(big)
    assert out.thrust_n.tolist() == [36.4, 60.0, 125.0, 125.0]
    assert np.degrees(out.phi_rad).tolist() == pytest.approx([70.0, 80.0, 80.0, 80.0])
    for i, lim in enumerate(setup.uav_limits()):
        own = Saturation(lim)(type(cmd)(n_g=np.ones(1), phi_rad=np.full(1, 1.5), thrust_n=np.full(1, 500.0)))
        assert out.saturated[i].tolist() == own.saturated[0].tolist()


def test_double_integrator_is_unchanged_by_the_uavs_airframes():
    """The double integrator flies the law's acceleration: the same history with or without the
    UAVs' own airframes and limits (the law sees the scenario's)."""
    sc = load_data(MIXED)
    data = sc.to_dict()
    for u in data["uavs"]:
        u.pop("airframe", None)
        u.pop("limits", None)
    from uavform.config.scenario import scenario_from_dict  # noqa: PLC0415

    plain = scenario_from_dict(data)
    a, b = simulate(sc, "double-integrator"), simulate(plain, "double-integrator")
    assert np.array_equal(a.history["p"], b.history["p"])


@pytest.mark.parametrize("level", ["double-integrator", "point-mass", "jsbsim"])
def test_paper_a_mixed_flies_at_every_level(level):
    """No collision, the formation settles (< 5 m, < 1 m/s), ends on the reference within 2 m
    (double integrator 0.95 m, point mass 0.82 m, 6-DOF 1.77 m) and near 80 m."""
    run = simulate(MIXED, level)
    m = run.metrics
    assert run.status == "ok" and not m["collision"]
    assert m["min_separation_m"] > 2 * 0.375
    assert m["formation_settle_time_s"] is not None and m["formation_settle_time_s"] < 35.0
    assert m["tracking_error_final_m"] < 2.5
    assert all(abs(h - 80.0) < 2.0 for h in m["final_altitude_m"].values())


def test_six_dof_level_loads_each_uavs_airframe():
    from uavform.plants import make_plant  # noqa: PLC0415

    sc = load_scenario(MIXED)
    spec = resolve(sc, "jsbsim").plant_spec
    plant = make_plant("jsbsim", spec, GustField(sc.gust, sc.n_uav, 0), 0)
    assert [f.name for f in plant.folders] == AIRFRAMES
    masses = [a.airframe.trim_result().mass_kg for a in plant.aircraft]
    assert masses == pytest.approx([11.0, 7.0, 20.0, 20.0], rel=1e-6)


def test_a_uavs_limits_beyond_its_airframe_are_refused(tmp_path):
    text = open(MIXED).read().replace("limits: {thrust_max_n: 36.4, bank_max_deg: 70}", "limits: {bank_max_deg: 70}")
    path = tmp_path / "mixed.yaml"
    path.write_text(text)
    with pytest.raises(InputError) as exc:
        load_scenario(path)
    assert exc.value.field == "uavs[0].limits.thrust_max_n"
    assert "36.4 N" in exc.value.expected


def test_a_single_airframe_scenario_dumps_as_before():
    sc = load_scenario("scenarios/paper_a.yaml")
    assert not sc.mixed
    assert set(sc.to_dict()["uavs"][0]) == {"id", "position_m", "speed_mps", "gamma_deg", "chi_deg"}


# --- escape bounds per UAV (scenarios/paper_b_mixed.yaml: obstacle 2 on the aerosonde's path) ---

MIXED_B = "scenarios/paper_b_mixed.yaml"


@pytest.fixture(scope="module")
def flown_b():
    """scenarios/paper_b_mixed.yaml at the point mass (about a second)."""
    return simulate(MIXED_B, "point-mass")


def _aerosonde_encounter(run):
    from uavform.laws.escape import first_sight  # noqa: PLC0415

    sc = run.scenario
    o = run.metrics["obstacle_distances_m"][1]
    assert o["uav"] == 1 and sc.uav_airframe(0).jsbsim == "aerosonde"   # obstacle 2 is the aerosonde's
    return sc, o, first_sight(run.history, sc, 0, 1), sc.radii.uav_m + sc.obstacles[1].radius_m


def _own_bound_3d(sc, seen, i, roll_in_s, load_roll_in_s=None):
    """escape_bound_3d of the encounter with UAV i's own limits and constants, called directly."""
    import math  # noqa: PLC0415

    from uavform.laws.escape import escape_bound_3d  # noqa: PLC0415
    from uavform.plants.spec import airframe_constants  # noqa: PLC0415

    return escape_bound_3d(seen.speed_mps / math.cos(seen.gamma_rad), seen.offset_m, seen.start_distance_m,
                           seen.vertical_offset_m, sc.uav_limits(i).to_control_limits(),
                           airframe_constants(sc.uav_airframe(i)), roll_in_s, seen.wind_along_mps, 0.0,
                           seen.altitude_m, 0.0, False, seen.gamma_rad, load_roll_in_s)


def test_point_mass_bound_of_the_aerosondes_encounter_is_the_aerosondes(flown_b):
    """The run's metrics bound obstacle 2's encounter (flown by the aerosonde) with the
    aerosonde's limits (bank 70 deg, 36.4 N) and constants, not the scenario's uav20 ones. At
    the point mass both turn at the scenario's n = 2 (the bank limit binds neither), so what
    differs is the braking at zero thrust, each one's drag over its mass: the aerosonde loses
    less speed before abeam (30.16 against 29.90 m/s), turns on a wider circle and misses by
    2.5 cm less in a level turn."""
    from uavform.laws.escape import bound_for, bound_for_3d, escape_bound  # noqa: PLC0415
    from uavform.plants.spec import airframe_constants  # noqa: PLC0415

    sc, o, seen, collision = _aerosonde_encounter(flown_b)
    own = _own_bound_3d(sc, seen, 0, 0.0)
    assert o["escape_bound_clearance_m"] == own.clearance(collision)
    assert o["escape_bound_manoeuvre"] == own.manoeuvre
    planar = escape_bound(seen.speed_mps, seen.offset_m, seen.start_distance_m, sc.uav_limits(0).to_control_limits(),
                          airframe_constants(sc.uav_airframe(0)), 0.0, seen.wind_along_mps)
    assert o["escape_bound_planar_clearance_m"] == pytest.approx(
        float(np.hypot(planar.miss_m, seen.vertical_offset_m)) - collision, abs=1e-12)
    # with the scenario-level (uav20) constants and limits the same encounter's bounds differ
    assert bound_for_3d(seen, sc).clearance(collision) != o["escape_bound_clearance_m"]
    as_uav20, as_flown = bound_for(seen, sc), bound_for(seen, sc.as_flown_by(0))
    assert as_flown.clearance(collision) == o["escape_bound_planar_clearance_m"]
    assert as_flown.speed_at_abeam_mps > as_uav20.speed_at_abeam_mps + 0.1
    assert as_flown.clearance(collision) < as_uav20.clearance(collision) - 0.01


def test_six_dof_bound_of_the_aerosondes_encounter_takes_its_own_roll_in(flown_b, monkeypatch):
    """At the 6-DOF level the encounter's bound builds the turn up over the aerosonde's fitted
    roll-in (one short JSBSim flight, kept: not flown again for another encounter or run), not
    over the uav20's two channels; the aerosonde rolls in more slowly, so its bound is smaller.
    The uav20's encounter (obstacle 1) keeps the uav20's constants."""
    from uavform.analyses import escape_bound as eb  # noqa: PLC0415
    from uavform.laws.escape import (UAV20_BANK_ROLL_IN_S, UAV20_LOAD_ROLL_IN_S, UAV20_ROLL_IN_S,  # noqa: PLC0415
                                     fitted_roll_in)
    from uavform.sim.loop import RunResult  # noqa: PLC0415
    from uavform.sim.metrics import _escape_bounds  # noqa: PLC0415

    sc, _, seen, collision = _aerosonde_encounter(flown_b)
    flights = []
    real = eb.roll_in_for

    def counted(scenario, level):
        flights.append(scenario.airframe.jsbsim)
        return real(scenario, level)

    monkeypatch.setattr(eb, "_FITTED", {})
    monkeypatch.setattr(eb, "roll_in_for", counted)
    aerosonde = fitted_roll_in(sc.as_flown_by(0))
    assert eb.encounter_roll_ins(sc, "jsbsim", 0) == (aerosonde, (aerosonde, None))
    assert eb.encounter_roll_ins(sc, "jsbsim", 2) == (UAV20_ROLL_IN_S, (UAV20_BANK_ROLL_IN_S, UAV20_LOAD_ROLL_IN_S))
    # the two encounters of a 6-DOF run, measured on the flown history as its metrics are
    per_obs = [dict(o) for o in flown_b.metrics["obstacle_distances_m"]]
    _escape_bounds(RunResult(scenario=sc, level="jsbsim", seed=1, history=flown_b.history), per_obs)
    _escape_bounds(RunResult(scenario=sc, level="jsbsim", seed=1, history=flown_b.history), per_obs)
    assert flights.count("aerosonde") == 1   # fitted once for every encounter and run after it
    own = _own_bound_3d(sc, seen, 0, aerosonde)
    assert per_obs[1]["escape_bound_clearance_m"] == own.clearance(collision)
    as_uav20 = _own_bound_3d(sc, seen, 2, UAV20_BANK_ROLL_IN_S, UAV20_LOAD_ROLL_IN_S)
    assert aerosonde > UAV20_BANK_ROLL_IN_S
    assert own.clearance(collision) < as_uav20.clearance(collision) - 0.1
    from uavform.laws.escape import first_sight  # noqa: PLC0415

    seen_1 = first_sight(flown_b.history, sc, 2, 0)
    uav20 = _own_bound_3d(sc, seen_1, 2, UAV20_BANK_ROLL_IN_S, UAV20_LOAD_ROLL_IN_S)
    assert per_obs[0]["uav"] == 3 and per_obs[0]["escape_bound_clearance_m"] == uav20.clearance(
        sc.radii.uav_m + sc.obstacles[0].radius_m)


def test_encounter_bounds_and_the_comparison_name_the_aerosonde(flown_b):
    """``uavform escape-bound`` and the comparison's encounter table name each encounter's UAV
    with its airframe in a mixed formation, with the bounds the run's metrics carry."""
    from uavform.analyses.escape_bound import encounter_bounds, text  # noqa: PLC0415
    from uavform.reporting.comparison.data import escape_rows  # noqa: PLC0415
    from uavform.reporting.comparison.text import escape_section  # noqa: PLC0415

    rows = encounter_bounds(flown_b)
    assert [r["airframe"] for r in rows] == ["uav20", "aerosonde"]
    assert rows[1]["3d"]["clearance_m"] == flown_b.metrics["obstacle_distances_m"][1]["escape_bound_clearance_m"]
    assert "UAV 1 (aerosonde) came closest" in text(rows)
    esc = escape_rows(flown_b.scenario, {"point-mass": (flown_b.history, flown_b.metrics)})
    assert [r["airframe"] for r in esc] == ["uav20", "aerosonde"]
    assert "| 1 (aerosonde) |" in escape_section(esc)
    single = simulate("scenarios/paper_b.yaml", "double-integrator")
    assert all(r["airframe"] is None for r in encounter_bounds(single))


@pytest.mark.parametrize("law", ["wang_xin_2013", "consensus_apf"])
def test_the_papers_law_and_consensus_apf_read_no_airframe_constant_or_limit(law, flown_b):
    """Neither law reads a constant or a limit of any airframe (the saturation and the inverse
    map after them are the guidance's, per UAV): built in the mixed formation or with every UAV
    flying the uav20, and handed the input of either, they command the same accelerations bit
    for bit, at ticks where obstacles and UAVs are in sight (so the avoidance term acts too)."""
    import dataclasses  # noqa: PLC0415

    from uavform.config.scenario import scenario_from_dict  # noqa: PLC0415
    from uavform.laws.base import LawInput  # noqa: PLC0415

    data = load_data(MIXED_B).to_dict()
    data["law"] = {"name": law}
    mixed = scenario_from_dict(data)
    for u in data["uavs"]:
        u.pop("airframe", None)
        u.pop("limits", None)
    plain = scenario_from_dict(data)
    built = {}
    for key, sc in (("mixed", mixed), ("plain", plain)):
        setup = resolve(sc, "point-mass")
        built[key] = setup.law.build(setup.law_context), setup.law_context
    assert built["mixed"][1].mixed and not built["plain"][1].mixed
    assert built["mixed"][1].constants_of(0).mass_kg != built["plain"][1].constants_of(0).mass_kg
    hist = flown_b.history
    n = mixed.n_uav
    ticks = [int(k) for k in np.flatnonzero(hist["in_detection"][:, :, n:].any(axis=(1, 2)))[::20]]
    assert len(ticks) >= 3
    for k in ticks:
        p, v, t = hist["p"][k], hist["v"][k], float(hist["t"][k])
        inputs = [LawInput.exact(ctx, p, v, t) for _, ctx in built.values()]
        inputs.append(dataclasses.replace(inputs[0], limits=built["mixed"][1].control_limits_of(0),
                                          airframe=built["mixed"][1].constants_of(0)))
        out = [built["mixed"][0](i).accel for i in inputs] + [built["plain"][0](i).accel for i in inputs]
        assert np.abs(out[0]).max() > 0 and inputs[0].visible[:, n:].any()
        for other in out[1:]:
            assert np.array_equal(other, out[0])


def test_study_report_says_which_uav_flew_what_and_flags_each_against_its_own(tmp_path):
    """A study of a mixed formation: its report names each UAV's airframe and limits, and the
    minimum-speed flag holds each UAV to its own airframe's (the aerosonde's 16 m/s, not the
    scenario-level uav20's 35 m/s), as the comparison report does."""
    from pathlib import Path  # noqa: PLC0415

    from uavform.config.study import load_study  # noqa: PLC0415
    from uavform.reporting.study import write_report  # noqa: PLC0415
    from uavform.sim.batch import run_batch  # noqa: PLC0415

    study = tmp_path / "mixed.yaml"
    study.write_text(f"name: mixed\nbase: {Path(MIXED_B).resolve()}\nlevels: [point-mass]\n"
                     "grid:\n  law.name: [wang_xin_2013]\nkeep_history: false\n")
    run_batch(load_study(study), tmp_path / "out", workers=1)
    text = write_report(tmp_path / "out", plots=False).read_text()
    assert ("UAV 1 `aerosonde` (T max 36.4 N, bank max 70 deg); UAV 2 `uav7` (T max 60 N, bank max 80 deg); "
            "UAV 3 `uav20`") in text
    # at the point mass the uav20s fly below their 35 m/s (24.73 and 24.50 m/s), the aerosonde not below its 16
    assert "UAV 3 slowest 24.73 m/s, below its airframe's minimum speed 35 m/s" in text
    assert "UAV 1 slowest" not in text and "slowest UAV 20.00 m/s" not in text


def test_escape_bound_command_bounds_an_encounter_with_the_named_uavs_airframe(capsys):
    """``uavform escape-bound MIXED --speed ... --uav ID`` takes that UAV's airframe and limits
    (the aerosonde's 70 deg bank caps its descending turn: a smaller 3-D bound than a uav20's
    at 80 deg); without --uav a mixed formation is refused in one line, exit code 2."""
    import json  # noqa: PLC0415

    from uavform.cli import main  # noqa: PLC0415

    numbers = ["--speed", "31.3", "--offset", "-3.84", "--range", "27.2", "--json"]
    out = {}
    for uav in ("1", "3"):
        assert main(["escape-bound", MIXED_B, *numbers, "--uav", uav]) == 0
        out[uav] = json.loads(capsys.readouterr().out)
    assert out["1"]["3d"]["bank_deg"] == pytest.approx(70.0) and out["3"]["3d"]["bank_deg"] == pytest.approx(80.0)
    assert out["1"]["3d"]["miss_m"] < out["3"]["3d"]["miss_m"] - 0.1
    assert main(["escape-bound", "scenarios/paper_b.yaml", *numbers]) == 0
    # the uav20 of the mixed formation is paper_b's (its constants fitted to the uav20's trims, paper_b's the
    # paper's stated ones: the same to 0.1 %)
    assert json.loads(capsys.readouterr().out)["3d"]["miss_m"] == pytest.approx(out["3"]["3d"]["miss_m"], rel=1e-3)
    assert main(["escape-bound", MIXED_B, *numbers]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "mixed formation" in err[0] and "--uav ID (1, 2, 3, 4)" in err[0]


def test_roll_in_is_kept_per_airframe_and_limits(setup):
    """UAVs sharing one airframe but not its limits are measured each with theirs (the fitted
    flight steps to the limits' level turn); the same limits are measured once."""
    airframe = setup.uav_airframes[1]   # the uav7, asked at a made-up level so nothing is kept yet
    calls = []

    def measure(level):
        calls.append(level)
        return 0.5 + 0.1 * len(calls)

    a, b = setup.uav_limits()[0], setup.uav_limits()[2]
    first = airframe.roll_in_s("probe", measure, a)
    assert airframe.roll_in_s("probe", measure, a) == first
    assert airframe.roll_in_s("probe", measure, b) != first
    assert len(calls) == 2
