"""Ensembles (uavform.sim.ensemble): many runs of one scenario shape stepped as one array.

- Every ensemble run's history equals the same run flown alone (1e-6 m over the paper's
  100 s; on a 1,000-run Monte Carlo of paper_a in the slow suite, a few runs per level here).
- The laws' ensemble forms equal their single-run forms to 1e-9 at states with objects in
  range, under every reading.
- A run that ends early (ground contact, collision) leaves the ensemble; the others fly on.
- Runs the ensemble cannot fly (a law without an ensemble form, modelled links) are flown
  alone and the notes say why; a batch's table is the one run-by-run flying writes.
"""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from conftest import PAPER_FILES, paper_dict, write_yaml
from uavform.config.scenario import scenario_from_dict
from uavform.config.study import load_study
from uavform.guidance.pipeline import perfect_information
from uavform.laws.wang_xin_2013 import WangXin2013
from uavform.setup import load_scenario, resolve
from uavform.sim.ensemble import EnsembleSimulation, compare_alone, shape_key, simulate_ensemble
from uavform.sim.loop import simulate

MC_A = PAPER_FILES["paper_a"].parent / "studies" / "dispersion_mc_a.yaml"


class PlainLaw(WangXin2013):
    """The paper's law without an ensemble form: a user's law, flown run by run."""

    ensemble = None


def _setups(study_path, level: str, count: int):
    runs = [r for r in load_study(study_path).runs if r.level == level][:count]
    return [resolve(scenario_from_dict(r.scenario, r.source), level, r.seed) for r in runs]


def _dispersed(data: dict, count: int, spacing_m: float, speed_step_mps: float = 0.0) -> list[dict]:
    """``count`` copies of the scenario dict ``data``, run r with seed 1 + r, each UAV i moved
    by spacing_m * r * (i + 1 - 2 k) along axis k and sped up by speed_step_mps * r."""
    runs = []
    for r in range(count):
        run = copy.deepcopy(data)
        run["seed"] = 1 + r
        for i, u in enumerate(run["uavs"]):
            u["position_m"] = [x + spacing_m * r * (i + 1 - 2 * k) for k, x in enumerate(u["position_m"])]
            if speed_step_mps:
                u["speed_mps"] = u["speed_mps"] + speed_step_mps * r
        runs.append(run)
    return runs


def _assert_same_run(ens, alone, tol=1e-6):
    assert (ens.status, ens.status_reason, ens.end_time_s, ens.fault_uav) == (
        alone.status, alone.status_reason, alone.end_time_s, alone.fault_uav)
    assert set(ens.history) == set(alone.history)
    for key, a in alone.history.items():
        b = ens.history[key]
        assert a.shape == b.shape, key
        if a.dtype == bool:
            assert (a == b).all(), key
        else:
            assert (np.isnan(a) == np.isnan(b)).all(), key
            assert np.nanmax(np.abs(a - b), initial=0.0) <= tol, key
    assert [c.as_dict([1] * 99, ["x"] * 99) for c in ens.collisions] == [
        c.as_dict([1] * 99, ["x"] * 99) for c in alone.collisions]


@pytest.mark.parametrize("level", ["point-mass", "double-integrator"])
def test_ensemble_runs_equal_the_runs_flown_alone(level):
    setups = _setups(MC_A, level, 6)
    results = EnsembleSimulation(setups).run()
    assert [r.seed for r in results] == [s.seed for s in setups]
    for setup, ens in zip(setups, results):
        alone = simulate(setup.scenario, level, setup.seed, setup=setup)
        assert ens.end_time_s == 100.0
        _assert_same_run(ens, alone)
        _assert_same_bits(ens, alone)


def _assert_same_bits(ens, alone):
    """Every history array equal to the bit: the ensemble performs the single-run path's
    floating-point operations, in its order, with a leading run axis."""
    for key, a in alone.history.items():
        assert np.array_equal(ens.history[key], a, equal_nan=a.dtype.kind == "f"), key


