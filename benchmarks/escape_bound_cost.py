"""What the escape bounds of a run's encounters cost against the run itself at the point mass:
each law of laws_paper_b on scenario B flown at the point mass (CPU time of ``simulate``), and
the bounds metrics.json records for it (``sim.metrics._escape_bounds``: the 3-D and the planar
bound of each obstacle's closest encounter). CPU times, the least of three, each bound with no
recent grid bests to guess from (``escape._RECENT_BESTS`` emptied: a first encounter's cost).

    python benchmarks/escape_bound_cost.py
    python benchmarks/escape_bound_cost.py --task wang_xin_2013

``--task LAW`` flies one ensemble task of paper_b at the point mass (the 32 runs of
``benchmarks/ensemble_throughput.py --escape-bounds LAW``: 2 gust seeds x 16 samples of 20 m /
2 m/s, 140 s), gathers the encounter each obstacle's closest UAV had at its first sight, and
prints the CPU per 3-D bound bounded one encounter at a time (``bound_for_3d``, as a run with
one encounter does) and all the task's encounters in one batch (``bound_for_3d_many``), the
planar bound's, and whether the batch gives each encounter's bound to the bit, with the load
average. Both forms are timed on the same encounters, in this process, the least of three; the
one-at-a-time form starts each round with no recent grid bests (``escape._RECENT_BESTS``), as
a fresh worker does. It runs on any version of the package (``PYTHONPATH=<an older
checkout>/src``): one without ``bound_for_3d_many`` prints no batch figure.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import tempfile
import time
from pathlib import Path

import yaml

from uavform import geometry, load_scenario
from uavform.config.scenario import scenario_from_dict
from uavform.laws import escape
from uavform.sim.loop import simulate
from uavform.sim.metrics import _deepest_points, _escape_bounds, _obstacle_approaches

ROOT = Path(__file__).resolve().parents[1]


def least(fn, repeat=3, before=None):
    best, out = float("inf"), None
    for _ in range(repeat):
        if before is not None:
            before()
        t0 = time.process_time()
        out = fn()
        best = min(best, time.process_time() - t0)
    return best, out


def _forget() -> None:
    recent = getattr(escape, "_RECENT_BESTS", None)
    if recent is not None:
        recent.clear()


def runs_table() -> None:
    base = load_scenario(ROOT / "scenarios" / "paper_b.yaml").to_dict()
    print("| law | status | run [s] | bounds of its encounters [s] | encounters | bounds / run |")
    print("|---|---|---|---|---|---|")
    for law in ("wang_xin_2013", "limit_aware", "consensus_apf"):
        sc = scenario_from_dict({**base, "law": {"name": law}}, f"paper_b, {law}")
        run_s, result = least(lambda: simulate(sc, "point-mass"))
        hist = result.history
        ended = bool(hist["t"][-1] < sc.timing.duration_s - 1e-9)
        per_obs = _obstacle_approaches(sc, hist, [u.id for u in sc.uavs], ended,
                                       _deepest_points(result, geometry.collision_radii(sc)), set())
        bound_s, _ = least(lambda: _escape_bounds(result, [dict(o) for o in per_obs]), before=_forget)
        seen = sum(o["uav"] is not None for o in per_obs)
        print(f"| {law} | {result.status} | {run_s:.3f} | {bound_s:.3f} | {seen} | {bound_s / run_s:.2f} |")


def _task_encounters(law: str, runs: int = 32) -> list:
    """(encounter, scenario as its UAV flies it, planar roll-in, (bank, load roll-in)) of each
    obstacle's closest UAV in one ensemble task of paper_b (``ensemble_throughput``'s)."""
    from uavform.analyses.escape_bound import encounter_roll_ins
    from uavform.config.study import load_study
    from uavform.sim import batch, metrics

    study_file = ROOT / "scenarios" / "paper_b.yaml"
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "study.yaml"
        path.write_text(yaml.safe_dump({"name": "escape_task", "base": str(study_file), "levels": ["point-mass"],
                                        "seeds": [1, 2], "overrides": {"law": {"name": law}},
                                        "samples": {"count": max(1, runs // 2), "seed": 3, "position_sigma_m": 20.0,
                                                    "speed_sigma_mps": 2.0}}))
        specs = load_study(path).runs
    found = []

    def gather(result, per_obs):  # the encounters _escape_bounds would bound, and no bound
        sc, index = result.scenario, result.scenario.uav_index()
        for o in per_obs:
            o.update(escape_bound_clearance_m=None, escape_bound_manoeuvre=None,
                     escape_bound_planar_clearance_m=None, escape_bound_first_sight_s=None)
            if o["uav"] is None:
                continue
            i = index[o["uav"]]
            seen = escape.first_sight(result.history, sc, i, o["obstacle"] - 1)
            if seen is not None:
                rolls = encounter_roll_ins(sc, result.level, i)
                found.append((seen, sc.as_flown_by(i), rolls[0], rolls[1]))

    bounds = metrics._escape_bounds
    metrics._escape_bounds = gather  # this process only, restored below
    try:
        batch.run_chunk(specs)
    finally:
        metrics._escape_bounds = bounds
    return found


def _same(a, b) -> bool:
    return all(x == y or (isinstance(x, float) and math.isnan(x) and math.isnan(y))
               for x, y in zip(dataclasses.astuple(a), dataclasses.astuple(b)))


def task_figures(law: str) -> dict:
    found = _task_encounters(law)
    n = len(found)
    one_s, alone = least(lambda: [escape.bound_for_3d(e, sc, r3[0], load_roll_in_s=r3[1]) for e, sc, _, r3 in found],
                         before=_forget)
    planar_s, _ = least(lambda: [escape.bound_for(e, sc, rp) for e, sc, rp, _ in found])
    out = {"scenario": "paper_b", "level": "point-mass", "law": law, "encounters": n,
           "ms_per_3d_bound_one_at_a_time": round(one_s * 1000 / n, 1),
           "ms_per_planar_bound": round(planar_s * 1000 / n, 2)}
    if hasattr(escape, "bound_for_3d_many"):
        items = [(e, sc, r3[0], r3[1]) for e, sc, _, r3 in found]
        many_s, together = least(lambda: escape.bound_for_3d_many(items), before=_forget)
        out.update(ms_per_3d_bound_in_one_batch=round(many_s * 1000 / n, 1),
                   batch_equals_one_at_a_time=all(_same(a, b) for a, b in zip(alone, together)))
    out["load"] = " ".join(f"{x:.2f}" for x in os.getloadavg())
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", metavar="LAW", default=None,
                    help="the encounters of one paper_b ensemble task: CPU per bound, one at a time and batched")
    args = ap.parse_args()
    if args.task:
        print(json.dumps(task_figures(args.task)))
        return
    runs_table()


if __name__ == "__main__":
    main()
