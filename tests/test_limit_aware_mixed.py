"""limit_aware in a mixed formation (scenarios/paper_a_mixed.yaml): every UAV's filter,
escapes and envelope are its own airframe's.

- Flown at the idealized levels, no UAV's command is ever clipped by its own limits (the law
  fits each UAV's envelope; with the scenario-level limits for all, the aerosonde's thrust,
  36.4 N against the scenario's 125 N, was clipped on 44 % of the point-mass ticks).
- Each UAV's level-turn acceleration and escapes follow its own limits (the aerosonde's 70 deg
  bank against the uav20's 80 deg); at the 6-DOF level its roll-in follows its airframe's.
- A formation "mixed" in name only (every UAV names the scenario's own limits) flies the
  commands of the plain formation, to the bit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import paper_dict
from uavform.config.scenario import load_scenario, scenario_from_dict
from uavform.guidance.inverse_map import drag
from uavform.guidance.pipeline import perfect_information
from uavform.laws import LimitAware, level_turn_accel
from uavform.laws.limit_aware import ENVELOPE_SLACK
from uavform.setup import resolve
from uavform.sim.loop import simulate

MIXED = "scenarios/paper_a_mixed.yaml"


def _mixed(law=None):
    sc = load_scenario(MIXED)
    data = sc.to_dict()
    data["law"] = {"name": "limit_aware", **({"params": law} if law else {})}
    return scenario_from_dict(data, MIXED)


@pytest.mark.parametrize("level", ["point-mass", pytest.param("double-integrator", marks=pytest.mark.slow)])
def test_no_uav_is_commanded_beyond_its_own_limits(level):
    # the first 8 s: the formation gathers, the aerosonde on its own 36.4 N from the first tick
    # (a law with the scenario's 125 N for all would command beyond it at once)
    result = simulate(_mixed().with_changes(timing={"duration_s": 8.0}), level, 1)
    assert (result.history["thrust_raw"][:, 0] >= 36.3).sum() > 100   # it did fly on its limit
    assert result.status == "ok"
    clipped = result.history["saturated"].any(axis=2).mean(axis=0)  # per UAV, of the ticks
    assert (clipped == 0.0).all(), clipped


def test_each_uav_turns_and_escapes_within_its_own_limits():
    ctx = resolve(_mixed(), "point-mass").law_context
    law = LimitAware(ctx, LimitAware.Params())
    assert ctx.mixed
    for i in range(ctx.n):
        lim, g = ctx.control_limits_of(i), ctx.constants_of(i).g_mps2
        assert law._a_max[i] == level_turn_accel(lim, g)
        escapes = law.airframes[law.kind[i]].escapes
        assert np.abs(escapes[:, 1]).max() == pytest.approx(lim.bank_max_rad * (1.0 - ENVELOPE_SLACK), rel=1e-12)
        assert (escapes[:, 0] <= lim.n_g_max).all() and (escapes[:, 0] >= lim.n_g_min).all()
    banks = [np.abs(law.airframes[law.kind[i]].escapes[:, 1]).max() for i in range(ctx.n)]
    assert math.degrees(banks[0]) < 70.0 < math.degrees(banks[2]) < 80.0  # the aerosonde's autopilot holds 70 deg


def test_each_uav_accelerates_along_its_track_as_its_own_thrust_and_drag_allow():
    """Asked for far more than any can do, in level flight at 25 m/s, each UAV is given its
    own (T_max - D(25 m/s, n = 1)) / m: the aerosonde's motor (36.4 N), the uav7's (60 N),
    the uav20's (125 N), each with its own mass and polar (drag (66) with its constants)."""
    ctx = resolve(_mixed(), "point-mass").law_context
    law = LimitAware(ctx, LimitAware.Params())
    n = ctx.n
    v = np.tile([25.0, 0.0, 0.0], (1, n, 1))
    demand = np.tile([50.0, 0.0, 0.0], (1, n, 1))
    none = np.zeros((1, n), dtype=bool)
    along = law._fit_envelope(demand, v, np.full((1, n), 25.0), none, none)[0, :, 0]
    expected = [(ctx.control_limits_of(i).thrust_max_n * (1.0 - ENVELOPE_SLACK) - drag(25.0, 1.0, ctx.constants_of(i)))
                / ctx.constants_of(i).mass_kg for i in range(n)]
    np.testing.assert_allclose(along, expected, rtol=1e-9)
    # the scenario's motor (125 N) would have given the aerosonde and the uav7 several times more
    scenario_thrust = ctx.control_limits.thrust_max_n * (1.0 - ENVELOPE_SLACK)
    for i in (0, 1):
        assert along[i] < 0.5 * (scenario_thrust - drag(25.0, 1.0, ctx.constants_of(i))) / ctx.constants_of(i).mass_kg


@pytest.mark.slow
def test_at_the_6dof_level_each_uav_builds_its_turn_over_its_own_roll_in():
    """The roll-in params (the uav20's) scaled by each airframe's measured roll-in against the
    scenario airframe's: the uav20s keep them, the aerosonde and the uav7 their own."""
    ctx = resolve(_mixed(), "jsbsim").law_context
    law = LimitAware(ctx, LimitAware.Params())
    prm = law.params
    for i in range(ctx.n):
        ratio = ctx.roll_in_s_of(i) / ctx.roll_in_s
        a = law.airframes[law.kind[i]]
        assert (a.roll_in_s, a.bank_roll_in_s, a.load_roll_in_s) == pytest.approx(
            (prm.roll_in_s * ratio, prm.bank_roll_in_s * ratio, prm.load_roll_in_s * ratio), rel=1e-12)
    assert law.airframes[law.kind[2]].roll_in_s == prm.roll_in_s
    assert law.airframes[law.kind[0]].roll_in_s != prm.roll_in_s


def test_a_formation_mixed_in_name_only_flies_the_plain_commands():
    data = paper_dict("paper_b")
    data["law"] = {"name": "limit_aware"}
    plain = scenario_from_dict(data, "paper_b")
    for u in data["uavs"]:
        u["limits"] = {"thrust_max_n": data["limits"]["thrust_max_n"]}
    named = scenario_from_dict(data, "paper_b")
    ctx_plain, ctx_named = resolve(plain, "point-mass").law_context, resolve(named, "point-mass").law_context
    assert ctx_named.mixed and not ctx_plain.mixed
    rng = np.random.default_rng(5)
    centers = plain.obstacle_centers()
    acting = 0
    for _ in range(30):
        p = centers[rng.integers(0, len(centers), plain.n_uav)] + rng.normal(0.0, 45.0, (plain.n_uav, 3))
        p[:, 2] = np.abs(p[:, 2]) + 40.0
        v = rng.normal(0.0, 1.0, (plain.n_uav, 3)) * [8.0, 8.0, 2.0] + [55.0, 0.0, 0.0]
        a, b = LimitAware(ctx_plain, None), LimitAware(ctx_named, None)
        for t in (10.0, 10.05, 10.1):  # a few ticks: the state carried over too
            inp = perfect_information(plain, p + v * (t - 10.0), v, t)
            out_a, out_b = a(inp), b(inp)
            assert np.array_equal(out_a.accel, out_b.accel)
            acting += bool(out_a.active.any())
    assert acting >= 10
