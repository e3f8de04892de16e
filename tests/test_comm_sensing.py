"""Imperfect communication and sensing: messages reach the law as specified, noise as set."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from uavform.guidance.communication import Network
from uavform.laws import LawInput, WangXin2013
from uavform.config.scenario import Communication, Sensing, load_scenario
from uavform.guidance.sensing import Navigation
from uavform.sim.loop import simulate

TWO_UAV_LAPLACIAN = np.array([[1.0, -1.0], [-1.0, 1.0]])


def network(**cfg) -> Network:
    p0 = np.array([[0.0, 0.0, 80.0], [0.0, 100.0, 80.0]])
    v0 = np.array([[60.0, 0.0, 0.0], [60.0, 0.0, 0.0]])
    return Network(Communication(enabled=True, **cfg), TWO_UAV_LAPLACIAN, np.array([True, False]),
                   p0, v0, np.zeros(3), np.array([60.0, 0.0, 0.0]), seed=3)


def scripted_states(t):
    """UAV 2 (index 1) reports its send time in its x coordinate: views show message ages."""
    p = np.array([[0.0, 0.0, 80.0], [t, 100.0, 80.0]])
    v = np.array([[60.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    return p, v


def test_fixed_latency_delivers_each_message_after_the_latency():
    net = network(update_rate_hz=10.0, latency_s=0.25)
    dt = 0.05
    for k in range(200):
        t = k * dt
        view_p, _ = net.neighbour_views(t, *scripted_states(t))
        sent = view_p[0, 1, 0]  # what UAV 1 knows of UAV 2: the send time of the newest message
        if t >= 0.25:
            # newest message sent at a multiple of 0.1 s, at least 0.25 s ago
            expected = np.floor(round((t - 0.25) / 0.1, 9)) * 0.1
            assert sent == pytest.approx(expected, abs=1e-9), t
        else:
            assert sent == 0.0  # the briefed initial state until the first arrival
    # UAV 2's row holds its own true state
    assert view_p[1, 1, 0] == pytest.approx(t)


def test_extrapolation_projects_the_held_message_with_its_velocity():
    net = network(update_rate_hz=10.0, latency_s=0.25, hold="extrapolate")
    t = 3.0
    for k in range(int(t / 0.05) + 1):
        view_p, _ = net.neighbour_views(k * 0.05, *scripted_states(k * 0.05))
    assert view_p[0, 1, 0] == pytest.approx(t)  # velocity 1 m/s in x: extrapolated to now


def test_bernoulli_loss_rate():
    net = network(update_rate_hz=20.0, loss={"model": "bernoulli", "probability": 0.3})
    for k in range(4000):
        net.neighbour_views(k * 0.05, *scripted_states(k * 0.05))
    n = net.links.sent
    assert n == 8000
    ratio = net.delivery_ratio()
    assert abs(ratio - 0.7) < 4 * np.sqrt(0.21 / n)  # within 4 sigma of the binomial


def test_gilbert_elliott_bursts():
    enter, leave = 0.05, 0.25
    net = network(update_rate_hz=20.0, loss={"model": "gilbert_elliott", "probability": 0.0,
                                             "burst_enter_probability": enter,
                                             "burst_exit_probability": leave, "loss_in_burst": 1.0})
    lost = []
    for k in range(20000):
        before = net.links.delivered
        net.neighbour_views(k * 0.05, *scripted_states(k * 0.05))
        lost.append(net.links.delivered - before < 2)
    stationary = enter / (enter + leave)
    assert 1 - net.delivery_ratio() == pytest.approx(stationary, rel=0.1)
    # bursts: the mean run of consecutive losses on a link is 1 / P(exit)
    link_bad = np.array(lost)
    runs = np.diff(np.flatnonzero(np.diff(np.concatenate([[0], link_bad.astype(int), [0]]))))[::2]
    assert runs.mean() > 2.0  # far longer than the 1.0 of independent losses at this rate


def test_late_older_messages_never_overwrite_newer_ones():
    net = network(update_rate_hz=20.0, latency_s=0.05, latency_jitter_s=0.5)
    last = -1.0
    for k in range(600):
        view_p, _ = net.neighbour_views(k * 0.05, *scripted_states(k * 0.05))
        assert view_p[0, 1, 0] >= last
        last = view_p[0, 1, 0]


def test_reference_reaches_access_uavs_over_the_link():
    net = network(update_rate_hz=10.0, latency_s=0.3)
    for k in range(41):
        ref_p, _ = net.reference_views(k * 0.05, np.array([60.0 * k * 0.05, 0.0, 80.0]), np.array([60.0, 0.0, 0.0]))
    assert ref_p[0, 0] == pytest.approx(60.0 * 1.7)  # t = 2.0: newest message sent at 1.7 s
    assert ref_p[1, 0] == pytest.approx(60.0 * 2.0)  # no access: exact (and unused by the law)


def test_perfect_views_reproduce_the_paper_law():
    sc = load_scenario("scenarios/paper_b.yaml")
    law = WangXin2013(sc)
    rng = np.random.default_rng(1)
    p = sc.initial_positions() + rng.normal(0, 30, (4, 3))
    v = sc.initial_velocities()
    exact = LawInput.exact(sc, p, v, 2.0)
    assert np.isnan(exact.neighbour_p[0, 2]).all()  # UAV 1 is no neighbour of UAV 3: unknown
    over_links = replace(exact, exact_links=False)  # the same views, read the way the links' are
    np.testing.assert_allclose(law(over_links).accel, law(exact).accel, atol=1e-12)


def test_navigation_noise_statistics_and_rate():
    cfg = Sensing(enabled=True, gnss_rate_hz=5.0, position_sigma_m=2.0, vertical_sigma_m=4.0,
                  velocity_sigma_mps=0.3, object_sigma_m=0.5, object_sigma_per_m=0.02)
    n = 200
    nav = Navigation(cfg, n, seed=4)
    p = np.zeros((n, 3))
    v = np.zeros((n, 3))
    errors, vel_errors, fixes = [], [], set()
    for k in range(100):  # 5 s at 20 Hz: 25 fixes
        p_nav, v_nav = nav.own_state(k * 0.05, p, v)
        if k % 4 == 0:
            errors.append(p_nav.copy())
            vel_errors.append(v_nav.copy())
        fixes.add(float(nav.fix_time[0]))  # per UAV; all fix together without an outage
    assert len(fixes) == 25
    err = np.concatenate(errors)
    np.testing.assert_allclose(err.std(axis=0), [2.0, 2.0, 4.0], rtol=0.05)
    assert np.concatenate(vel_errors).std() == pytest.approx(0.3, rel=0.05)
    # objects: sigma = 0.5 + 0.02 * range per axis
    centers = np.array([[100.0, 0.0, 0.0], [1000.0, 0.0, 0.0]])
    seen = np.stack([nav.seen_objects(p, centers) for _ in range(20)])
    err_obj = (seen - centers).reshape(-1, 2, 3)
    np.testing.assert_allclose(err_obj.std(axis=(0, 2)), [0.5 + 2.0, 0.5 + 20.0], rtol=0.05)


def test_degraded_information_runs_deterministically():
    sc = load_scenario("scenarios/paper_a.yaml").with_changes(
        timing={"duration_s": 10.0},
        communication={"enabled": True, "latency_s": 0.2, "loss": {"model": "bernoulli", "probability": 0.2}},
        sensing={"enabled": True})
    a, b = simulate(sc, "point-mass"), simulate(sc, "point-mass")
    for key in a.history:
        np.testing.assert_array_equal(a.history[key], b.history[key], err_msg=key)
    assert 0.7 < a.info["link_delivery_ratio"] < 0.9
    assert 0.5 < np.sqrt(np.mean(a.history["nav_error_m"] ** 2)) < 6.0  # |3-D error| of 1.5/1.5/3 m axes