@pytest.mark.parametrize("paper", ["paper_a", "paper_b"])
@pytest.mark.parametrize("steps, gust", [(1, False), (4, True)])
def test_several_rk4_steps_per_tick_and_still_air_keep_each_run_as_flown_alone(paper, steps, gust):
    """The point mass's stages, the trigonometry, shear and wind it carries from one step to
    the next, with one RK4 step per tick or four, in the gust or in still air: each run's
    history equal to the bit to the run flown alone (paper_b: obstacles in the way, so the
    avoidance acts)."""
    data = paper_dict(paper)
    data["timing"] = {**data["timing"], "duration_s": 15.0,
                      "integration_step_s": 1.0 / data["timing"]["guidance_rate_hz"] / steps}
    data["gust"] = {**data.get("gust", {}), "enabled": gust}
    setups = [resolve(scenario_from_dict(run, paper), "point-mass", run["seed"])
              for run in _dispersed(data, 3, 3.0, speed_step_mps=0.5)]
    for setup, ens in zip(setups, EnsembleSimulation(setups).run()):
        alone = simulate(setup.scenario, "point-mass", setup.seed, setup=setup)
        _assert_same_run(ens, alone)
        _assert_same_bits(ens, alone)


@pytest.mark.slow
@pytest.mark.parametrize("level", ["point-mass", "double-integrator"])
def test_a_thousand_run_monte_carlo_agrees_with_its_runs_flown_alone(level, tmp_path):
    """1,000 runs of paper_a's Monte Carlo (500 samples x 2 gust seeds, 100 s): every run's
    positions within 1e-6 m of the run flown alone; a run beyond is listed with its
    departure and the decision that flipped."""
    data = {"name": "mc1000", "base": str(PAPER_FILES["paper_a"]), "levels": [level],
            "seeds": {"count": 2, "start": 1},
            "samples": {"count": 500, "seed": 2013, "position_sigma_m": 20.0, "speed_sigma_mps": 2.0}}
    setups = _setups(write_yaml(tmp_path / "mc.yaml", data), level, 1000)
    assert len(setups) == 1000
    departures = []
    for setup, ens in zip(setups, simulate_ensemble(setups)):
        c = compare_alone(ens)
        if c["departure_m"] > 1e-6 or not (c["same_status"] and c["same_length"]):
            departures.append((setup.seed, setup.scenario.uavs[0].position_m, c))
    assert departures == []


def _random_states(sc, rng, count):
    """States of paper_b's formation scattered around its obstacles (objects in range)."""
    centers = sc.obstacle_centers()
    p = centers[rng.integers(0, len(centers), (count, sc.n_uav))] + rng.normal(0.0, 60.0, (count, sc.n_uav, 3))
    p[..., 2] = np.abs(p[..., 2]) + 20.0
    v = rng.normal(0.0, 1.0, (count, sc.n_uav, 3)) * [8.0, 8.0, 2.0] + [55.0, 0.0, 0.0]
    return p, v


def _ensemble_input(sc, p, v, t):
    """The EnsembleLawInput of states (R,n,3), built as the ensemble builds it."""
    sim = EnsembleSimulation([resolve(sc, "point-mass")])
    sim.reset()
    speed = np.linalg.norm(v, axis=-1)
    _, d_xy, d3, visible, centers = sim._sight(p)
    return sim._law_input(np.full(len(p), t), p, v, speed, visible, d_xy, d3, centers)


READINGS = [{}, {"tangent_side": "mirrored"}, {"tangent_side": "mirrored", "tangent_reference": "heading"},
            {"avoidance_distance": "horizontal"}, {"objects_behind": "ignore"}, {"avoid_uavs": "neighbours"}]


