"""The compiled ensemble (uavform.sim.compiled, the optional ``compiled`` extra: numba).

- Every run it flies equals the same run in the numpy ensemble (and so the run flown alone)
  to 1e-6 m over the paper's 100 s (velocities to 1e-6 m/s, the other logged quantities to
  1e-6 of their size), the discrete ones (the detection mask, the saturation flags, the
  status, the collisions) exactly: on 200 runs of
  paper_a's Monte Carlo per level here, 1,000 in the slow suite.
- A run that ends early (ground contact, a collision) ends where and as it ends in the numpy
  ensemble; a run whose law's output is not finite is flown alone, as there.
- What it cannot fly it says in one line and leaves to the numpy ensemble, which flies it.
- A batch records which path flew each run, and its table is the numpy ensemble's.

Skipped where numba is not installed (the default test install): the numpy ensemble flies
every run there, and tests/test_ensemble.py tests it.
"""

from __future__ import annotations

import copy
import csv
import json

import numpy as np
import pytest

pytest.importorskip("numba")

from conftest import PAPER_FILES, paper_dict, run_departure, write_yaml  # noqa: E402
from uavform.config.scenario import scenario_from_dict  # noqa: E402
from uavform.config.study import load_study  # noqa: E402
from uavform.laws.wang_xin_2013 import WangXin2013  # noqa: E402
from uavform.setup import resolve  # noqa: E402
from uavform.sim import compiled  # noqa: E402
from uavform.sim.ensemble import EnsembleSimulation, simulate_ensemble  # noqa: E402
from uavform.sim.loop import Simulation  # noqa: E402

MC_A = PAPER_FILES["paper_a"].parent / "studies" / "dispersion_mc_a.yaml"


@pytest.fixture(autouse=True)
def _compiled_on(monkeypatch):
    monkeypatch.setenv(compiled.ENV, "1")


def _mc_setups(tmp_path, level: str, samples: int):
    """2 x ``samples`` runs of paper_a's Monte Carlo (its dispersion, two gust seeds, 100 s)."""
    data = {"name": "mc", "base": str(PAPER_FILES["paper_a"]), "levels": [level], "seeds": {"count": 2, "start": 1},
            "samples": {"count": samples, "seed": 2013, "position_sigma_m": 20.0, "speed_sigma_mps": 2.0}}
    runs = load_study(write_yaml(tmp_path / "mc.yaml", data)).runs
    return [resolve(scenario_from_dict(r.scenario, r.source), level, r.seed) for r in runs]


def _departure(a, b) -> str | None:
    """Where run ``a``'s result departs from ``b``'s (None: the same to 1e-6, the discrete
    quantities exactly)."""
    return run_departure(a, b, 1e-6, end_time_tol=1e-9)


@pytest.mark.parametrize("level", ["point-mass", "double-integrator"])
def test_the_compiled_runs_equal_the_numpy_ensembles_and_the_runs_flown_alone(level, tmp_path):
    setups = _mc_setups(tmp_path, level, 100)
    assert len(setups) == 200 and compiled.unsupported(setups[0]) is None
    flown = []
    fast = compiled.simulate_chunk(setups, on_result=lambda i, result, how: flown.append(how) or result)
    assert flown == [compiled.FLOWN] * 200
    numpy_runs = EnsembleSimulation(setups).run()
    departures = [(s.seed, why) for s, a, b in zip(setups, fast, numpy_runs) if (why := _departure(a, b))]
    assert departures == []
    largest = max(np.abs(a.history["p"] - b.history["p"]).max() for a, b in zip(fast, numpy_runs))
    assert largest <= 1e-6
    for setup, a in list(zip(setups, fast))[:3]:  # the numpy ensemble's own reference: the run alone
        assert _departure(a, Simulation(setup, compiled=False).run()) is None


@pytest.mark.slow
@pytest.mark.parametrize("level", ["point-mass", "double-integrator"])
def test_a_thousand_compiled_runs_equal_the_numpy_ensembles(level, tmp_path):
    """1,000 runs of paper_a's Monte Carlo (500 samples x 2 gust seeds, 100 s), through
    simulate_ensemble's chunks: each within 1e-6 of the numpy ensemble's; a run beyond is
    listed with where it departs."""
    setups = _mc_setups(tmp_path, level, 500)
    flown = {}
    fast = simulate_ensemble(setups, on_result=lambda i, result, how: flown.setdefault(how, []).append(i) or result)
    assert set(flown) == {compiled.FLOWN}
    numpy_runs = EnsembleSimulation(setups).run()
    departures = [(s.seed, s.scenario.uavs[0].position_m, why)
                  for s, a, b in zip(setups, fast, numpy_runs) if (why := _departure(a, b))]
    assert departures == []


