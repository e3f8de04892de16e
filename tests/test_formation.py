"""Law (43), tracking (38) and avoidance (39)-(42) against references written from the paper.

References here are independent of ``laws/wang_xin_2013.py``: the Laplacian (68) as printed, (43)
with explicit Kronecker products, finite differences of the penalties, and the tangent
from a rotation of the line of sight checked for tangency to the safety circle.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from conftest import paper_dict
from uavform.config.scenario import scenario_from_dict
from uavform.guidance.pipeline import PerfectInformation
from uavform.laws import LawInput, WangXin2013 as FormationLaw


def evaluate(law, p, v, t=0.0):
    """The law's output with the paper's perfect information at (p, v)."""
    return law(LawInput.exact(law.scenario, p, v, t))

LAPLACIAN_68 = np.array([[1, -1, 0, 0], [-1, 2, -1, 0], [0, -1, 2, -1], [0, 0, -1, 1]], dtype=float)
READINGS = list(itertools.product(["literal", "mirrored"], ["3d", "horizontal"]))


# --- Laplacian ---------------------------------------------------------------------------
def test_paper_laplacian_matches_68_and_is_a_connected_graph_laplacian(paper_a):
    lap = paper_a.laplacian()
    np.testing.assert_array_equal(lap, LAPLACIAN_68)
    np.testing.assert_array_equal(lap, lap.T)
    np.testing.assert_array_equal(lap.sum(axis=1), 0.0)
    eig = np.linalg.eigvalsh(lap)
    assert eig.min() > -1e-12  # positive semi-definite
    assert np.sum(np.abs(eig) < 1e-9) == 1  # one zero eigenvalue: connected
    # path graph P4: eigenvalues 2 - 2 cos(k pi / 4)
    np.testing.assert_allclose(eig, 2 - 2 * np.cos(np.arange(4) * np.pi / 4), atol=1e-12)


def test_laplacian_given_as_matrix_equals_edge_list():
    data = paper_dict()
    data["graph"] = {"laplacian": LAPLACIAN_68.tolist()}
    np.testing.assert_array_equal(scenario_from_dict(data).laplacian(), LAPLACIAN_68)


# --- law (43) without avoidance ----------------------------------------------------------
def _tracking_grad_38(p, v, t, sc):
    w = sc.weights
    p_ref = np.array(sc.reference.start_m) + np.array(sc.reference.velocity_mps) * t
    grad = 2 * w.w_tp * w.w_tv * (p - p_ref) + 2 * w.w_tv**2 * (v - np.array(sc.reference.velocity_mps))
    return grad * sc.reference_mask()[:, None]


def test_law_equals_43_with_kronecker_products(paper_a):
    sc, law = paper_a, FormationLaw(paper_a)
    w = sc.weights
    big_l = np.kron(sc.laplacian(), np.eye(3))
    rng = np.random.default_rng(0)
    for _ in range(5):
        p = rng.uniform(-3000, 3000, (4, 3))  # UAVs and obstacle far apart: no avoidance
        v = rng.uniform(-80, 80, (4, 3))
        t = rng.uniform(0, 100)
        expected = (-(w.w_p / w.w_c) * big_l @ (p - sc.offsets()).ravel()
                    - (w.w_v / w.w_c) * big_l @ v.ravel()
                    - 1 / (2 * w.w_c**2) * _tracking_grad_38(p, v, t, sc).ravel()).reshape(4, 3)
        out = evaluate(law, p, v, t)
        np.testing.assert_array_equal(out.avoidance_accel, 0.0)
        np.testing.assert_allclose(out.accel, expected, rtol=1e-12, atol=1e-12)


def _three_uav_scenario():
    data = paper_dict()
    data["uavs"] = [
        {"id": 1, "position_m": [0.0, 0.0, 100.0], "speed_mps": 40.0},
        {"id": 2, "position_m": [-300.0, 400.0, 150.0], "speed_mps": 70.0, "chi_deg": 30.0, "gamma_deg": 5.0},
        {"id": 3, "position_m": [200.0, -500.0, 60.0], "speed_mps": 55.0, "chi_deg": -20.0},
    ]
    data["graph"] = {"edges": [[1, 2], [2, 3]]}
    data["formation_offsets_m"] = [[0.0, 0.0, 0.0], [-80.0, 60.0, 5.0], [80.0, -60.0, -5.0]]
    data["reference"] = {"start_m": [0.0, 0.0, 100.0], "velocity_mps": [50.0, 10.0, 0.0], "access": [1]}
    data["obstacles"] = []
    data["radii"] = {"uav_m": 1.5, "detection_m": 2.0, "safe_m": 30.0}  # avoidance only inside 3.5 m
    return scenario_from_dict(data)


def test_law_on_the_double_integrator_reaches_formation_and_reference():
    """Integrate p' = v, v' = U(p, v, t) continuously: p_i - sigma_i reach a common value,
    v_i a common velocity, and UAV 1 (reference access) the reference (Definition 4.1)."""
    sc = _three_uav_scenario()
    law = FormationLaw(sc)
    information = PerfectInformation(sc)
    avoidance_seen = []

    def rhs(t, y):
        p, v = y[:9].reshape(3, 3), y[9:].reshape(3, 3)
        out = law(information(p, v, t))
        avoidance_seen.append(np.abs(out.avoidance_accel).max())
        return np.concatenate([v.ravel(), out.accel.ravel()])

    y0 = np.concatenate([sc.initial_positions().ravel(), sc.initial_velocities().ravel()])
    t_end = 500.0  # slowest closed-loop mode decays with time constant ~24 s
    sol = solve_ivp(rhs, (0, t_end), y0, rtol=1e-9, atol=1e-9)
    assert sol.success
    p, v = sol.y[:9, -1].reshape(3, 3), sol.y[9:, -1].reshape(3, 3)
    assert max(avoidance_seen) == 0.0
    rel = p - sc.offsets()
    np.testing.assert_allclose(rel - rel.mean(axis=0), 0.0, atol=1e-3)
    np.testing.assert_allclose(v, np.tile(sc.reference.velocity_mps, (3, 1)), atol=1e-4)
    p_ref = np.array(sc.reference.start_m) + np.array(sc.reference.velocity_mps) * t_end
    np.testing.assert_allclose(p[0], p_ref, atol=1e-3)  # p_1 -> p_ref, not p_1 - sigma_1


# --- tracking gradient (38) --------------------------------------------------------------
def _fd_grad_v(f, v, h=1e-3):
    """Central differences of a per-UAV scalar f(v) (n,) w.r.t. v (n,3)."""
    grad = np.zeros_like(v)
    for k in range(3):
        dv = np.zeros_like(v)
        dv[:, k] = h
        grad[:, k] = (f(v + dv) - f(v - dv)) / (2 * h)
    return grad


def test_tracking_gradient_38_matches_finite_differences(paper_a):
    law = FormationLaw(paper_a)
    rng = np.random.default_rng(1)
    for _ in range(5):
        p, v, t = rng.uniform(-500, 500, (4, 3)), rng.uniform(-80, 80, (4, 3)), rng.uniform(0, 50)
        fd = _fd_grad_v(lambda vv: law.tracking_penalty(p, vv, t), v)
        np.testing.assert_allclose(law.tracking_gradient(p, v, t), fd, rtol=1e-7, atol=1e-7)
        np.testing.assert_array_equal(law.tracking_gradient(p, v, t)[1:], 0.0)  # only UAV 1 has access


def test_tracking_penalty_is_the_quadratic_form_37(paper_a):
    law, w = FormationLaw(paper_a), paper_a.weights
    q = np.block([[w.w_tp**2 * np.eye(3), w.w_tp * w.w_tv * np.eye(3)],
                  [w.w_tp * w.w_tv * np.eye(3), w.w_tv**2 * np.eye(3)]])
    rng = np.random.default_rng(2)
    p, v, t = rng.uniform(-500, 500, (4, 3)), rng.uniform(-80, 80, (4, 3)), 12.0
    p_ref, v_ref = law.reference(t)
    x = np.concatenate([p[0] - p_ref, v[0] - v_ref])
    np.testing.assert_allclose(law.tracking_penalty(p, v, t)[0], x @ q @ x, rtol=1e-12)


# --- avoidance (39)-(42) -----------------------------------------------------------------
R_UAV, R_DET, R_SAFE = 1.5, 100.0, 30.0
OBSTACLE = np.array([1000.0, 0.0, 80.0])
R_OBS = 15.0


def _one_uav_law(tangent_side="literal", distance="3d", tangent_reference="x_axis"):
    data = paper_dict()
    data["uavs"] = [{"id": 1, "position_m": [0.0, 0.0, 80.0], "speed_mps": 60.0}]
    data["graph"] = {"edges": []}
    data["formation_offsets_m"] = [[0.0, 0.0, 0.0]]
    data["obstacles"] = [{"center_m": OBSTACLE.tolist(), "radius_m": R_OBS}]
    data["radii"] = {"uav_m": R_UAV, "detection_m": R_DET, "safe_m": R_SAFE}
    data["readings"].update(tangent_side=tangent_side, avoidance_distance=distance,
                            tangent_reference=tangent_reference)
    return FormationLaw(scenario_from_dict(data))


def _reference_penalty(p, v, tangent_side, distance):
    """(39)-(42) for one UAV and the obstacle, the tangent by rotating the LOS by the
    half-angle asin((r_safe + r_bar)/d): clockwise (toward -y for an object ahead) for the
    literal reading, away from the object's side for the mirrored one."""
    rel = OBSTACLE - p
    d_xy = np.hypot(rel[0], rel[1])
    d = np.linalg.norm(rel) if distance == "3d" else d_xy
    if d > R_DET + R_OBS:
        return 0.0
    coef = ((R_DET + R_OBS) ** 2 - d**2) ** 2 / (d**2 - (R_UAV + R_OBS) ** 2) ** 2
    delta = np.arcsin(min((R_SAFE + R_OBS) / d_xy, 1.0))
    turn = -delta if tangent_side == "literal" or rel[1] >= 0 else delta
    rot = np.array([[np.cos(turn), -np.sin(turn)], [np.sin(turn), np.cos(turn)]])
    e = rot @ (rel[:2] / d_xy)
    v_xy = v[:2]
    perp = v_xy - e * (e @ v_xy)
    return coef * perp @ perp