@pytest.mark.parametrize("law", ["wang_xin_2013", "consensus_apf"])
@pytest.mark.parametrize("readings", READINGS + ["continue"])
def test_a_laws_ensemble_form_equals_its_single_run_form(law, readings):
    data = paper_dict("paper_b")
    data["law"] = {"name": law}
    if readings == "continue":
        data.setdefault("faults", {})["on_collision"] = "continue"
    else:
        data["readings"] = {**data.get("readings", {}), **readings}
    sc = scenario_from_dict(data, "paper_b")
    setup = resolve(sc, "point-mass")
    instance = setup.law.build(setup.law_context)
    p, v = _random_states(sc, np.random.default_rng(7), 40)
    out = instance.ensemble(_ensemble_input(sc, p, v, 12.5))
    acting = 0
    for r in range(len(p)):
        single = setup.law.build(setup.law_context)(perfect_information(sc, p[r], v[r], 12.5))
        assert np.abs(out.accel[r] - single.accel).max() <= 1e-9 * max(1.0, np.abs(single.accel).max())
        assert np.abs(out.avoidance_accel[r] - single.avoidance_accel).max() <= 1e-9 * max(
            1.0, np.abs(single.avoidance_accel).max())
        if single.active is not None:
            assert (out.active[r] == single.active).all()
        acting += bool(np.abs(single.avoidance_accel).max() > 0)
    assert acting >= 10  # the states exercise the avoidance, not only the consensus


def _scenario(data):
    return resolve(scenario_from_dict(data, "test"), "point-mass")


def test_a_run_that_ends_early_leaves_the_ensemble_and_the_others_fly_on():
    base = paper_dict("paper_a")
    base["timing"]["duration_s"] = 20.0
    dive = copy.deepcopy(base)  # UAV 1 starts low and diving: ground contact within seconds
    dive["uavs"][0].update(position_m=[0.0, -200.0, 8.0], gamma_deg=-20.0)
    setups = [_scenario(d) for d in (base, dive, base)]
    setups[2] = resolve(setups[2].scenario, "point-mass", seed=5)
    # the dive shares the shape of the others (only initial states differ)
    assert len({shape_key(s.scenario.to_dict(), s.level) for s in setups}) == 1
    results = EnsembleSimulation(setups).run()
    statuses = [r.status for r in results]
    assert statuses[0] == statuses[2] == "ok" and statuses[1] == "ground_contact"
    assert results[1].end_time_s < 20.0 and results[0].end_time_s == results[2].end_time_s == 20.0
    for setup, ens in zip(setups, results):
        _assert_same_run(ens, simulate(setup.scenario, "point-mass", setup.seed, setup=setup))


def test_a_collision_ends_one_run_of_the_ensemble_as_it_ends_the_run_alone():
    base = paper_dict("paper_a")
    base["timing"]["duration_s"] = 10.0
    close = copy.deepcopy(base)  # UAV 3 overtakes UAV 2 from 5 m behind at its side: they collide
    close["uavs"][2].update(position_m=[-8.0, -60.0, 80.0], speed_mps=70.0)
    setups = [_scenario(base), _scenario(close)]
    results = EnsembleSimulation(setups).run()
    alone = [simulate(s.scenario, "point-mass", s.seed, setup=s) for s in setups]
    assert alone[1].status == "collision" and alone[0].status == "ok"
    for ens, one in zip(results, alone):
        _assert_same_run(ens, one)


def test_runs_the_ensemble_cannot_fly_are_flown_alone_and_the_notes_say_why():
    plain = paper_dict("paper_a")
    plain["timing"]["duration_s"] = 5.0
    plain["law"] = {"name": "test_ensemble:PlainLaw"}
    linked = paper_dict("paper_a")
    linked["timing"]["duration_s"] = 5.0
    linked["communication"] = {"enabled": True, "update_rate_hz": 10.0}
    nominal = paper_dict("paper_a")
    nominal["timing"]["duration_s"] = 5.0
    setups = [_scenario(plain), _scenario(linked), _scenario(nominal), _scenario(nominal)]
    notes, flown = [], []
    results = simulate_ensemble(setups, notes=notes,
                                on_result=lambda i, result, how: flown.append((i, how)) or result)
    assert sorted(notes) == ["1 run flown run by run: law test_ensemble:PlainLaw has no ensemble form",
                             "1 run flown run by run: modelled communication"]
    assert dict(flown)[2] == dict(flown)[3] == "ensemble"
    assert dict(flown)[0].startswith("run by run: law")
    for setup, ens in zip(setups, results):
        _assert_same_run(ens, simulate(setup.scenario, "point-mass", setup.seed, setup=setup), tol=0.0)


