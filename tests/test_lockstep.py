"""Runs flown in lockstep (uavform.sim.lockstep) equal the same runs flown alone: the JSBSim
instances of one process share no state, every run is seeded from its own seed, and the
vectorised guidance (one law call for every run's UAVs) performs the single run's operations
on arrays with a run axis. Bit for bit on the paper's scenarios; 1e-9 m is the bound allowed."""

from __future__ import annotations

import numpy as np
import pytest

from uavform.config.scenario import load_scenario
from uavform.errors import UavformError
from uavform.setup import resolve
from uavform.sim.lockstep import Lockstep
from uavform.sim.loop import simulate

SCENARIO = "scenarios/paper_a.yaml"


def _assert_same_run(alone, together):
    assert together.status == alone.status and together.end_time_s == alone.end_time_s
    assert together.history.keys() == alone.history.keys()
    for key, column in alone.history.items():
        np.testing.assert_array_equal(together.history[key], column, err_msg=key)


def _check(level, duration_s, seeds, scenario=SCENARIO, vectorised=None):
    sc = load_scenario(scenario).with_changes(timing={"duration_s": duration_s})
    lock = Lockstep.of_seeds(sc, seeds, level, vectorised)
    assert lock.vectorised is (level == "jsbsim" if vectorised is None else vectorised)
    together = lock.run()
    assert len(together) == len(seeds)
    for seed, result in zip(seeds, together):
        assert result.seed == seed
        _assert_same_run(simulate(sc, level, seed=seed), result)
    return together


@pytest.mark.parametrize("vectorised", [True, False])
def test_six_dof_runs_in_lockstep_equal_the_runs_flown_alone(vectorised):
    # three JSBSim runs of 4 UAVs each (12 instances in one process), gusty paper_b seeds, past
    # the first obstacle's detection (the avoidance acts from 5.5 s at seed 1)
    results = _check("jsbsim", 12.0, [1, 2, 3], "scenarios/paper_b.yaml", vectorised)
    # the seeds matter: the runs are not copies of one another
    assert not np.array_equal(results[0].history["p"], results[1].history["p"])
    assert results[0].level == "jsbsim" and results[0].setup.level == "jsbsim"


@pytest.mark.parametrize("vectorised", [True, False])
def test_six_dof_runs_drawing_random_numbers_in_lockstep_equal_the_runs_flown_alone(vectorised):
    """Each JSBSim instance draws its Dryden turbulence and its autopilot's sensor noise from its
    own generator: stepped interleaved with other runs' instances a run is the same run as
    alone. Sensing (which the vectorised guidance does not take) only on the runs that are each
    their own Simulation."""
    sc = load_scenario(SCENARIO).with_changes(turbulence={"wind_at_20ft_mps": 7.7}, timing={"duration_s": 3.0})
    if not vectorised:
        sc = sc.with_changes(sensing={"enabled": True, "attitude_sigma_deg": 0.5, "rate_sigma_dps": 0.5})
    seeds = [1, 2, 3]
    lock = Lockstep.of_seeds(sc, seeds, "jsbsim", vectorised)
    together = lock.run()
    for seed, result in zip(seeds, together):
        _assert_same_run(simulate(sc, "jsbsim", seed=seed), result)
    assert not np.array_equal(together[0].history["alpha"], together[1].history["alpha"])


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["scenarios/paper_a.yaml", "scenarios/paper_b.yaml"])
def test_six_dof_runs_in_lockstep_equal_the_runs_flown_alone_over_the_whole_flight(scenario):
    _check("jsbsim", 100.0, [1, 2, 3, 4], scenario)


def test_a_six_dof_run_that_collides_leaves_the_lockstep_and_the_others_fly_on():
    sc = load_scenario(SCENARIO).with_changes(timing={"duration_s": 2.0})
    uavs = [u.model_dump() for u in sc.uavs]
    x, y, h = uavs[0]["position_m"]
    uavs[1].update(position_m=[x, y + 4.0, h], chi_deg=uavs[0]["chi_deg"] - 45.0)  # into UAV 1
    crowded = sc.with_changes(uavs=uavs)
    lock = Lockstep([resolve(sc, "jsbsim"), resolve(crowded, "jsbsim"), resolve(sc, "jsbsim", seed=2)])
    assert lock.vectorised
    fine, collided, other = lock.run()
    assert collided.status == "collision" and collided.end_time_s < 0.5
    assert fine.status == other.status == "ok" and fine.end_time_s == pytest.approx(2.0)
    _assert_same_run(simulate(crowded, "jsbsim"), collided)
    _assert_same_run(simulate(sc, "jsbsim", seed=2), other)


def test_lockstep_says_why_its_runs_cannot_share_one_guidance():
    sc = load_scenario(SCENARIO).with_changes(timing={"duration_s": 1.0}, communication={"enabled": True})
    lock = Lockstep.of_seeds(sc, [1, 2], "jsbsim")
    assert not lock.vectorised and lock.why_not_vectorised == "modelled communication"
    with pytest.raises(UavformError, match="cannot share one vectorised guidance: modelled communication"):
        Lockstep.of_seeds(sc, [1, 2], "jsbsim", vectorised=True)
    assert "level point-mass" in Lockstep.of_seeds(sc, [1], "point-mass").why_not_vectorised


def test_idealized_runs_in_lockstep_equal_the_runs_flown_alone():
    _check("point-mass", 10.0, [1, 5])
    _check("double-integrator", 10.0, [1, 5])


def test_a_run_that_ends_early_stops_without_stopping_the_others():
    sc = load_scenario(SCENARIO).with_changes(timing={"duration_s": 2.0})
    uavs = [u.model_dump() for u in sc.uavs]
    # UAV 2 starts 4 m beside UAV 1 (east), turned 45 deg towards it: they collide at once
    x, y, h = uavs[0]["position_m"]
    uavs[1].update(position_m=[x, y + 4.0, h], chi_deg=uavs[0]["chi_deg"] - 45.0)
    crowded = sc.with_changes(uavs=uavs)
    lock = Lockstep([resolve(sc, "point-mass"), resolve(crowded, "point-mass")])
    fine, collided = lock.run()
    assert collided.status == "collision" and collided.end_time_s < 0.5
    assert fine.status == "ok" and fine.end_time_s == pytest.approx(2.0)
    _assert_same_run(simulate(crowded, "point-mass"), collided)


def test_runs_of_different_shapes_are_refused_in_one_line():
    sc = load_scenario(SCENARIO)
    other = sc.with_changes(timing={"duration_s": 5.0})
    with pytest.raises(UavformError, match=r"run 1 .* expected .* share a shape"):
        Lockstep([resolve(sc, "point-mass"), resolve(other, "point-mass")])