def _uav_near_obstacle(d_xy, bearing_deg, dh=0.0):
    """A UAV position at horizontal distance d_xy from the obstacle, seen on bearing
    ``bearing_deg`` (LOS angle from x), and dh below it."""
    b = np.radians(bearing_deg)
    return OBSTACLE - np.array([d_xy * np.cos(b), d_xy * np.sin(b), dh])


@pytest.mark.parametrize("tangent_side,distance", READINGS)
def test_avoidance_penalty_and_gradient_in_the_reaction_region(tangent_side, distance):
    law = _one_uav_law(tangent_side, distance)
    rng = np.random.default_rng(3)
    for _ in range(20):
        p = _uav_near_obstacle(rng.uniform(50, 105), rng.uniform(-60, 60), rng.uniform(-20, 20))
        v = rng.uniform(-70, 70, 3) + np.array([60.0, 0, 0])
        penalty, grad, in_det, d = law.avoidance_terms(p[None], v[None])
        assert in_det[0, 1] and d[0, 1] < R_DET + R_OBS
        np.testing.assert_allclose(penalty[0], _reference_penalty(p, v, tangent_side, distance), rtol=1e-9)
        fd = _fd_grad_v(lambda vv: law.avoidance_terms(p[None], vv)[0], v[None])
        np.testing.assert_allclose(grad, fd, rtol=1e-6, atol=1e-9 * max(1.0, np.abs(grad).max()))
        assert grad[0, 2] == 0.0  # only the horizontal velocity is penalised