@pytest.mark.parametrize("level", ["point-mass", "double-integrator"])
def test_still_air_and_an_obstacle_on_the_path_fly_as_in_the_numpy_ensemble(level):
    """The gust off, a second obstacle ahead of the formation (its avoidance acting), and
    guidance at 10 Hz with two RK4 steps per tick at the point mass."""
    data = paper_dict("paper_a")
    data["timing"].update(duration_s=30.0, guidance_rate_hz=10.0)
    data["gust"]["enabled"] = False
    data["obstacles"].append({"center_m": [900.0, -20.0, 80.0], "radius_m": 20.0})
    setups = [_setup(data, level, seed=s) for s in (1, 2, 3)]
    fast = compiled.simulate_chunk(setups)
    numpy_runs = EnsembleSimulation(setups).run()
    assert np.abs(fast[0].history["accel_avoid"]).max() > 0.1  # the avoidance acted
    assert [_departure(a, b) for a, b in zip(fast, numpy_runs)] == [None] * 3


def _setup(data, level="point-mass", seed=None):
    return resolve(scenario_from_dict(data, "test"), level, seed)


@pytest.mark.parametrize("level", ["point-mass", "double-integrator"])
def test_a_run_that_reaches_the_ground_ends_as_in_the_numpy_ensemble(level):
    base = paper_dict("paper_a")
    base["timing"]["duration_s"] = 20.0
    dive = copy.deepcopy(base)  # UAV 1 starts low and diving: ground contact within seconds
    dive["uavs"][0].update(position_m=[0.0, -200.0, 8.0], gamma_deg=-20.0)
    if level == "double-integrator":  # no gravity: it has to start with a sink rate
        dive["uavs"][0].update(position_m=[0.0, -200.0, 3.0], gamma_deg=-30.0)
    setups = [_setup(base, level), _setup(dive, level), _setup(base, level, seed=5)]
    fast = compiled.simulate_chunk(setups)
    numpy_runs = EnsembleSimulation(setups).run()
    assert [r.status for r in fast] == ["ok", "ground_contact", "ok"]
    assert fast[1].end_time_s < 20.0
    assert [_departure(a, b) for a, b in zip(fast, numpy_runs)] == [None] * 3


def test_a_run_whose_speed_collapses_ends_as_in_the_numpy_ensemble():
    """The point mass's envelope left within the first tick (UAV 1 at 5 m/s: the drag of the
    commanded load stops it), its fault named from the state where the plant stopped (the
    kernel's copy of it), and the chunk's next run flown from its own start."""
    base = paper_dict("paper_a")
    base["timing"]["duration_s"] = 10.0
    slow = copy.deepcopy(base)
    slow["uavs"][0].update(speed_mps=5.0)
    setups = [_setup(base), _setup(slow), _setup(base, seed=5)]
    fast = compiled.simulate_chunk(setups)
    numpy_runs = EnsembleSimulation(setups).run()
    assert [r.status for r in fast] == ["ok", "speed_collapse", "ok"]
    assert fast[1].status_reason == numpy_runs[1].status_reason
    assert fast[1].status_reason.startswith("UAV 1 at V = ")
    assert [_departure(a, b) for a, b in zip(fast, numpy_runs)] == [None] * 3


