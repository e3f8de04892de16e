"""What ``limit_aware`` costs per run-tick at the point mass, flown alone and as one ensemble:
the first ``--runs`` runs of scenarios/studies/refine_paper_b.yaml (paper_b, dispersed, 140 s),
CPU time of the ensemble (``EnsembleSimulation.run``) against the first ``--alone`` of them
flown alone (``simulate``), and the share of the ensemble's CPU time in the escape
look-ahead (``LimitAware._rollouts``, timed around each call); then what a batch adds per
run, its metrics (``compute_metrics``), and of them the escape bounds of its encounters
(``sim.metrics._escape_bounds``, benchmarks/escape_bound_cost.py).

    python benchmarks/limit_aware_ensemble.py [--runs 64] [--alone 4] [--level point-mass]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from uavform.config.scenario import scenario_from_dict
from uavform.config.study import load_study
from uavform.laws.limit_aware import LimitAware
from uavform.setup import resolve
from uavform.sim.ensemble import EnsembleSimulation
from uavform.sim.loop import simulate
from uavform.sim import metrics

ROOT = Path(__file__).resolve().parents[1]


class _TimedLaw(LimitAware):
    """limit_aware with its look-ahead's CPU time summed (an instance's own attribute)."""

    lookahead_s = 0.0

    def _rollouts(self, *args):
        t0 = time.process_time()
        try:
            return super()._rollouts(*args)
        finally:
            self.lookahead_s += time.process_time() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=64)
    ap.add_argument("--alone", type=int, default=4)
    ap.add_argument("--level", default="point-mass", choices=["point-mass", "double-integrator"])
    args = ap.parse_args()
    runs = load_study(ROOT / "scenarios" / "studies" / "refine_paper_b.yaml").runs[: args.runs]
    setups = [resolve(scenario_from_dict(r.scenario, r.source), args.level, r.seed) for r in runs]
    ticks = setups[0].n_ticks
    duration = setups[0].scenario.timing.duration_s
    sim = EnsembleSimulation(setups).reset()
    law = sim.law
    timed = _TimedLaw(setups[0].law_context, law.params)
    sim.law = timed
    t0 = time.process_time()
    while not sim.done:
        sim.step()
    ensemble_s = time.process_time() - t0
    t0 = time.process_time()
    for s in setups[: args.alone]:
        simulate(s.scenario, args.level, s.seed, setup=s)
    alone_s = (time.process_time() - t0) / max(args.alone, 1)
    per = len(setups)
    print(f"limit_aware, paper_b dispersed, {args.level}, {duration:g} s, {ticks} ticks; CPU time")
    print("| flown | runs | CPU per run [s] | per run-tick [us] | run-seconds per CPU-second |")
    print("|---|---|---|---|---|")
    print(f"| alone | {args.alone} | {alone_s:.3f} | {1e6 * alone_s / ticks:.0f} | {duration / alone_s:.0f} |")
    print(f"| one ensemble | {per} | {ensemble_s / per:.3f} | {1e6 * ensemble_s / per / ticks:.1f} | "
          f"{duration * per / ensemble_s:.0f} |")
    print(f"escape look-ahead: {timed.lookahead_s:.2f} s of the ensemble's {ensemble_s:.2f} s "
          f"({100 * timed.lookahead_s / ensemble_s:.0f} %)")
    bounds = [0.0]
    plain = metrics._escape_bounds

    def timed_bounds(*a):
        t0 = time.process_time()
        try:
            return plain(*a)
        finally:
            bounds[0] += time.process_time() - t0

    metrics._escape_bounds = timed_bounds  # this process only: the benchmark's own timing
    t0 = time.process_time()
    for result in sim.results:
        metrics.compute_metrics(result)
    metrics_s = (time.process_time() - t0) / per
    metrics._escape_bounds = plain
    print(f"metrics per run: {metrics_s:.3f} s CPU, of which the escape bounds {bounds[0] / per:.3f} s; "
          f"flying and metrics per run {ensemble_s / per + metrics_s:.3f} s, the metrics "
          f"{100 * metrics_s / (ensemble_s / per + metrics_s):.0f} % of it")


if __name__ == "__main__":
    main()
