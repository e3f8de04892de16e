"""An ensemble chunk's records formed together (sim.metrics.compute_metrics_many, the swarm
metrics' history_arrays_many and summarize_many, batch.chunk_records): every run's metrics and
swarm arrays equal, to the bit and in the same key order, those of the same run flown alone
and recorded alone (``simulate`` + ``Run.from_result``), for runs that end early (ground
contact, a collision), that fly on through a collision, for paper_b's runs that reach its
obstacles (escape bounds from the first sight; the horizontal reading too), at both idealized
levels and for histories with a NaN or a zero the run-axis reductions leave to the runs alone;
the short-row reductions they use sum in numpy's own order; and a chunk's samples validated
like its first run (``scenario_like``) are the scenarios validated whole.
"""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from conftest import PAPER_FILES, paper_dict, write_yaml
from uavform.errors import InputError
from uavform.config.scenario import scenario_from_dict, scenario_like
from uavform.config.study import load_study
from uavform.setup import resolve
from uavform.sim import swarm_metrics as sm
from uavform.sim.batch import chunk_records
from uavform.sim.ensemble import EnsembleSimulation
from uavform.sim.loop import simulate
from uavform.sim.metrics import apply_escape_bounds, compute_metrics_many
from uavform.sim.record import Run


def _alone_records(setups):
    records = []
    for s in setups:
        result = simulate(s.scenario, s.level, s.seed, setup=s)
        result.wall_time_s = 0.0
        records.append(Run.from_result(result))
    return records


def _assert_records_equal(results, records, defer=False):
    """The chunk's metrics are the alone runs' (json text: every float's bits and the keys'
    order, which is the table's column order), and so are the swarm arrays. ``defer``: the
    escape bounds of all the runs' encounters gathered and bounded in one batch afterwards, as
    a batch's chunk that keeps no histories does."""
    for result in results:
        result.wall_time_s = 0.0
    deferred = [] if defer else None
    many = compute_metrics_many(results, deferred)
    if defer:
        assert deferred, "no encounter was gathered"
        assert all(o["escape_bound_clearance_m"] is None for o, *_ in deferred)  # filled in below
        apply_escape_bounds(deferred)
    for (metrics, arrays), record in zip(many, records):
        alone = dict(record.metrics)
        alone.pop("provenance")
        assert json.dumps(metrics) == json.dumps(alone)
        assert set(arrays) == {k for k in sm.ARRAYS if k in record.history}
        for name, a in arrays.items():
            b = record.history[name]
            assert a.shape == b.shape and np.array_equal(a, b, equal_nan=True), name
            assert np.array_equal(np.signbit(a), np.signbit(b)), name


def _setups_of(datas, level="point-mass", seeds=None):
    return [resolve(scenario_from_dict(d, "test"), level, seed) for d, seed in zip(datas, seeds or [None] * len(datas))]


@pytest.mark.parametrize("history", [None, 1])
def test_runs_that_end_early_get_the_metrics_they_get_alone(history):
    """Ground contact, a collision and full runs in one ensemble (one shape): each ends at its
    own tick, so the runs are reduced in groups of one length, each equal to its run alone."""
    base = paper_dict("paper_a")
    base["timing"]["duration_s"] = 10.0
    dive = copy.deepcopy(base)  # UAV 1 starts low and diving: ground contact within seconds
    dive["uavs"][0].update(position_m=[0.0, -200.0, 8.0], gamma_deg=-20.0)
    close = copy.deepcopy(base)  # UAV 3 overtakes UAV 2 from 8 m behind at its side: they collide
    close["uavs"][2].update(position_m=[-8.0, -60.0, 80.0], speed_mps=70.0)
    setups = _setups_of([base, dive, close, base], seeds=[1, 1, 1, 4])
    records = _alone_records(setups)
    assert [r.status for r in records] == ["ok", "ground_contact", "collision", "ok"]
    assert records[1].metrics["ended_early"] and records[2].metrics["collisions"]
    results = EnsembleSimulation(setups, history=history).run()
    assert len({len(r.history["t"]) for r in results}) == 3  # three lengths: three groups
    _assert_records_equal(results, records)
    # the batch's records of the chunk (provenance formed once) are Run.from_result's
    for run, record, result in zip(chunk_records(results, {}), records, results):
        assert json.dumps(run.metrics, sort_keys=True) == json.dumps(record.metrics, sort_keys=True)
        assert set(run.history) == set(result.history) | {k for k in sm.ARRAYS if k in record.history}