def test_the_stepper_mirrors_the_single_run_simulation():
    setups = _setups(MC_A, "point-mass", 3)
    sim = EnsembleSimulation(setups).reset()
    assert np.isnan(sim.t) and list(sim.live) == [0, 1, 2]
    for _ in range(10):
        sim.step()
    assert sim.k == 9 and sim.t == pytest.approx(0.45) and not sim.done
    while not sim.step():
        pass
    assert sim.done and len(sim.live) == 0 and all(r.status == "ok" for r in sim.results)


def test_a_batch_of_ensembles_writes_the_table_of_runs_flown_one_by_one(tmp_path):
    from uavform.sim.batch import chunk_record, ensemble_chunks, run_batch
    from uavform.sim.record import Run

    study_file = write_yaml(tmp_path / "mc.yaml", {
        "name": "mc", "base": str(PAPER_FILES["paper_a"]), "levels": ["double-integrator", "point-mass"],
        "seeds": {"count": 2, "start": 1}, "overrides": {"timing": {"duration_s": 8.0}},
        "samples": {"count": 9, "seed": 3, "position_sigma_m": 20.0, "speed_sigma_mps": 2.0}})
    study = load_study(study_file)
    tasks = ensemble_chunks(study.runs, workers=1)
    # one shape per level (seeds and samples vary), in two chunks per worker
    assert sorted(len(t) for t in tasks) == [9, 9, 9, 9]
    assert all(len({s.level for s in t}) == 1 for t in tasks)
    ens = run_batch(study, tmp_path / "ens", workers=1)
    alone = run_batch(study, tmp_path / "alone", workers=1, ensemble=False)
    assert ens["ensemble"] == {"in_ensembles": 36, "run_by_run": {}} and "ensemble" not in alone
    assert (tmp_path / "ens" / "results.csv").read_text() == (tmp_path / "alone" / "results.csv").read_text()
    record = json.loads(next((tmp_path / "ens" / "runs").glob("*.json")).read_text())
    assert record["flown"] == "ensemble"
    # the chunk's record of a run is Run.from_result's
    setup = _setups(study_file, "point-mass", 1)[0]
    result = simulate(setup.scenario, "point-mass", setup.seed, setup=setup)
    a, b = Run.from_result(result).metrics, chunk_record(result, {}).metrics
    assert json.dumps(a, sort_keys=True, default=str) == json.dumps(b, sort_keys=True, default=str)


def test_a_small_study_flies_run_by_run_as_before(tmp_path):
    from uavform.sim.batch import ensemble_chunks
    study = load_study(write_yaml(tmp_path / "s.yaml", {
        "name": "s", "base": str(PAPER_FILES["paper_a"]), "levels": ["point-mass", "jsbsim"],
        "seeds": [1, 2, 3, 4]}))
    assert all(len(t) == 1 for t in ensemble_chunks(study.runs, workers=2))


def test_a_study_of_a_law_without_an_ensemble_form_flies_run_by_run_and_says_why(tmp_path):
    from uavform.sim.batch import ensemble_chunks, run_batch

    study = load_study(write_yaml(tmp_path / "s.yaml", {
        "name": "s", "base": str(PAPER_FILES["paper_a"]), "levels": ["point-mass"],
        "overrides": {"timing": {"duration_s": 2.0}, "law": {"name": "test_ensemble:PlainLaw"}},
        "seeds": {"count": 16, "start": 1}}))
    why = {}
    assert all(len(t) == 1 for t in ensemble_chunks(study.runs, workers=1, why=why))
    assert set(why.values()) == {"run by run: law test_ensemble:PlainLaw has no ensemble form"}
    summary = run_batch(study, tmp_path / "out", workers=1)
    assert summary["ensemble"] == {"in_ensembles": 0,
                                   "run_by_run": {"run by run: law test_ensemble:PlainLaw has no ensemble form": 16}}
    from uavform.reporting.study import write_report
    text = write_report(tmp_path / "out", plots=False).read_text()
    assert "16 runs flown run by run: law test_ensemble:PlainLaw has no ensemble form." in text


