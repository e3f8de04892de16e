"""Formation and graph generators: the named geometry, connected graphs, valid scenarios."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from conftest import paper_dict
from uavform.config.generators import GRAPHS, SHAPES, formation_offsets, graph_edges, scaled_scenario

SPACING = 100.0
SIZES = [1, 2, 3, 4, 5, 7, 9, 16, 40]


def pairwise(xy):
    d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    return d[np.triu_indices(len(xy), 1)]


def same_point_set(a, b, tol=1e-9):
    d = np.linalg.norm(a[:, None] - b[None], axis=-1)
    return bool((d.min(axis=1) < tol).all() and (d.min(axis=0) < tol).all())


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("n", SIZES)
def test_distinct_centred_slots_at_least_spacing_apart(shape, n):
    off = formation_offsets(shape, n, SPACING, altitude_offset=1.0)
    assert off.shape == (n, 3)
    assert np.allclose(off[:, :2].mean(axis=0), 0.0, atol=1e-9)
    assert (off[:, 2] == 1.0).all()
    if n > 1:
        assert pairwise(off[:, :2]).min() >= SPACING - 1e-9  # distinct, and no two closer than spacing


@pytest.mark.parametrize("n", SIZES[1:])
def test_line_abreast_is_one_line_across_the_track(n):
    xy = formation_offsets("line_abreast", n, SPACING)[:, :2]
    assert np.allclose(xy[:, 0], 0.0)
    assert np.allclose(np.diff(xy[:, 1]), SPACING)


@pytest.mark.parametrize("n", SIZES[1:])
def test_echelon_is_a_diagonal_back_and_to_the_right(n):
    xy = formation_offsets("echelon", n, SPACING)[:, :2]
    step = SPACING / math.sqrt(2)
    assert np.allclose(np.diff(xy, axis=0), [-step, step])


@pytest.mark.parametrize("n", SIZES[1:])
def test_vee_is_symmetric_about_the_track_with_45_degree_arms(n):
    xy = formation_offsets("vee", n, SPACING)[:, :2]
    assert same_point_set(xy, xy * [1.0, -1.0])
    # on the arms x = x_apex - |y|, so x + |y| is the same for every slot
    assert np.allclose(xy[:, 0] + np.abs(xy[:, 1]), xy[0, 0] + abs(xy[0, 1]))


@pytest.mark.parametrize("n", SIZES[1:])
def test_ring_has_equal_radius_and_equal_spacing(n):
    xy = formation_offsets("ring", n, SPACING)[:, :2]
    radius = np.linalg.norm(xy, axis=1)
    assert np.allclose(radius, radius[0])
    order = np.argsort(np.arctan2(xy[:, 1], xy[:, 0]))
    chords = np.linalg.norm(xy[order] - np.roll(xy[order], -1, axis=0), axis=1)
    assert np.allclose(chords[: n if n > 2 else 1], SPACING)


@pytest.mark.parametrize("n", SIZES)
def test_grid_rows_across_the_track(n):
    xy = formation_offsets("grid", n, SPACING)[:, :2]
    cols = math.ceil(math.sqrt(n))
    rows = np.unique(np.round(xy[:, 0], 9))
    assert len(rows) == math.ceil(n / cols)
    assert np.allclose(np.diff(rows), SPACING)
    counts = [int(np.sum(np.isclose(xy[:, 0], x))) for x in rows[::-1]]  # front row first
    assert counts == [cols] * (n // cols) + ([n % cols] if n % cols else [])
    for x in rows:
        y = np.sort(xy[np.isclose(xy[:, 0], x), 1])
        assert np.allclose(np.diff(y), SPACING)


def test_rhombus_four_is_the_papers_offsets_69():
    paper = np.array([[0.0, -100.0, 1.0], [100.0, 0.0, 1.0], [-100.0, 0.0, 1.0], [0.0, 100.0, 1.0]])
    off = formation_offsets("rhombus", 4, 100.0, altitude_offset=1.0)
    assert np.allclose(off, paper - [*paper[:, :2].mean(axis=0), 0.0])
    assert np.allclose(paper_dict("paper_b")["formation_offsets_m"], off)


@pytest.mark.parametrize("n", [8, 12, 40])
def test_rhombus_slots_lie_on_a_diamond(n):
    xy = formation_offsets("rhombus", n, SPACING)[:, :2]  # n divisible by 4: centred on the diamond
    assert np.allclose(np.abs(xy).sum(axis=1), SPACING * n / 4)


def laplacian(edges, n):
    lap = np.zeros((n, n))
    for a, b in edges:
        lap[a - 1, b - 1] = lap[b - 1, a - 1] = -1.0
    np.fill_diagonal(lap, -lap.sum(axis=1))
    return lap


@pytest.mark.parametrize("kind", GRAPHS)
def test_every_graph_is_connected_simple_and_undirected(kind):
    for n in range(2, 41):
        offsets = formation_offsets("grid", n, SPACING)
        for k in (1, 2, 3):
            edges = graph_edges(kind, n, k=k, offsets=offsets, seed=n)
            pairs = [tuple(sorted(e)) for e in edges]
            assert all(len(e) == 2 and 1 <= e[0] < e[1] <= n for e in pairs), (kind, n, k, edges)  # no self-loops
            assert len(set(pairs)) == len(pairs), (kind, n, k)  # no duplicates either way round
            assert np.linalg.eigvalsh(laplacian(edges, n))[1] > 1e-9, (kind, n, k)  # connected


def test_k_nearest_links_each_uav_to_its_nearest_slots():
    offsets = formation_offsets("grid", 16, SPACING)
    edges = {tuple(sorted(e)) for e in graph_edges("k_nearest", 16, k=2, offsets=offsets)}
    d = np.linalg.norm(offsets[:, None, :2] - offsets[None, :, :2], axis=-1)
    np.fill_diagonal(d, np.inf)
    for i in range(16):
        for j in np.argsort(d[i])[:2]:
            assert tuple(sorted((i + 1, int(j) + 1))) in edges
    with pytest.raises(ValueError):
        graph_edges("k_nearest", 4)


def test_random_graph_is_deterministic_per_seed():
    assert graph_edges("random", 12, seed=5) == graph_edges("random", 12, seed=5)
    assert len({str(graph_edges("random", 12, seed=s)) for s in range(6)}) == 6


@pytest.mark.parametrize("n", [16, 64])
def test_scaled_scenario_validates(n):
    from uavform.config.scenario import scenario_from_dict
    base = paper_dict("paper_b")
    untouched = copy.deepcopy(base)
    data = scaled_scenario(base, n, "grid", "k_nearest")
    sc = scenario_from_dict(data, f"grid{n}")  # includes condition (21)
    assert base == untouched
    assert sc.n_uav == n and [u.id for u in sc.uavs] == list(range(1, n + 1))
    assert np.allclose(sc.offsets(), formation_offsets("grid", n, altitude_offset=1.0))
    # UAV i starts near its slot: UAV 1's slot is the reference start (formation.py)
    slots = np.array(base["reference"]["start_m"]) - sc.offsets()[0] + sc.offsets()
    assert np.linalg.norm(sc.initial_positions() - slots, axis=1).max() < 100.0
    assert sc.reference.access == [1]
    assert sc.obstacles == scenario_from_dict(base).obstacles


@pytest.mark.parametrize("shape", SHAPES)
def test_sixteen_in_each_shape_against_condition_21(shape):
    from uavform.errors import InputError
    from uavform.config.scenario import scenario_from_dict
    data = scaled_scenario(paper_dict("paper_b"), 16, shape, "k_nearest")
    if shape in ("line_abreast", "echelon"):
        # a line's nearest neighbours make a 16-long chain: e_2 = 2 (1 - cos(pi/16)) = 0.038,
        # below paper_b's 2 w_p w_c / w_v^2 = 0.08, so the loader must refuse it
        with pytest.raises(InputError, match=r"condition \(21\)"):
            scenario_from_dict(data, shape)
    else:
        scenario_from_dict(data, shape)


def test_unknown_names_are_refused():
    with pytest.raises(ValueError):
        formation_offsets("wedge", 4)
    with pytest.raises(ValueError):
        graph_edges("star", 4)
    with pytest.raises(ValueError):
        formation_offsets("grid", 0)


def test_grid16_obstacles_is_the_generated_grid():
    """scenarios/grid16_obstacles.yaml is what its header says: scaled_scenario's grid of 16
    at 150 m (starts rounded to 0.1 m) with obstacles added, and it loads."""
    from conftest import SCENARIOS
    from uavform.config.scenario import load_scenario
    sc = load_scenario(SCENARIOS / "grid16_obstacles.yaml")
    data = scaled_scenario(paper_dict("paper_b"), 16, "grid", "k_nearest", spacing=150.0)
    assert np.allclose(sc.initial_positions(), [u["position_m"] for u in data["uavs"]], atol=0.05)
    assert np.allclose(sc.offsets(), data["formation_offsets_m"])
    assert sc.graph.edges == data["graph"]["edges"]
    assert len(sc.obstacles) == 3
