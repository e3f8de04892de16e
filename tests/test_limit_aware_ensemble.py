"""limit_aware's ensemble form (uavform.laws.limit_aware, uavform.sim.ensemble).

- Every run of an ensemble flies the commands of the same run alone, to the bit: dispersed
  placements of paper_b (refine_paper_b's samples), with the escape look-ahead flown in the
  ensemble: here two runs at the point mass to 50 s (past the first encounter and the escape's
  return); in the slow suite also the double integrator, and 48 runs per level over the
  paper's 140 s.
- A run that leaves the ensemble early leaves the others' state alone, and a tick asked again
  for some runs (the ensemble drops a run whose law output is not finite and flies the tick
  again) starts from their state before it.
- One tick of a fresh law at scattered states equals the single-run form under the readings
  the law reads (the 3-D and the horizontal region).
"""

from __future__ import annotations

from dataclasses import fields, replace

import numpy as np
import pytest

from conftest import PAPER_FILES, paper_dict
from uavform.config.scenario import scenario_from_dict
from uavform.config.study import load_study
from uavform.guidance.pipeline import perfect_information
from uavform.setup import resolve
from uavform.sim.ensemble import EnsembleLawInput, EnsembleSimulation
from uavform.sim.loop import simulate

REFINE = PAPER_FILES["paper_b"].parent / "studies" / "refine_paper_b.yaml"


# The default suite's flights end here: past the first obstacle's encounter and the escape's
# return (the escapes are what the ensemble form must decide alike); the slow suite flies 140 s.
SHORT_S = 50.0


def _setups(level: str, count: int, start: int = 0, duration_s: float | None = SHORT_S):
    runs = load_study(REFINE).runs[start:start + count]
    out = []
    for r in runs:
        data = r.scenario
        if duration_s is not None:
            data = {**data, "timing": {**data["timing"], "duration_s": duration_s}}
        out.append(resolve(scenario_from_dict(data, r.source), level, r.seed))
    return out


def _fly(setups):
    """The ensemble's results, and how many UAV-ticks of the ensemble flew an escape."""
    sim = EnsembleSimulation(setups).reset()
    escaping = 0
    while not sim.done:
        sim.step()
        state = sim.law._ensemble_state
        if state is not None:
            escaping += int((state["escape"] >= 0).sum())
    return sim.results, escaping


def _assert_bit_identical(ens, alone):
    assert (ens.status, ens.status_reason, ens.end_time_s) == (alone.status, alone.status_reason, alone.end_time_s)
    assert set(ens.history) == set(alone.history)
    for key, a in alone.history.items():
        assert np.array_equal(ens.history[key], a, equal_nan=True), key


def _check_runs(level, count, start=0, duration_s=SHORT_S):
    setups = _setups(level, count, start, duration_s)
    results, escaping = _fly(setups)
    assert escaping > 0  # the look-ahead over the escapes was flown in the ensemble
    for setup, ens in zip(setups, results):
        assert ens.end_time_s == setup.scenario.timing.duration_s
        _assert_bit_identical(ens, simulate(setup.scenario, level, setup.seed, setup=setup))


@pytest.mark.parametrize("level", ["point-mass", pytest.param("double-integrator", marks=pytest.mark.slow)])
def test_ensemble_runs_fly_the_commands_of_the_runs_alone(level):
    _check_runs(level, 2)


@pytest.mark.slow
@pytest.mark.parametrize("level", ["point-mass", "double-integrator"])
def test_a_larger_ensemble_flies_the_commands_of_its_runs_alone(level):
    _check_runs(level, 48, start=3, duration_s=None)   # the study's own 140 s


def test_a_run_that_ends_early_leaves_the_others_to_fly_as_alone():
    """The middle run starts low in a dive and meets the ground within a second; the others
    fly on with their own state (kept by run index) and equal their runs alone."""
    setups = _setups("point-mass", 3)
    data = setups[1].scenario.to_dict()
    data["uavs"][2].update(position_m=[data["uavs"][2]["position_m"][0], data["uavs"][2]["position_m"][1], 5.0],
                           gamma_deg=-20.0)
    setups[1] = resolve(scenario_from_dict(data, "dive"), "point-mass", setups[1].seed)
    results, _ = _fly(setups)
    assert results[1].status != "ok" and results[1].end_time_s < 2.0
    for j in (0, 2):
        _assert_bit_identical(results[j], simulate(setups[j].scenario, "point-mass", setups[j].seed, setup=setups[j]))


