"""Single runs on the compiled path (the optional ``compiled`` extra: numba).

- A run at an idealized level that the kernel can fly (the paper's law, scenario A's
  readings) is flown by it whole, through ``Simulation.run``, ``loop.simulate`` and
  ``uavform.simulate`` alike: its history equals the numpy loop's to 1e-9 m (positions,
  distances; velocities to 1e-9 m/s, the rest to 1e-9 of their size), the discrete
  quantities (detection, saturation flags, status, collisions) exactly, on the paper's
  scenarios A and B (B's point mass ends in a collision); ``RunResult.flown`` and the run's
  provenance say the compiled path flew it.
- ``$UAVFORM_COMPILED=0`` or ``compiled=False``: the numpy loop, to the bit; a law without a
  compiled form, or an outcome the numpy loop decides (a non-finite law output), likewise.
- At the 6-DOF level the kernel's guidance tick equals the numpy guidance's (every output of
  the tick) to 1e-9 at the states of a run through the obstacles of scenario B, a non-finite
  law output is the numpy guidance's LawError, and a JSBSim run flown with it equals the
  numpy-guided run to 1e-9 m.

Skipped where numba is not installed (the default test install).
"""

from __future__ import annotations

import copy

import numpy as np
import pytest

pytest.importorskip("numba")

import uavform  # noqa: E402
from conftest import paper_dict, run_departure  # noqa: E402
from uavform.config.scenario import scenario_from_dict  # noqa: E402
from uavform.guidance.inverse_map import flight_angles  # noqa: E402
from uavform.guidance.pipeline import Guidance  # noqa: E402
from uavform.guidance.wind import GustField  # noqa: E402
from uavform.laws.base import LawError  # noqa: E402
from uavform.setup import resolve  # noqa: E402
from uavform.sim import compiled, compiled_guidance, loop  # noqa: E402
from uavform.sim.loop import Simulation  # noqa: E402
from uavform.sim.provenance import versions  # noqa: E402

IDEALIZED = ["double-integrator", "point-mass"]


@pytest.fixture(autouse=True)
def _compiled_on(monkeypatch):
    monkeypatch.setenv(compiled.ENV, "1")


def _setup(data, level, seed=1):
    return resolve(scenario_from_dict(data, "test"), level, seed)


def _departure(a, b, tol=1e-9) -> str | None:
    """Where run ``a`` departs from ``b`` beyond ``tol`` (the discrete quantities: at all)."""
    return run_departure(a, b, tol, absolute=("t", "p", "v", "V", "distance"), collision_tol=tol)


@pytest.mark.parametrize("level", IDEALIZED)
@pytest.mark.parametrize("name", ["paper_a", "paper_b"])
def test_an_idealized_run_is_flown_whole_by_the_kernel_and_equals_the_numpy_loop(name, level):
    setup = _setup(paper_dict(name), level)
    sim = Simulation(setup)
    fast = sim.run()
    numpy_sim = Simulation(setup, compiled=False)
    numpy_run = numpy_sim.run()
    assert sim.done and sim.t == numpy_sim.t and sim.history is fast.history
    assert fast.flown == compiled.FLOWN_ALONE and numpy_run.flown == ""
    assert _departure(fast, numpy_run) is None
    if name == "paper_b" and level == "point-mass":  # the paper's B ends in a collision at the point mass
        assert fast.status == "collision" and len(fast.collisions) == 1
    else:
        assert fast.status == "ok" and len(fast.history["t"]) == setup.n_ticks
    if name == "paper_b":
        assert np.abs(fast.history["accel_avoid"]).max() > 0.1  # the avoidance acted


def test_every_single_run_entry_flies_the_kernel_and_the_provenance_says_so(tmp_path):
    data = paper_dict("paper_a")
    data["timing"]["duration_s"] = 10.0
    setup = _setup(data, "point-mass")
    told = []
    alone = loop.simulate(setup.scenario, "point-mass", 1, progress=told.append, setup=setup)
    assert alone.flown == compiled.FLOWN_ALONE and told == [alone.end_time_s]  # told once, at the end
    run = uavform.simulate(setup, "point-mass", 1)
    assert run.metrics["provenance"]["versions"]["compiled"] == versions()["compiled"] != "off"
    assert np.array_equal(run.history["p"], alone.history["p"])
    assert _departure(alone, Simulation(setup, compiled=False).run()) is None


@pytest.mark.parametrize("level", IDEALIZED)
def test_switched_off_the_numpy_loop_flies_to_the_bit(level, monkeypatch):
    data = paper_dict("paper_b")
    data["timing"]["duration_s"] = 20.0
    setup = _setup(data, level)
    numpy_run = Simulation(setup, compiled=False).run()
    monkeypatch.setenv(compiled.ENV, "0")
    off = Simulation(setup).run()
    assert off.flown == "" and versions()["compiled"] == "off"
    assert _departure(off, numpy_run, tol=0.0) is None


def test_a_law_without_a_compiled_form_and_a_non_finite_law_output_fly_the_numpy_loop():
    data = paper_dict("paper_a")
    data["timing"]["duration_s"] = 5.0
    other = copy.deepcopy(data)
    other["law"] = {"name": "consensus_apf"}
    setup = _setup(other, "point-mass")
    run = Simulation(setup).run()
    assert run.flown == "" and _departure(run, Simulation(setup, compiled=False).run(), tol=0.0) is None
    wild = copy.deepcopy(data)  # 1 / (2 w_c^2) = 5e307: the tracking term overflows to infinity
    wild["weights"].update(w_c=1e-154)
    setup = _setup(wild, "double-integrator")
    with np.errstate(all="ignore"):
        run = Simulation(setup).run()
        numpy_run = Simulation(setup, compiled=False).run()
    assert run.flown == "" and run.status == "law_error"
    assert _departure(run, numpy_run, tol=0.0) is None and str(run.error) == str(numpy_run.error)