def test_a_kernel_call_writes_over_the_last_ones_histories_only_when_no_run_holds_them(tmp_path):
    """Chunk.fly's ``spares``: one reused once no run's history refers to it, and a run's history
    kept alive is never written over; a chunk of two kernel calls whose results are dropped
    as they come (reusing) flies the runs as one that keeps them (not reusing)."""
    from uavform.sim import compiled_kernels
    from uavform.sim.compiled_core import KERNEL_RUNS, Chunk
    from uavform.sim.loop import _allocate, object_labels

    setups = _mc_setups(tmp_path, "point-mass", KERNEL_RUNS // 2 + 2)
    first = setups[0]
    chunk = Chunk(setups[:KERNEL_RUNS], first.law.build(first.law_context), object_labels(first.scenario), _allocate)
    out = chunk.fly(compiled_kernels)
    hist = out["hist"]
    held, _ = chunk.result(0, out, compiled_kernels)
    del out
    kept = held.history["p"].copy()
    assert chunk.fly(compiled_kernels, [hist])["hist"] is not hist  # run 0's history still a view of it
    assert np.array_equal(held.history["p"], kept)
    del held
    again = chunk.fly(compiled_kernels, [hist])
    assert again["hist"] is hist
    assert np.array_equal(again["hist"]["p"][0, :len(kept)], kept)

    last = {}
    dropped = compiled.simulate_chunk(setups, on_result=lambda i, result, how: last.setdefault(
        i, (result.status, result.history["p"][-1].copy(), result.history["distance"].min())) and None)
    assert dropped == [None] * len(setups) and len(setups) > KERNEL_RUNS
    kept_runs = compiled.simulate_chunk(setups)
    for i, result in enumerate(kept_runs):
        status, end, closest = last[i]
        assert (status, closest) == (result.status, result.history["distance"].min())
        assert np.array_equal(end, result.history["p"][-1])


def test_a_collision_ends_the_run_as_in_the_numpy_ensemble():
    base = paper_dict("paper_a")
    base["timing"]["duration_s"] = 10.0
    close = copy.deepcopy(base)  # UAV 3 overtakes UAV 2 from 8 m behind at its side: they collide
    close["uavs"][2].update(position_m=[-8.0, -60.0, 80.0], speed_mps=70.0)
    setups = [_setup(base), _setup(close)]
    fast = compiled.simulate_chunk(setups)
    numpy_runs = EnsembleSimulation(setups).run()
    assert [r.status for r in fast] == ["ok", "collision"]
    assert len(fast[1].collisions) == 1 and fast[1].end_time_s < 10.0
    assert len(fast[1].history["t"]) < len(fast[0].history["t"])
    assert [_departure(a, b) for a, b in zip(fast, numpy_runs)] == [None, None]


def test_the_chunks_clear_runs_are_those_no_tick_of_which_passes_the_prefilter():
    """Chunk._clear, which skips the collision prefilter of a run: True only where no tick
    passes it (the numpy ensemble's test, formed here as there), on runs with a collision, a
    pair a little outside its reach and far apart; one pair exactly at its reach, a NaN speed
    and the diagonal's zeros are not clear, clear and ignored."""
    from uavform.sim import compiled_kernels
    from uavform.sim.compiled_core import Chunk
    from uavform.sim.loop import _allocate, object_labels

    base = paper_dict("paper_a")
    base["timing"]["duration_s"] = 10.0
    close = copy.deepcopy(base)  # a collision (above)
    close["uavs"][2].update(position_m=[-8.0, -60.0, 80.0], speed_mps=70.0)
    setups = [_setup(base), _setup(close)]
    chunk = Chunk(setups, setups[0].law.build(setups[0].law_context), object_labels(setups[0].scenario), _allocate)
    out = chunk.fly(compiled_kernels)
    hist, objects, dt = out["hist"], chunk.objects, chunk.dt

    def passes(distance, speed):  # Chunk.result's prefilter: the ticks it tracks
        top = speed.max(axis=1)
        near = (distance <= objects.collision_radius + ((top[:-1] + top[1:]) * dt)[:, None, None]) & objects.not_self
        return near.reshape(len(distance), -1).any(axis=1).any()

    cases = []
    for r in range(2):
        ticks = int(out["logged"][r])
        cases.append((hist["distance"][r, :ticks - 1].copy(), hist["V"][r, :ticks].copy()))
    distance, speed = cases[0]
    n = speed.shape[1]
    reach = chunk._radius_max + (speed.max() + speed.max()) * dt
    j = int(np.argmax(objects.collision_radius))  # the largest radius: reach is its bound
    i = (j + 1) % n
    at_top = speed.copy()
    at_top[7:9, 0] = speed.max()  # the ticks 7 and 8 at the run's top speed: tick 7's reach is the bound
    for gap in (0.0, 1e-9, 0.5):
        near = distance.copy()
        near[7, i, j] = reach + gap
        cases.append((near, at_top))
    blurred = speed.copy()
    blurred[3, 1] = np.nan
    cases.append((distance, blurred))
    clear = [chunk._clear(d, v) for d, v in cases]
    assert clear == [True, False, False, True, True, False]
    assert all(not passes(d, v) for (d, v), c in zip(cases, clear) if c)
    assert passes(*cases[1]) and passes(*cases[2])  # the collision; the pair exactly at its reach


def test_the_kernel_writes_its_histories_in_place_and_refuses_one_it_could_not():
    """The kernel writes each history through an (R, T x width) view of it: a view of the same
    memory, an empty one a (R, 0) stand-in; a non-contiguous history (a reshape would copy it,
    and the writes would be lost) is refused in one line."""
    from uavform.sim import compiled_kernels

    history = np.zeros((3, 5, 4, 2))
    flat = compiled_kernels._flat(history, 3)
    flat[1, 4 * 2 + 3] = 1.0  # tick 1, UAV 1, column 1
    assert flat.shape == (3, 40) and history[1, 1, 1, 1] == 1.0 and history.sum() == 1.0
    assert compiled_kernels._flat(np.empty((0, 0, 0)), 3).shape == (3, 0)
    with pytest.raises(ValueError, match="not C-contiguous"):
        compiled_kernels._flat(np.zeros((3, 5, 4, 4))[..., ::2], 3)


def test_the_sight_puts_a_uav_at_zero_from_itself_only_where_its_position_is_finite():
    """The kernel's sight (its guidance tick) at paper_a's four UAVs and obstacle: a UAV's
    horizontal and 3-D distances to itself are +0 where its position is finite and NaN where a
    coordinate is not (x - x); every other pair's are sqrt(dx^2 + dy^2) and sqrt(dxy^2 + dz^2)
    of its offsets, as numpy forms them (inf across an infinite coordinate)."""
    from uavform.guidance.wind import GustField
    from uavform.sim import compiled_kernels
    from uavform.sim.compiled_core import gust_constants, law_constants, plant_constants, turbulence

    setup = _setup(paper_dict("paper_a"))
    sc, objects = setup.scenario, setup.geometry
    law, plant = law_constants(setup.law.build(setup.law_context)), plant_constants(setup)
    wind = GustField(sc.gust, sc.n_uav, setup.seed)
    gust = gust_constants(wind)
    obstacles = objects.obstacle_centers.reshape(-1, 3)
    n, m = sc.n_uav, len(objects.radius)
    for bad in (None, (1, 0, np.inf), (2, 2, np.nan), (3, 1, -np.inf)):
        p, v = sc.initial_positions().astype(float), sc.initial_velocities().astype(float)
        if bad is not None:
            p[bad[0], bad[1]] = bad[2]
        d_xy, d3, visible = np.full((n, m), 7.0), np.full((n, m), 7.0), np.zeros((n, m), dtype=bool)
        work = (np.empty((n, 3)), np.empty(n), np.empty((n, 3)), np.empty((n, 3)), np.empty((3, n)), np.empty((3, n)))
        compiled_kernels.guidance(
            0.0, p, v, np.sqrt((v * v).sum(axis=1)), np.zeros(n), law["offsets"], law["laplacian"], law["access"],
            law["ref_start"], law["ref_velocity"], obstacles, law["k_p"], law["k_v"], law["k_g"],
            law["position_gain"], law["velocity_gain"], law["acts"], law["detection"], law["collision"],
            law["safe"], objects.sensor_radius, objects.not_self, plant["g"], plant["mass"], plant["c0"],
            plant["c1"], plant["limits"], gust["gust_on"], gust["hold"], gust["direction"],
            turbulence(wind, sc.timing.duration_s, setup.dt), d_xy, d3, visible, *work)
        with np.errstate(invalid="ignore"):
            offset = np.concatenate([p, obstacles])[None, :, :] - p[:, None, :]  # (n, m, 3): object less UAV
            flat = np.sqrt(offset[..., 0] ** 2 + offset[..., 1] ** 2)
            expect = np.sqrt(flat ** 2 + offset[..., 2] ** 2)
        finite = np.isfinite(p).all(axis=1)
        self_xy, self_3d = np.diagonal(d_xy), np.diagonal(d3)
        assert np.all(self_3d[finite] == 0.0) and not np.signbit(self_3d[finite]).any()
        assert np.isnan(self_3d[~finite]).all()
        assert np.array_equal(d_xy, flat, equal_nan=True) and np.array_equal(d3, expect, equal_nan=True)
        assert np.array_equal(self_xy, np.diagonal(flat), equal_nan=True)


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")  # the run flown alone: the law's own
def test_a_run_whose_law_output_is_not_finite_is_flown_alone_as_in_the_numpy_ensemble():
    base = paper_dict("paper_a")
    base["timing"]["duration_s"] = 2.0
    wild = copy.deepcopy(base)  # 1 / (2 w_c^2) = 5e307: the tracking term overflows to infinity
    wild["weights"].update(w_c=1e-154)
    setups = [_setup(wild), _setup(wild, seed=4)]
    flown = []
    fast = compiled.simulate_chunk(setups, on_result=lambda i, result, how: flown.append(how) or result)
    assert flown == ["run by run: its law's output was not finite"] * 2
    assert [r.status for r in fast] == ["law_error"] * 2
    assert [_departure(a, b) for a, b in zip(fast, EnsembleSimulation(setups).run())] == [None, None]


@pytest.mark.parametrize("change, why", [
    (lambda d: d.update(readings={**d["readings"], "tangent_side": "mirrored"}), "readings.tangent_side mirrored"),
    (lambda d: d.update(readings={**d["readings"], "saturation": "lift_first"}), "readings.saturation lift_first"),
    (lambda d: d.update(faults={"on_collision": "continue"}), "faults.on_collision continue"),
    (lambda d: d.update(law={"name": "consensus_apf"}), "law consensus_apf"),
    (lambda d: d.update(law={"name": "test_compiled:Subclass"}), "law test_compiled:Subclass"),
    (lambda d: d.update(communication={"enabled": True, "update_rate_hz": 10.0}), "modelled communication"),
])
def test_what_the_kernel_cannot_fly_it_names_and_the_numpy_ensemble_flies(change, why):
    data = paper_dict("paper_a")
    data["timing"]["duration_s"] = 1.0
    change(data)
    setup = _setup(data)
    assert compiled.unsupported(setup).startswith(why)
    assert compiled.simulate_chunk([setup, setup]) is None
    if why != "modelled communication":  # (that one the numpy ensemble does not fly either)
        flown = []
        simulate_ensemble([setup, setup], on_result=lambda i, result, how: flown.append(how) or result)
        assert flown == ["ensemble", "ensemble"]


class Subclass(WangXin2013):
    """A user's law built on the paper's: any term may differ, so the kernel leaves it."""


def test_the_jsbsim_level_and_a_switched_off_kernel_are_named(monkeypatch):
    data = paper_dict("paper_a")
    assert compiled.unsupported(_setup(data, "jsbsim")).startswith("level jsbsim")
    monkeypatch.setenv(compiled.ENV, "0")
    assert compiled.unsupported(_setup(data)) == f"${compiled.ENV} is 0"
    assert compiled.simulate_chunk([_setup(data)]) is None


def test_a_batch_records_the_compiled_path_and_writes_the_numpy_ensembles_table(tmp_path, monkeypatch):
    from uavform.sim.batch import run_batch

    study = load_study(write_yaml(tmp_path / "mc.yaml", {
        "name": "mc", "base": str(PAPER_FILES["paper_a"]), "levels": ["double-integrator", "point-mass"],
        "seeds": {"count": 2, "start": 1}, "overrides": {"timing": {"duration_s": 8.0}},
        "samples": {"count": 9, "seed": 3, "position_sigma_m": 20.0, "speed_sigma_mps": 2.0}}))
    fast = run_batch(study, tmp_path / "fast", workers=1)
    monkeypatch.setenv(compiled.ENV, "0")
    slow = run_batch(study, tmp_path / "numpy", workers=1)
    assert fast["ensemble"] == {"in_ensembles": 36, "run_by_run": {}, "compiled": 36}
    assert slow["ensemble"] == {"in_ensembles": 36, "run_by_run": {}}
    records = [json.loads(p.read_text()) for p in (tmp_path / "fast" / "runs").glob("*.json")]
    assert {r["flown"] for r in records} == {compiled.FLOWN}
    rows = [list(csv.DictReader((tmp_path / name / "results.csv").open())) for name in ("fast", "numpy")]
    assert len(rows[0]) == len(rows[1]) == 36
    for a, b in zip(*rows):
        assert a.keys() == b.keys()
        for key in a:
            try:
                x, y = float(a[key]), float(b[key])
            except ValueError:
                assert a[key] == b[key], key
                continue
            assert x == pytest.approx(y, rel=1e-9, abs=1e-6, nan_ok=True), key
    from uavform.reporting.study import write_report
    text = write_report(tmp_path / "fast", plots=False).read_text()
    assert "36 of them by the compiled kernel (`uavform.sim.compiled`)." in text


def test_a_compiled_chunk_readies_the_heap_before_its_first_kernel_call(tmp_path, monkeypatch):
    """simulate_chunk readies the heap (uavform.sim.heap) once a call, before its runs' records."""
    calls = []
    monkeypatch.setattr(compiled, "heap_for_temporaries", lambda: calls.append(len(calls)))
    results = compiled.simulate_chunk(_mc_setups(tmp_path, "point-mass", 1))
    assert calls == [0] and [r.flown for r in results] == [compiled.FLOWN] * 2