def _inputs(setups, ticks):
    """The law inputs of an ensemble's first ``ticks`` ticks, as the ensemble builds them."""
    sim = EnsembleSimulation(setups).reset()
    recorded, law = [], sim.law
    sim.law = type("Recorder", (), {"ensemble": lambda self, inp: (recorded.append(inp), law.ensemble(inp))[1]})()
    for _ in range(ticks):
        sim.step()
    return recorded


def _subset(inp: EnsembleLawInput, rows) -> EnsembleLawInput:
    per_run = {f.name: getattr(inp, f.name)[rows] for f in fields(inp)
               if isinstance(getattr(inp, f.name), np.ndarray) and getattr(inp, f.name).ndim >= 1
               and len(getattr(inp, f.name)) == len(inp.p) and f.name not in ("offsets", "laplacian", "reference_access")}
    return replace(inp, **per_run)


def test_a_tick_asked_again_for_some_runs_starts_from_their_state_before_it():
    """Ticks 0..k for three runs, then tick k again for runs 0 and 2 (as the ensemble does
    after dropping run 1) and on: the same commands as a law that never saw the repeat."""
    setups = _setups("point-mass", 3)
    inputs = _inputs(setups, 560)  # to t = 28 s: the first obstacle is in sight by then
    once, twice = (s.law.build(s.law_context) for s in setups[:2])
    keep = np.array([0, 2])
    for inp in inputs[:-40]:
        once.ensemble(inp)
        twice.ensemble(inp)
    acted = False
    for inp in inputs[-40:]:  # 26 s to 28 s: the filter acts on the first obstacle
        twice.ensemble(inp)  # the tick with every run ...
        a = twice.ensemble(_subset(inp, keep))  # ... asked again without run 1
        b = once.ensemble(_subset(inp, keep))
        assert np.array_equal(a.accel, b.accel)
        acted |= bool(b.active.any())
    assert acted
    for key in ("side", "last_accel", "detour_p", "detour_v", "n_hist", "phi_hist", "escape", "escape_from"):
        assert np.array_equal(twice._ensemble_state[key][keep], once._ensemble_state[key][keep]), key


@pytest.mark.parametrize("readings", [{}, {"avoidance_distance": "horizontal"}])
def test_one_tick_of_the_ensemble_form_equals_the_single_run_form(readings):
    data = paper_dict("paper_b")
    data["law"] = {"name": "limit_aware"}
    data["readings"] = {**data.get("readings", {}), **readings}
    sc = scenario_from_dict(data, "paper_b")
    setup = resolve(sc, "point-mass")
    rng = np.random.default_rng(11)
    centers = sc.obstacle_centers()
    count = 40
    p = centers[rng.integers(0, len(centers), (count, sc.n_uav))] + rng.normal(0.0, 45.0, (count, sc.n_uav, 3))
    p[..., 2] = np.abs(p[..., 2]) + 40.0
    v = rng.normal(0.0, 1.0, (count, sc.n_uav, 3)) * [8.0, 8.0, 2.0] + [55.0, 0.0, 0.0]
    sim = EnsembleSimulation([setup]).reset()
    _, d_xy, d3, visible, obj = sim._sight(p)
    inp = replace(sim._law_input(np.full(count, 12.5), p, v, np.linalg.norm(v, axis=-1), visible, d_xy, d3, obj),
                  runs=np.arange(count))
    out = setup.law.build(setup.law_context).ensemble(inp)
    acting = 0
    for r in range(count):
        single = setup.law.build(setup.law_context)(perfect_information(sc, p[r], v[r], 12.5))
        assert np.array_equal(out.accel[r], single.accel)
        assert np.array_equal(out.active[r], single.active)
        acting += bool(single.active.any())
    assert acting >= 10  # the states exercise the filter, not only the consensus
