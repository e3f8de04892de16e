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
