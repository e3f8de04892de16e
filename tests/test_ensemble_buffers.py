"""History arrays kept from one ensemble for the next (uavform.sim.ensemble.HistoryBuffers).

A batch worker flies chunk after chunk of one shape; the arrays an ensemble logs into are
handed to the next one instead of being mapped afresh. What must hold: every run flown into
reused arrays is the run flown into fresh ones, to the bit (stale rows of the previous flight,
a run that ended early, the NaN of an avoidance part never given), and no result of an earlier
flight shares memory with the arrays a later one writes.
"""

from __future__ import annotations

import copy
import importlib

import numpy as np
import pytest

from conftest import paper_dict
from uavform.config.scenario import scenario_from_dict
from uavform.setup import resolve
from uavform.sim.ensemble import EnsembleSimulation, HistoryBuffers, simulate_ensemble


def _setups(level: str, seeds, dive: bool = False, duration_s: float = 12.0):
    """paper_a runs at ``level`` with ``seeds``; ``dive``: the first run's UAV 1 starts low and
    diving, so that it ends early (ground contact) and its rows stop being written."""
    out = []
    for q, seed in enumerate(seeds):
        data = copy.deepcopy(paper_dict("paper_a"))
        data["timing"]["duration_s"] = duration_s
        data["seed"] = seed
        for i, u in enumerate(data["uavs"]):
            u["position_m"] = [x + (3.0 * seed * (i + 1 - 2 * k) if k < 2 else 0.0) for k, x in enumerate(u["position_m"])]
        if dive and q == 0:
            data["uavs"][0].update(position_m=[0.0, -200.0, 8.0], gamma_deg=-20.0)
        out.append(resolve(scenario_from_dict(data), level, seed))
    return out


def _snapshot(results) -> list[dict]:
    return [{"status": r.status, "end": r.end_time_s, "history": {k: np.array(v, copy=True) for k, v in r.history.items()},
             "sparse": None if getattr(r, "sparse", None) is None
             else {k: np.array(v, copy=True) for k, v in r.sparse.items()}} for r in results]


def _assert_same(a: list[dict], b: list[dict]) -> None:
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert (x["status"], x["end"]) == (y["status"], y["end"])
        for part in ("history", "sparse"):
            if x[part] is None or y[part] is None:
                assert x[part] is None and y[part] is None
                continue
            assert list(x[part]) == list(y[part])
            for key, value in x[part].items():
                other = y[part][key]
                assert value.dtype == other.dtype and value.shape == other.shape, key
                # to the bit, NaN included: the same bytes
                assert value.tobytes() == other.tobytes(), key


@pytest.mark.parametrize("level", ["point-mass", "double-integrator"])
@pytest.mark.parametrize("history", [1, None, 5])
def test_runs_flown_into_reused_arrays_are_the_runs_flown_into_fresh_ones(level, history):
    first = _setups(level, [3, 4, 5], dive=True)  # one run ends early: its later rows are never written
    second = _setups(level, [6, 7, 8])  # the same shape, other initial states: every row is written over
    fresh = [_snapshot(EnsembleSimulation(s, history=history).run()) for s in (first, second)]
    buffers = HistoryBuffers()
    before = EnsembleSimulation(first, history=history, buffers=buffers).run()
    kept = _snapshot(before)
    # the second flight writes into the first one's arrays: it flies as into fresh ones, and
    # the first one's results (copies) are untouched by it
    again = EnsembleSimulation(second, history=history, buffers=buffers).run()
    assert buffers._arrays is not None
    _assert_same(kept, fresh[0])
    _assert_same(_snapshot(again), fresh[1])
    _assert_same(_snapshot(before), fresh[0])
    assert fresh[0][0]["status"] == "ground_contact" and fresh[0][0]["end"] < 12.0


def test_the_buffers_hand_back_the_same_arrays_for_the_same_layout_and_let_go_of_another():
    buffers = HistoryBuffers()
    made = []

    def allocate(size):
        def make():
            made.append(size)
            return {"a": np.empty(size)}
        return make

    a = buffers.take(("x", 4), allocate(4))
    buffers.give(("x", 4), a)
    assert buffers.take(("x", 4), allocate(4)) is a and made == [4]  # kept, not made again
    assert buffers.take(("x", 4), allocate(4)) is not a and made == [4, 4]  # taken: not handed out twice
    buffers.give(("x", 4), a)
    b = buffers.take(("y", 8), allocate(8))  # another layout: made afresh, the kept arrays let go
    assert b["a"].shape == (8,) and made == [4, 4, 8] and buffers._arrays is None


def test_simulate_ensemble_reuses_one_chunks_arrays_for_the_next_and_gives_the_same_runs():
    setups = _setups("double-integrator", [1, 2, 3, 4, 5], duration_s=6.0)
    by_chunks = simulate_ensemble(setups, chunk=2)  # three chunks: 2, 2 and 1 runs
    whole = EnsembleSimulation(setups).run()
    _assert_same(_snapshot(by_chunks), _snapshot(whole))


def test_a_workers_chunks_recorded_through_kept_arrays_give_the_rows_of_fresh_ones(tmp_path, monkeypatch):
    """run_chunk as a pool worker runs it (its _WORKER_BUFFERS made by the pool's set-up):
    chunk after chunk of one shape through the same arrays, every row as with fresh ones; and
    a batch on two workers writes the table of one worker in the caller's process."""
    from conftest import PAPER_FILES, write_yaml
    from uavform.config.study import load_study
    from uavform.sim import batch

    study = load_study(write_yaml(tmp_path / "mc.yaml", {
        "name": "mc", "base": str(PAPER_FILES["paper_a"]), "levels": ["double-integrator", "point-mass"],
        "seeds": {"count": 2, "start": 1}, "overrides": {"timing": {"duration_s": 8.0}},
        "samples": {"count": 9, "seed": 3, "position_sigma_m": 20.0, "speed_sigma_mps": 2.0}}))
    tasks = batch.ensemble_chunks(study.runs, workers=1)

    def rows():
        return [[{k: v for k, v in o["row"].items() if k != "wall_time_s"} for o in batch.run_chunk(t)] for t in tasks]

    assert batch._WORKER_BUFFERS is None  # the caller's process keeps nothing
    fresh = rows()
    monkeypatch.setattr(batch, "_WORKER_BUFFERS", HistoryBuffers())
    kept = rows()
    assert batch._WORKER_BUFFERS._arrays is not None  # the last chunk's arrays, kept for a next one
    assert kept == fresh
    batch.run_batch(study, tmp_path / "two", workers=2)
    monkeypatch.setattr(batch, "_WORKER_BUFFERS", None)
    batch.run_batch(study, tmp_path / "one", workers=1)
    assert (tmp_path / "two" / "results.csv").read_text() == (tmp_path / "one" / "results.csv").read_text()


def test_the_workers_of_a_local_dask_cluster_keep_history_buffers_as_the_pools_do():
    """What the batch runs on the workers of the LocalCluster it starts (_keep_history_buffers):
    each worker process then has its buffers; the driver's process keeps none."""
    pytest.importorskip("distributed")
    from dask.distributed import Client, LocalCluster

    from uavform.sim import batch

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster, Client(cluster) as client:
        def kept():  # (run in each worker: its own module's buffers)
            return type(importlib.import_module("uavform.sim.batch")._WORKER_BUFFERS).__name__

        before = client.run(kept)
        client.run(batch._keep_history_buffers)
        after = client.run(kept)
    assert len(before) == 2 and set(before.values()) == {"NoneType"}
    assert set(after.values()) == {"HistoryBuffers"}
    assert batch._WORKER_BUFFERS is None