@pytest.mark.parametrize("tangent_side,distance", READINGS)
def test_avoidance_is_zero_in_the_safety_region(tangent_side, distance):
    law = _one_uav_law(tangent_side, distance)
    for d_xy in (R_DET + R_OBS + 1e-6, 200.0, 900.0):
        p = _uav_near_obstacle(d_xy, 10.0)
        penalty, grad, in_det, _ = law.avoidance_terms(p[None], np.array([[60.0, 5.0, 1.0]]))
        assert penalty[0] == 0.0 and not in_det[0, 1]
        np.testing.assert_array_equal(grad, 0.0)


@pytest.mark.parametrize("tangent_side,distance", READINGS)
def test_avoidance_is_continuous_at_the_detection_boundary(tangent_side, distance):
    """The coefficient and its derivative vanish at d = R + r_bar: penalty and velocity
    gradient shrink like eps^2 inside, and the position derivative of the penalty vanishes."""
    law = _one_uav_law(tangent_side, distance)
    v = np.array([[60.0, -10.0, 0.0]])

    def at(eps):
        return law.avoidance_terms(_uav_near_obstacle(R_DET + R_OBS - eps, 20.0)[None], v)

    mid_penalty, mid_grad = at(50.0)[:2]
    for eps in (1e-1, 1e-2):
        penalty, grad = at(eps)[:2]
        small_penalty, small_grad = at(eps / 10)[:2]
        assert penalty[0] < 1e-6 * mid_penalty[0]
        assert np.abs(grad).max() < 1e-6 * np.abs(mid_grad).max()
        np.testing.assert_allclose(penalty / small_penalty, 100.0, rtol=0.05)  # ~ eps^2
    # d(penalty)/d(distance) = 2 coef' ... with coef' ~ (R + r_bar)^2 - d^2: linear in eps
    def slope(eps, h=1e-5):
        return (at(eps - h)[0][0] - at(eps + h)[0][0]) / (2 * h)

    assert abs(slope(1e-2)) < 1e-5 * abs(slope(50.0))
    np.testing.assert_allclose(slope(1e-2) / slope(1e-3), 10.0, rtol=0.05)