def test_on_dask_each_task_flies_an_ensemble_chunk_and_the_table_is_the_same(tmp_path):
    pytest.importorskip("distributed")
    from uavform.sim.batch import ensemble_chunks, run_batch

    study = load_study(write_yaml(tmp_path / "s.yaml", {
        "name": "s", "base": str(PAPER_FILES["paper_a"]), "levels": ["point-mass"],
        "overrides": {"timing": {"duration_s": 3.0}}, "seeds": {"count": 32, "start": 1}}))
    assert sorted(len(t) for t in ensemble_chunks(study.runs, workers=2)) == [8, 8, 8, 8]
    dask = run_batch(study, tmp_path / "dask", workers=2, executor="dask")
    run_batch(study, tmp_path / "local", workers=1, ensemble=False)
    assert dask["ensemble"]["in_ensembles"] == 32 and dask["done"] == 32
    assert (tmp_path / "dask" / "results.csv").read_text() == (tmp_path / "local" / "results.csv").read_text()


def test_ctrl_c_keeps_the_finished_ensemble_chunks_and_the_same_command_resumes(tmp_path):
    """64 point-mass runs in chunks of 16 (2 workers): Ctrl-C once a chunk is written; the
    finished runs are kept, the same command flies the rest, and the table is the one an
    uninterrupted batch writes."""
    import signal
    import subprocess
    import sys

    from observe import freeze, run_files, signal_frozen, start, wait_until
    from uavform.sim.batch import run_batch

    study_file = write_yaml(tmp_path / "s.yaml", {
        "name": "s", "base": str(PAPER_FILES["paper_a"]), "levels": ["point-mass"],
        "overrides": {"timing": {"duration_s": 20.0}}, "seeds": {"count": 64, "start": 1}})
    run_batch(load_study(study_file), tmp_path / "whole", workers=1, ensemble=False)
    out = tmp_path / "out"
    proc = start(["batch", study_file, "--out", out, "--workers", "2"])
    try:
        wait_until(lambda: len(run_files(out)) >= 16, proc, "a chunk finished")
        freeze(proc)
        kept = set(run_files(out))
        signal_frozen(proc, signal.SIGINT, True)
        _, err = proc.communicate()
    finally:
        proc.kill()
    assert proc.returncode == 130 and "runs finished and kept" in err
    assert kept <= set(run_files(out)) and len(run_files(out)) < 64
    resumed = subprocess.run([sys.executable, "-m", "uavform.cli", "batch", study_file, "--out", out,
                              "--workers", "2"], capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    assert (out / "results.csv").read_text() == (tmp_path / "whole" / "results.csv").read_text()


def _same_arrays(a: dict, b: dict) -> None:
    assert list(a) == list(b)
    for key, x in a.items():
        assert x.dtype == b[key].dtype and x.shape == b[key].shape, key
        assert np.array_equal(x, b[key], equal_nan=x.dtype.kind == "f"), key


@pytest.mark.parametrize("paper,level,duration", [("paper_a", "point-mass", 10.0), ("paper_a", "double-integrator", 10.0),
                                                  ("paper_b", "point-mass", 30.0)])
def test_an_ensemble_logging_only_the_metrics_arrays_gives_each_run_the_metrics_it_gets_alone(paper, level, duration,
                                                                                              tmp_path):
    """A batch's ensembles log at every tick only what the metrics read (history None), or
    the rest every K-th tick (history K): every run's metrics equal, to the bit, those of the
    run flown alone with its whole history (paper_b: an obstacle reached, its escape bound
    from the first sight), and its history every K-th tick is the alone run's."""
    from uavform.sim.batch import chunk_record
    from uavform.sim.ensemble import METRIC_KEYS
    from uavform.sim.record import Run, decimated_history

    study = write_yaml(tmp_path / "mc.yaml", {
        "name": "mc", "base": str(PAPER_FILES[paper]), "levels": [level], "seeds": [1, 2],
        "overrides": {"timing": {"duration_s": duration}},
        "samples": {"count": 2, "seed": 5, "position_sigma_m": 20.0, "speed_sigma_mps": 2.0}})
    setups = _setups(study, level, 4)
    alone = [simulate(s.scenario, level, s.seed, setup=s) for s in setups]
    for result in alone:
        result.wall_time_s = 0.0
    records = [Run.from_result(result) for result in alone]
    if paper == "paper_b":
        assert any(o["escape_bound_clearance_m"] is not None
                   for r in records for o in r.metrics["obstacle_distances_m"])
    for history in (None, 7):
        results = EnsembleSimulation(setups, history=history).run()
        for ens, one, record in zip(results, alone, records):
            assert set(ens.history) == set(METRIC_KEYS) & set(one.history)
            ens.wall_time_s = 0.0
            got = chunk_record(ens, {})
            assert json.dumps(got.metrics, sort_keys=True) == json.dumps(record.metrics, sort_keys=True)
            if history is None:
                assert ens.sparse is None
                continue
            _same_arrays(decimated_history(got.history, 7, ens.sparse), decimated_history(record.history, 7))
            assert len(ens.sparse["n_g"]) == len(one.history["t"][::7])


def test_a_study_keeping_every_tenth_tick_keeps_the_runs_flown_alone_every_tenth_tick(tmp_path):
    """``keep_history: {every: 10}``: each kept history.npz holds the ticks 0, 10, 20, ... of
    the run's whole history (flown in ensembles or alone, the same arrays), its metrics.json
    is the one of every tick, and the table is the one of a batch keeping whole histories."""
    from uavform.sim.batch import run_batch
    from uavform.sim.record import load_run

    base = {"name": "keep", "base": str(PAPER_FILES["paper_a"]), "levels": ["point-mass"],
            "overrides": {"timing": {"duration_s": 4.0}}, "seeds": {"count": 16, "start": 1}}
    whole = load_study(write_yaml(tmp_path / "whole.yaml", {**base, "keep_history": True}))
    tenth = load_study(write_yaml(tmp_path / "tenth.yaml", {**base, "keep_history": {"every": 10}}))
    assert {(r.keep_history, r.history_every) for r in tenth.runs} == {(True, 10)}
    run_batch(whole, tmp_path / "whole", workers=1, ensemble=False)
    ens = run_batch(tenth, tmp_path / "ens", workers=1)
    run_batch(tenth, tmp_path / "alone", workers=1, ensemble=False)
    assert ens["ensemble"]["in_ensembles"] == 16
    for out in ("ens", "alone"):
        assert (tmp_path / out / "results.csv").read_text() == (tmp_path / "whole" / "results.csv").read_text()
    for spec in tenth.runs:
        full = load_run(tmp_path / "whole" / "histories" / spec.run_id)
        for out in ("ens", "alone"):
            kept = load_run(tmp_path / out / "histories" / spec.run_id)
            assert len(kept.history["t"]) == 9 and np.array_equal(kept.history["t"], full.history["t"][::10])
            _same_arrays(kept.history, {k: v[::10] for k, v in full.history.items()})
            assert {**kept.metrics, "wall_time_s": 0} == {**full.metrics, "wall_time_s": 0}


def test_a_keep_history_that_is_neither_a_flag_nor_every_k_ticks_is_one_line_naming_the_field(tmp_path):
    from uavform.errors import InputError
    for value, expected in (({"every": 0}, "greater than or equal to 1"), ("yes", "a valid boolean")):
        path = write_yaml(tmp_path / "bad.yaml", {"name": "bad", "base": str(PAPER_FILES["paper_a"]),
                                                  "levels": ["point-mass"], "keep_history": value})
        with pytest.raises(InputError) as err:
            load_study(path)
        assert "keep_history" in str(err.value) and expected in str(err.value) and str(path) in str(err.value)
        assert "\n" not in str(err.value)


def test_a_mixed_formation_is_flown_run_by_run_with_each_uavs_airframe():
    """The ensemble's inverse map, saturation and plant take one airframe's constants: a mixed
    formation would silently fly every UAV as the first airframe, so it flies alone (and equals
    the run flown alone, its UAVs each with their own constants)."""
    mixed = load_scenario("scenarios/paper_a_mixed.yaml").with_changes(timing={"duration_s": 3.0})
    setups = [resolve(mixed, "point-mass").with_seed(s) for s in (1, 2)]
    notes, flown = [], []
    results = simulate_ensemble(setups, notes=notes, on_result=lambda i, result, how: flown.append(how) or result)
    assert notes == ["2 runs flown run by run: a mixed formation (each UAV its own airframe or limits)"]
    assert all(how.startswith("run by run: a mixed formation") for how in flown)
    for setup, ens in zip(setups, results):
        _assert_same_run(ens, simulate(setup.scenario, "point-mass", setup.seed, setup=setup), tol=0.0)



def test_a_batch_of_paper_b_ensembles_bounds_every_encounter_as_the_runs_flown_one_by_one(tmp_path):
    """A chunk that keeps no histories bounds its runs' obstacle encounters in one batch at its
    end (``sim.batch.run_chunk``): the table, escape bounds included, is the run-by-run one."""
    from uavform.sim.batch import run_batch

    study_file = write_yaml(tmp_path / "mc.yaml", {
        "name": "mcb", "base": str(PAPER_FILES["paper_b"]), "levels": ["point-mass"],
        "seeds": {"count": 2, "start": 1}, "overrides": {"timing": {"duration_s": 35.0}},
        "samples": {"count": 8, "seed": 5, "position_sigma_m": 20.0, "speed_sigma_mps": 2.0}})
    study = load_study(study_file)
    ens = run_batch(study, tmp_path / "ens", workers=1)
    run_batch(study, tmp_path / "alone", workers=1, ensemble=False)
    assert ens["ensemble"]["in_ensembles"] == 16
    table = (tmp_path / "ens" / "results.csv").read_text()
    assert table == (tmp_path / "alone" / "results.csv").read_text()
    header = table.splitlines()[0].split(",")
    bound = [k for k, name in enumerate(header) if name.endswith("escape_bound_clearance_m")]
    assert bound and any(row.split(",")[k] not in ("", "None")
                         for row in table.splitlines()[1:] for k in bound)  # encounters were bounded


@pytest.mark.parametrize("paper", ["paper_a", "paper_b"])
def test_double_integrator_commands_formed_as_runs_end_are_the_runs_alone_to_the_bit(paper):
    """At the double integrator the plant flies the acceleration, and the ensemble forms the
    logged commands (thrust, saturated, n_g_raw, phi_raw, thrust_raw, n_g, phi) over a run's
    ticks as it ends: every key of every run, whole (history 1) or every 3rd tick (history 3),
    equal to the bit to the run flown alone, for runs ending together and one ending early
    (ground contact) at its own tick."""
    base = paper_dict(paper)
    base["timing"]["duration_s"] = 12.0
    runs = _dispersed(base, 3, 4.0)
    dive = copy.deepcopy(base)  # UAV 1 low and diving: ground contact within seconds
    dive["uavs"][0].update(position_m=[0.0, -200.0, 8.0], gamma_deg=-20.0)
    runs.insert(1, dive)
    setups = [resolve(scenario_from_dict(run, paper), "double-integrator", run.get("seed", 0)) for run in runs]
    alone = [simulate(s.scenario, "double-integrator", s.seed, setup=s) for s in setups]
    assert alone[1].status == "ground_contact" and alone[1].end_time_s < 12.0
    assert all(a.status == "ok" for i, a in enumerate(alone) if i != 1)
    assert alone[0].history["saturated"].any()  # the saturation acts: its flags are not all False
    for ens, one in zip(EnsembleSimulation(setups, history=1).run(), alone):
        _assert_same_run(ens, one, tol=0.0)
        _assert_same_bits(ens, one)
    commands = ("thrust", "saturated", "n_g_raw", "phi_raw", "thrust_raw", "n_g", "phi")
    for ens, one in zip(EnsembleSimulation(setups, history=3).run(), alone):
        assert (ens.status, ens.end_time_s) == (one.status, one.end_time_s)
        assert {"thrust", "saturated"} <= set(ens.history) and set(commands[2:]) <= set(ens.sparse)
        for key, value in ens.history.items():  # every tick
            assert np.array_equal(value, one.history[key], equal_nan=value.dtype.kind == "f"), key
        assert set(ens.history) | set(ens.sparse) == set(one.history)
        for key, value in ens.sparse.items():  # the ticks 0, 3, 6, ...
            expected = one.history[key][::3]
            assert value.shape == expected.shape, key
            assert np.array_equal(value, expected, equal_nan=value.dtype.kind == "f"), key


@pytest.mark.parametrize("reading", ["3d", "horizontal"])
def test_double_integrator_distances_spread_from_the_logged_lengths_are_the_runs_alone_to_the_bit(reading):
    """At the double integrator the lines of sight are measured once: their pairs' lengths are
    logged at every tick and spread into the distances and the detection mask as a run ends
    (under the horizontal reading, where the mask reads d_xy, measured again): every run's
    history, early ground contact included, equal to the bit to the run flown alone, with
    obstacles and other UAVs in range (paper_b)."""
    base = paper_dict("paper_b")
    base["timing"]["duration_s"] = 25.0
    base["readings"] = {**base.get("readings", {}), "avoidance_distance": reading}
    runs = _dispersed(base, 3, 5.0)
    runs[1]["uavs"][0].update(position_m=[0.0, -200.0, 8.0], gamma_deg=-20.0)  # ground contact within seconds
    setups = [resolve(scenario_from_dict(run, "paper_b"), "double-integrator", run["seed"]) for run in runs]
    alone = [simulate(s.scenario, "double-integrator", s.seed, setup=s) for s in setups]
    assert alone[1].status == "ground_contact" and alone[0].status == "ok"
    assert any(a.history["in_detection"][:, :, a.history["in_detection"].shape[1]:].any() for a in alone)
    for history in (1, None):
        for ens, one in zip(EnsembleSimulation(setups, history=history).run(), alone):
            assert (ens.status, ens.end_time_s) == (one.status, one.end_time_s)
            assert "_pair_d3" not in ens.history
            for key in ("distance", "in_detection", "p"):
                assert ens.history[key].tobytes() == one.history[key].tobytes(), key


@pytest.mark.parametrize("level", ["double-integrator", "point-mass"])
def test_chunk_size_holds_the_history_an_ensemble_logs(level):
    """``chunk_size`` runs of paper_a's shape log at most CHUNK_BYTES of history (what the
    ensemble allocates: at the double integrator the pairs' lengths, without the commands
    formed as its runs end), and one more run would exceed it."""
    from uavform.sim.ensemble import CHUNK_BYTES, chunk_size

    setup = resolve(scenario_from_dict(paper_dict("paper_a"), "paper_a"), level)
    sc = setup.scenario
    for history in (None, 1, 10):
        size = chunk_size(setup.n_ticks, sc.n_uav, sc.n_uav + len(sc.obstacles), level, history)
        held = []
        for runs in (size, size + 1):
            sim = EnsembleSimulation([setup] * runs, history=history).reset()
            held.append(sum(a.nbytes for a in sim._hist.values())
                        + sum(a.nbytes for a in (sim._sparse or {}).values()))
        assert held[0] <= CHUNK_BYTES < held[1] or size == 256, (history, size, held)
