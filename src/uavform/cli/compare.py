"""``uavform compare SCENARIO``: the same scenario and seed at every fidelity level.

Writes DIR/<level>/ (one run folder per level, as ``uavform run`` writes it) and, beside
them, the comparison: overlays of the paper's figures, ``comparison.csv``, ``report.md`` and
the Tacview replay ``replay.acmi``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from uavform.plants import LEVELS
from uavform.cli.common import add_flight_options, scenario_and_seed


def configure_parser(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", type=Path, help="scenario YAML file")
    p.add_argument("--levels", nargs="+", choices=LEVELS, default=list(LEVELS),
                   help="fidelity levels to fly (default: all three)")
    add_flight_options(p, "runs/NAME-compare", "skip the per-run figures (the report keeps its own)")


def run_command(args) -> int:
    from uavform.reporting.acmi import write_compare_replay
    from uavform.sim.atomic import staged_folder
    from uavform.reporting.comparison import write_comparison
    from uavform.sim.record import write_run_files
    from uavform.sim.loop import simulate

    sc, seed = scenario_and_seed(args)
    out = args.out or Path("runs") / f"{sc.name}-compare"
    runs = {}
    with staged_folder(out, args.force) as staging:
        for level in args.levels:
            result = simulate(sc, level, seed)
            (staging / level).mkdir()
            metrics = write_run_files(result, staging / level, plots=not args.no_plots)
            runs[level] = (result.history, metrics)
            reason = f" ({metrics['status_reason']})" if metrics["status_reason"] else ""
            print(f"{sc.name} / {level}: {metrics['status']}{reason}; wall {metrics['wall_time_s']:.2f} s")
        write_comparison(sc, runs, staging)
        write_compare_replay(staging)  # replay.acmi: jsbsim with point-mass ghosts
    print(f"report: {out / 'report.md'}")
    return 0