def test_paper_b_runs_with_obstacles_and_escape_bounds_get_the_metrics_they_get_alone(tmp_path):
    """paper_b's Monte Carlo at the point mass, 40 s: its UAVs reach the obstacles (the escape
    bounds from the first sight) and some runs end in a collision."""
    study = write_yaml(tmp_path / "mc.yaml", {
        "name": "mc", "base": str(PAPER_FILES["paper_b"]), "levels": ["point-mass"], "seeds": [1, 2],
        "overrides": {"timing": {"duration_s": 40.0}},
        "samples": {"count": 3, "seed": 5, "position_sigma_m": 20.0, "speed_sigma_mps": 2.0}})
    setups = [resolve(scenario_from_dict(r.scenario, r.source), r.level, r.seed) for r in load_study(study).runs]
    records = _alone_records(setups)
    assert any(o["escape_bound_clearance_m"] is not None for r in records for o in r.metrics["obstacle_distances_m"])
    assert any(r.metrics["ended_early"] for r in records) and any(not r.metrics["ended_early"] for r in records)
    results = EnsembleSimulation(setups, history=None).run()
    _assert_records_equal(results, records)
    _assert_records_equal(results, records, defer=True)  # every run's encounters bounded in one batch
    # histories held as copies (not rows of one block) give the same metrics
    copies = [copy.copy(r) for r in results]
    for r in copies:
        r.history = {k: np.array(v) for k, v in r.history.items()}
    _assert_records_equal(copies, records)


def test_the_double_integrators_runs_get_the_metrics_they_get_alone(tmp_path):
    study = write_yaml(tmp_path / "mc.yaml", {
        "name": "mc", "base": str(PAPER_FILES["paper_a"]), "levels": ["double-integrator"], "seeds": [1, 2],
        "overrides": {"timing": {"duration_s": 10.0}},
        "samples": {"count": 2, "seed": 5, "position_sigma_m": 20.0, "speed_sigma_mps": 2.0}})
    setups = [resolve(scenario_from_dict(r.scenario, r.source), r.level, r.seed) for r in load_study(study).runs]
    records = _alone_records(setups)
    assert records[0].metrics["swarm"]["propulsive_energy_j"] is None
    _assert_records_equal(EnsembleSimulation(setups, history=None).run(), records)