def _tick_departure(a, b) -> str | None:
    """Where compiled guidance output ``a`` departs from the numpy guidance's ``b`` beyond 1e-9."""
    pairs = {"accel": (a.law.accel, b.law.accel), "avoidance_accel": (a.law.avoidance_accel, b.law.avoidance_accel),
             "n_g_raw": (a.raw.n_g, b.raw.n_g), "phi_raw": (a.raw.phi_rad, b.raw.phi_rad),
             "thrust_raw": (a.raw.thrust_n, b.raw.thrust_n), "n_g": (a.command.n_g, b.command.n_g),
             "phi": (a.command.phi_rad, b.command.phi_rad), "thrust": (a.command.thrust_n, b.command.thrust_n),
             "wind_along": (a.wind_along, b.wind_along), "centre_distance": (a.centre_distance, b.centre_distance)}
    for key, (x, y) in pairs.items():
        if x.shape != y.shape or (np.abs(x - y) / np.maximum(1.0, np.abs(y))).max() > 1e-9:
            return f"{key}: {x} vs {y}"
    for key, x, y in (("saturated", a.command.saturated, b.command.saturated), ("visible", a.visible, b.visible)):
        if x.shape != y.shape or (x != y).any():
            return f"{key}: {x} vs {y}"
    return None


def test_the_compiled_guidance_tick_equals_the_numpy_guidance_at_the_6dof_level():
    """At every tick's state of scenario B's point-mass run (the formation through its two
    obstacles, the gust on), the 6-DOF setup's guidance computed both ways."""
    data = paper_dict("paper_b")
    states = Simulation(_setup(data, "point-mass"), compiled=False).run().history
    setup = _setup(data, "jsbsim")
    numpy_guidance = Guidance(setup.scenario, setup.seed, setup=setup)
    fast = compiled_guidance.for_run(setup, Guidance(setup.scenario, setup.seed, setup=setup),
                                     GustField(setup.scenario.gust, setup.scenario.n_uav, setup.seed))
    assert isinstance(fast, compiled_guidance.CompiledGuidance) and fast.flown == compiled.FLOWN_GUIDANCE
    wind = GustField(setup.scenario.gust, setup.scenario.n_uav, setup.seed)
    departures, acted, saturated = [], 0, 0
    for k in range(len(states["t"])):
        t, p, v = float(states["t"][k]), states["p"][k], states["v"][k]
        angles = flight_angles(v)
        a, b = fast(t, p, v, None, angles), numpy_guidance(t, p, v, wind, angles)
        acted += bool(np.abs(b.law.avoidance_accel).max() > 0.1)
        saturated += bool(b.command.saturated.any())
        if (why := _tick_departure(a, b)) is not None:
            departures.append((t, why))
    assert departures == []
    assert acted > 50 and saturated > 10  # the ticks cover the avoidance and the limits


def test_a_non_finite_law_output_is_the_numpy_guidances_law_error():
    data = paper_dict("paper_a")
    data["weights"].update(w_c=1e-154)
    setup = _setup(data, "jsbsim")
    fast = compiled_guidance.for_run(setup, Guidance(setup.scenario, setup.seed, setup=setup),
                                     GustField(setup.scenario.gust, setup.scenario.n_uav, setup.seed))
    numpy_guidance = Guidance(setup.scenario, setup.seed, setup=setup)
    wind = GustField(setup.scenario.gust, setup.scenario.n_uav, setup.seed)
    p, v = setup.scenario.initial_positions(), setup.scenario.initial_velocities()
    with np.errstate(all="ignore"):
        with pytest.raises(LawError) as numpy_error:
            numpy_guidance(1.0, p, v, wind)
        with pytest.raises(LawError) as fast_error:
            fast(1.0, p, v, wind)
        assert not np.isfinite(fast(1.0, p, v, wind, check=False).law.accel).all()  # logged, not judged
    assert str(fast_error.value) == str(numpy_error.value)


def test_what_the_compiled_guidance_cannot_compute_it_leaves_to_the_numpy_guidance():
    data = paper_dict("paper_a")
    data["readings"] = {**data["readings"], "saturation": "lift_first"}
    setup = _setup(data, "jsbsim")
    assert compiled.guidance_unsupported(setup) == "readings.saturation lift_first (the compiled kernel flies " \
                                                   "independent)"
    assert compiled_guidance.for_run(setup, Guidance(setup.scenario, setup.seed, setup=setup),
                                     GustField(setup.scenario.gust, setup.scenario.n_uav, setup.seed)) is None


def test_a_6dof_run_with_the_compiled_guidance_equals_the_numpy_guided_run():
    pytest.importorskip("jsbsim")
    data = paper_dict("paper_b")
    data["timing"]["duration_s"] = 5.0
    setup = _setup(data, "jsbsim")
    fast = Simulation(setup).run()
    numpy_run = Simulation(setup, compiled=False).run()
    assert fast.flown == compiled.FLOWN_GUIDANCE and numpy_run.flown == ""
    assert fast.status == "ok" and _departure(fast, numpy_run) is None


def test_a_law_that_raises_when_constructed_is_named_by_the_numpy_loop_at_its_level():
    data = paper_dict("paper_a")
    data["law"] = {"name": "broken_laws:RaisesInInit"}
    run = Simulation(_setup(data, "double-integrator")).run()
    assert run.flown == "" and run.status == "law_error"
    assert "raised when constructed as Class(scenario, params) (double-integrator): KeyError: 'weights'" \
        in run.status_reason
