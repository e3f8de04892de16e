"""Formation and graph generators for any number of UAVs.

Shapes (offsets sigma_i in the paper's frame, x along the direction of flight, centred on
the formation's centroid; the reference is UAV 1's slot, see formation.py): ``rhombus``
(the paper's four-UAV diamond, generalised as points on a diamond outline), ``line_abreast``,
``echelon`` (a diagonal line back and to the right), ``vee`` (symmetric about the track),
``grid`` (rows across the track), ``ring``. Graphs (undirected edge lists of UAV ids 1..n, always connected):
``path``, ``ring``, ``k_nearest`` (each UAV to its k nearest slots, plus the path so the
graph is connected), ``random`` (a random spanning tree plus extra edges, seeded).
"""

from __future__ import annotations

import math

import numpy as np

from uavform import streams

SHAPES = ("rhombus", "line_abreast", "echelon", "vee", "grid", "ring")
GRAPHS = ("path", "ring", "k_nearest", "random")


def formation_offsets(shape: str, n: int, spacing: float = 100.0, altitude_offset: float = 0.0) -> np.ndarray:
    """Offsets (n,3) of ``shape`` with neighbouring slots about ``spacing`` apart."""
    if n < 1:
        raise ValueError("a formation needs at least one UAV")
    k = np.arange(n, dtype=float)
    if shape == "line_abreast":
        xy = np.stack([np.zeros(n), (k - (n - 1) / 2) * spacing], axis=1)
    elif shape == "echelon":
        xy = np.stack([-k * spacing / math.sqrt(2), k * spacing / math.sqrt(2)], axis=1)
    elif shape == "vee":
        # the apex, then pairs right/left down the arms; an even n leaves the apex empty so
        # the vee stays symmetric about the track
        j = k if n % 2 else k + 1
        side = np.where(j % 2 == 1, 1.0, -1.0) * np.ceil(j / 2)
        xy = np.stack([-np.abs(side) * spacing / math.sqrt(2), side * spacing / math.sqrt(2)], axis=1)
    elif shape == "grid":
        cols = math.ceil(math.sqrt(n))
        xy = np.stack([-(k // cols) * spacing, (k % cols) * spacing], axis=1)
    elif shape == "ring":
        radius = spacing / (2 * math.sin(math.pi / n)) if n > 1 else 0.0
        angle = 2 * math.pi * k / n
        xy = np.stack([radius * np.cos(angle), radius * np.sin(angle)], axis=1)
    elif shape == "rhombus":
        # the paper's order for n = 4: left, front, back, right (sigma_1..sigma_4 of (69))
        if n == 4:
            xy = np.array([[0.0, -1.0], [1.0, 0.0], [-1.0, 0.0], [0.0, 1.0]]) * spacing
        else:
            # walk the diamond |x| + |y| = a, grown with n so neighbours stay sqrt(2) spacing
            # apart as in the paper's n = 4
            t = 4.0 * k / n
            a = spacing * max(1.0, n / 4.0)
            corners = np.array([[0.0, -1.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]]) * a
            i = np.floor(t).astype(int)
            xy = corners[i] + (t - i)[:, None] * (corners[i + 1] - corners[i])
    else:
        raise ValueError(f"unknown shape {shape!r}; expected one of {SHAPES}")
    xy = xy - xy.mean(axis=0)
    return np.column_stack([xy, np.full(n, altitude_offset)])


def graph_edges(kind: str, n: int, k: int = 2, offsets: np.ndarray | None = None, seed: int = 0,
                extra_edge_probability: float = 0.2) -> list[list[int]]:
    """Undirected, connected edge list over UAV ids 1..n."""
    path = [[i, i + 1] for i in range(1, n)]
    if kind == "path":
        edges = path
    elif kind == "ring":
        edges = path + ([[n, 1]] if n > 2 else [])
    elif kind == "k_nearest":
        if offsets is None:
            raise ValueError("k_nearest needs the formation offsets")
        d = np.linalg.norm(offsets[:, None, :2] - offsets[None, :, :2], axis=-1)
        np.fill_diagonal(d, np.inf)
        # at most n - 1 neighbours: past that argsort reaches the UAV itself (a self-loop)
        pairs = {tuple(sorted((i + 1, int(j) + 1))) for i in range(n) for j in np.argsort(d[i])[:min(k, n - 1)]}
        edges = [list(p) for p in sorted(pairs | {tuple(e) for e in path})]
    elif kind == "random":
        rng = streams.generator("random_graph", seed)
        order = rng.permutation(n) + 1
        pairs = {tuple(sorted((int(order[i]), int(order[rng.integers(0, i)])))) for i in range(1, n)}
        for i in range(1, n + 1):
            for j in range(i + 1, n + 1):
                if rng.random() < extra_edge_probability:
                    pairs.add((i, j))
        edges = [list(p) for p in sorted(pairs)]
    else:
        raise ValueError(f"unknown graph {kind!r}; expected one of {GRAPHS}")
    return edges


def generated_structure(reference: dict, n: int, shape: str = "grid", graph: str = "k_nearest",
                        spacing: float = 100.0, altitude_offset: float = 1.0, start_jitter_m: float = 20.0,
                        seed: int = 0, k: int = 2, extra_edge_probability: float = 0.2) -> dict:
    """The ``uavs``, ``graph`` and ``formation_offsets_m`` sections of n UAVs in ``shape``
    around ``reference`` (a scenario's reference section): they start near their slots
    (seeded jitter, a fifth of it vertical) at the reference's speed and heading, UAV 1's slot
    at the reference start; UAV 1 keeps the reference (``reference.access: [1]``)."""
    offsets = formation_offsets(shape, n, spacing, altitude_offset=altitude_offset)
    rng = streams.generator("formation_start", seed, n)
    centre = np.array(reference["start_m"], dtype=float) - offsets[0]
    starts = centre + offsets + rng.normal(0.0, start_jitter_m, (n, 3)) * [1.0, 1.0, 0.2]
    speed = float(np.linalg.norm(reference["velocity_mps"]))
    heading = math.degrees(math.atan2(reference["velocity_mps"][1], reference["velocity_mps"][0]))
    return {"uavs": [{"id": i + 1, "position_m": [float(c) for c in starts[i]], "speed_mps": speed,
                      "gamma_deg": 0.0, "chi_deg": heading} for i in range(n)],
            "graph": {"edges": graph_edges(graph, n, k=k, offsets=offsets, seed=seed,
                                           extra_edge_probability=extra_edge_probability)},
            "formation_offsets_m": [[float(c) for c in o] for o in offsets],
            "reference": {**reference, "access": [1]}}


def scaled_scenario(base: dict, n: int, shape: str = "grid", graph: str = "k_nearest",
                    spacing: float = 100.0, start_jitter_m: float = 20.0, seed: int = 0) -> dict:
    """A copy of scenario dict ``base`` with n UAVs in ``shape`` (see generated_structure),
    named ``<base name>_<shape><n>``. A scenario file says the same with a ``formation:``
    section."""
    out = dict(base)
    out["name"] = f"{base['name']}_{shape}{n}"
    out.update(generated_structure(base["reference"], n, shape, graph, spacing, 1.0, start_jitter_m, seed))
    return out