@pytest.mark.parametrize("count", [1, 2, 3, 4, 7, 8, 9, 12, 16, 17, 24, 31, 32, 33, 40])
def test_the_short_row_reductions_sum_in_numpys_own_order(count):
    """The column-by-column sums equal numpy's reductions to the bit (its pairwise summation of
    a row, its in-order sum over an axis that is not the last), NaN rows included."""
    rng = np.random.default_rng(count)
    x = rng.normal(size=(257, 5, count)) * np.exp(3 * rng.normal(size=(257, 5, count)))
    x[0] = np.nan
    x[1, :, : max(1, count // 2)] = np.nan
    x[2] = -0.0
    assert np.array_equal(sm._sum_last(x), np.sum(x, axis=-1), equal_nan=True)
    assert np.array_equal(np.signbit(sm._sum_last(x)), np.signbit(np.sum(x, axis=-1)))
    y = np.moveaxis(x, 2, 1).copy()  # (257, count, 5): the summed axis in the middle
    assert np.array_equal(sm._sum_axis1(y), np.sum(y, axis=1), equal_nan=True)
    assert np.array_equal(sm._count_last(x > 0), (x > 0).sum(axis=-1))
    assert np.array_equal(sm._fold_last(np.minimum, x), x.min(axis=-1), equal_nan=True)
    assert np.array_equal(sm._norm_last(x), np.linalg.norm(x, axis=-1), equal_nan=True)
    with np.errstate(all="ignore"), pytest.warns(RuntimeWarning):
        mean, std = np.nanmean(x, axis=-1), np.nanstd(x, axis=-1)
    assert np.array_equal(sm._nanmean_last(x), mean, equal_nan=True)
    assert np.array_equal(sm._nanstd_last(x), std, equal_nan=True)


@pytest.mark.parametrize("n", [1, 2, 4, 9])
def test_the_cosines_are_einsums(n):
    rng = np.random.default_rng(n)
    v = rng.normal(size=(300, n, 3)) * 30
    v[0, 0] = 0.0  # a speed of zero: NaN
    speed = np.linalg.norm(v, axis=-1)
    with np.errstate(all="ignore"):
        want = np.einsum("kia,kja->kij", v, v) / (speed[:, :, None] * speed[:, None, :])
    assert np.array_equal(sm._cosines(v), want, equal_nan=True)


def _study_setups(tmp_path, base, level, overrides, count=2, sigma=20.0):
    study = write_yaml(tmp_path / "mc.yaml", {
        "name": "mc", "base": str(PAPER_FILES[base]), "levels": [level], "seeds": [1, 2], "overrides": overrides,
        "samples": {"count": count, "seed": 5, "position_sigma_m": sigma, "speed_sigma_mps": 2.0}})
    return [resolve(scenario_from_dict(r.scenario, r.source), r.level, r.seed) for r in load_study(study).runs]


def test_obstacles_in_the_horizontal_reading_get_the_metrics_they_get_alone(tmp_path):
    """Under avoidance_distance: horizontal the obstacles' closest approaches, "reached" and the
    swarm's distances are horizontal (the collision regions are cylinders), formed from the
    positions' columns."""
    setups = _study_setups(tmp_path, "paper_b", "point-mass", {"timing": {"duration_s": 30.0},
                                                                "readings": {"avoidance_distance": "horizontal"}})
    records = _alone_records(setups)
    assert any(o["reached"] for r in records for o in r.metrics["obstacle_distances_m"])
    _assert_records_equal(EnsembleSimulation(setups, history=None).run(), records)


def test_runs_flown_through_a_collision_get_the_metrics_they_get_alone():
    """``on_collision: continue``: runs whose UAVs pass inside each other's collision regions
    and fly on ("collision" from the ticks inside, the episode's exit) beside runs that do not."""
    base = paper_dict("paper_a")
    base["timing"]["duration_s"] = 10.0
    base["faults"] = {"on_collision": "continue"}
    close = copy.deepcopy(base)  # UAV 3 overtakes UAV 2 from 8 m behind at its side: they collide
    close["uavs"][2].update(position_m=[-8.0, -60.0, 80.0], speed_mps=70.0)
    setups = _setups_of([base, close, close, base], seeds=[1, 1, 2, 4])
    records = _alone_records(setups)
    assert "collision" not in [r.status for r in records]  # flown on (UAV 3's dive ends it on the ground)
    assert [r.metrics["collision"] for r in records] == [False, True, True, False]
    assert records[1].metrics["collisions"][0]["exit_time_s"] is not None
    _assert_records_equal(EnsembleSimulation(setups, history=None).run(), records)


@pytest.mark.parametrize("where", ["distance", "V", "p"])
def test_a_nan_or_a_zero_in_a_runs_history_gets_the_metrics_it_gets_alone(where):
    """What the run-axis reductions cannot take as they take the others (a NaN distance, which
    np.argmin would pick first; a NaN or a zero where np.nanmin's sign of zero decides) gives
    the metrics the run gets alone all the same."""
    base = paper_dict("paper_a")
    base["timing"]["duration_s"] = 5.0
    setups = _setups_of([base, base, base], seeds=[1, 2, 3])
    results = EnsembleSimulation(setups, history=None).run()
    results = [copy.copy(r) for r in results]
    for r in results:
        r.history = {k: np.array(v) for k, v in r.history.items()}
        r.wall_time_s = 0.0
    if where == "distance":
        results[1].history["distance"][7, 1, 2] = np.nan
    elif where == "V":
        results[1].history["V"][3, 0] = np.nan
        results[2].history["V"][4, 2] = 0.0
    else:
        results[1].history["p"][5, 3, 2] = np.nan
    _assert_records_equal(results, [Run.from_result(r) for r in results])


def test_a_chunks_samples_validated_like_the_first_are_the_scenarios_validated_whole(tmp_path):
    """scenario_like: a sample that differs from the chunk's first run only in its UAVs and
    seed is the same Scenario as scenario_from_dict gives it; one with a bad start, a bad seed,
    other UAV ids or another section is validated whole (the error is scenario_from_dict's)."""
    study = write_yaml(tmp_path / "mc.yaml", {
        "name": "mc", "base": str(PAPER_FILES["paper_b"]), "levels": ["point-mass"], "seeds": [1, 2],
        "samples": {"count": 3, "seed": 5, "position_sigma_m": 20.0, "speed_sigma_mps": 2.0}})
    runs = load_study(study).runs
    first_data = runs[0].scenario
    first = scenario_from_dict(first_data, runs[0].source)
    assert len({json.dumps(r.scenario["uavs"]) for r in runs}) == 3 and len({r.seed for r in runs}) == 2
    for r in runs:
        like, whole = scenario_like(r.scenario, r.source, first, first_data), scenario_from_dict(r.scenario, r.source)
        assert like == whole and like.to_dict() == whole.to_dict() and like.model_fields_set == whole.model_fields_set

    def refused(data):
        with pytest.raises(InputError) as whole:
            scenario_from_dict(data, "sample.yaml")
        with pytest.raises(InputError) as like:
            scenario_like(data, "sample.yaml", first, first_data)
        assert str(like.value) == str(whole.value)
        return str(like.value)

    data = copy.deepcopy(runs[1].scenario)
    data["uavs"][1]["position_m"] = list(data["uavs"][0]["position_m"])  # inside UAV 1's collision region
    assert "uavs[1].position_m" in refused(data)
    data = copy.deepcopy(runs[1].scenario)
    data["uavs"][2]["speed_mps"] = -3.0
    assert "speed_mps" in refused(data)
    data = copy.deepcopy(runs[1].scenario)
    data["seed"] = -1
    assert "seed" in refused(data)
    data = copy.deepcopy(runs[1].scenario)
    data["uavs"][3]["id"] = data["uavs"][0]["id"]  # another id: the ids' checks again
    assert "unique UAV ids" in refused(data)
    data = copy.deepcopy(runs[1].scenario)
    data["radii"] = {**data["radii"], "detection_m": 0.1}  # another section: validated whole
    assert "radii.detection_m" in refused(data)
    data["radii"] = {**first_data["radii"], "uav_m": 2.5}
    assert scenario_like(data, "sample.yaml", first, first_data) == scenario_from_dict(data, "sample.yaml")


@pytest.mark.parametrize("gap", [0.0, 1e-9, -1e-9])
def test_a_start_at_the_edge_of_a_collision_region_is_decided_by_its_exact_distance(gap):
    """The starts are screened all at once (a margin for the last bits of a distance taken in
    another order); one within the margin of a region's edge is decided one by one, as before:
    at 2r or r + r_k (or inside) refused, beyond it flown."""
    data = paper_dict("paper_b")
    r, r_k = data["radii"]["uav_m"], data["obstacles"][0]["radius_m"]
    data["uavs"][0]["position_m"] = [0.0, 0.0, 100.0]
    near_uav, near_obstacle = copy.deepcopy(data), copy.deepcopy(data)
    near_uav["uavs"][1]["position_m"] = [2 * r + gap, 0.0, 100.0]
    near_obstacle["obstacles"][0]["center_m"] = [0.0, -(r + r_k + gap), 100.0]
    for case, field in ((near_uav, "uavs[1].position_m"), (near_obstacle, "obstacles[0]")):
        if gap > 0:
            scenario_from_dict(case, "edge.yaml")
        else:
            with pytest.raises(InputError, match=field.replace("[", r"\[").replace("]", r"\]")):
                scenario_from_dict(case, "edge.yaml")