def test_avoidance_coefficient_grows_without_bound_at_the_collision_region():
    law = _one_uav_law()
    v = np.array([[60.0, 0.0, 0.0]])
    penalties = [law.avoidance_terms(_uav_near_obstacle(R_UAV + R_OBS + eps, 5.0)[None], v)[0][0]
                 for eps in (1.0, 1e-2, 1e-4)]
    assert penalties[0] < penalties[1] < penalties[2]
    assert penalties[2] > 1e6 * penalties[0]


def law_in_detection(law, p, v):
    return bool(law.avoidance_terms(p[None], v)[2][0, 1])


def test_avoidance_uses_3d_or_horizontal_distance_as_read():
    """An obstacle 110 m away horizontally and 50 m below: outside R + r_bar = 115 m in 3-D
    (d = 120.8 m), inside it horizontally."""
    p = _uav_near_obstacle(110.0, 0.0, dh=-50.0)
    v = np.array([[60.0, 0.0, 0.0]])
    assert law_in_detection(_one_uav_law(distance="3d"), p, v) is False
    assert law_in_detection(_one_uav_law(distance="horizontal"), p, v) is True


# --- tangent geometry (Fig. 4) -----------------------------------------------------------
def _avoidance_accel(law, p, v):
    return evaluate(law, p[None], v[None]).avoidance_accel[0]


@pytest.mark.parametrize("tangent_side,side_y,expected_sign", [
    ("literal", +1, -1), ("literal", -1, -1), ("mirrored", +1, -1), ("mirrored", -1, +1)])
def test_tangent_side_deflection_for_a_uav_flying_along_x(tangent_side, side_y, expected_sign):
    """Obstacle ahead, 10 deg off the +x track on the +y or -y side: inside the collision
    cone (the half-angle asin(45/80) = 34 deg exceeds 10 deg)."""
    law = _one_uav_law(tangent_side)
    p = _uav_near_obstacle(80.0, 10.0 * side_y)
    accel = _avoidance_accel(law, p, np.array([60.0, 0.0, 0.0]))
    assert np.sign(accel[1]) == expected_sign
    assert accel[2] == 0.0


@pytest.mark.parametrize("tangent_side,distance", READINGS)
def test_tangent_touches_the_safety_circle(tangent_side, distance):
    """The velocity gradient is 2 coef (v - e e^T v), perpendicular to e; the line through
    the UAV along e must pass r_bar + r_safe from the object's centre."""
    law = _one_uav_law(tangent_side, distance)
    rng = np.random.default_rng(4)
    for _ in range(20):
        p = _uav_near_obstacle(rng.uniform(50, 110), rng.uniform(-80, 80), rng.uniform(-5, 5))
        v = np.array([60.0, rng.uniform(-30, 30), 0.0])
        grad = law.avoidance_terms(p[None], v[None])[1][0]
        e = np.array([-grad[1], grad[0]]) / np.hypot(grad[0], grad[1])
        rel = (OBSTACLE - p)[:2]
        np.testing.assert_allclose(abs(rel[0] * e[1] - rel[1] * e[0]), R_OBS + R_SAFE, rtol=1e-9)


def test_heading_reference_is_the_x_axis_reading_rotated():
    """For a formation flying along heading psi, the mirrored tangent measured from the
    heading gives the x-axis case rotated by psi: deflection away from the object's side."""
    law = _one_uav_law("mirrored", tangent_reference="heading")
    for side in (+1, -1):
        p_x = _uav_near_obstacle(80.0, 10.0 * side)
        a_x = _avoidance_accel(law, p_x, np.array([60.0, 0.0, 0.0]))
        for psi in np.radians([35.0, 150.0, -100.0]):
            rot = np.array([[np.cos(psi), -np.sin(psi), 0], [np.sin(psi), np.cos(psi), 0], [0, 0, 1]])
            p = OBSTACLE - rot @ (OBSTACLE - p_x)
            a = _avoidance_accel(law, p, rot @ np.array([60.0, 0.0, 0.0]))
            np.testing.assert_allclose(a, rot @ a_x, rtol=1e-9, atol=1e-12)
