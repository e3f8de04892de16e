"""``uavform run SCENARIO --model LEVEL``: fly one scenario at one fidelity level."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..plants import LEVELS
from . import seed


def configure_parser(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", type=Path, help="scenario YAML file")
    p.add_argument("--model", choices=LEVELS, default="point-mass", help="fidelity level (default point-mass)")
    p.add_argument("--seed", type=seed, default=None, help="random seed (default: the scenario's)")
    p.add_argument("--out", type=Path, default=None, help="output folder (default runs/NAME-MODEL-seedN)")
    p.add_argument("--force", action="store_true", help="replace an existing output folder")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")


def run_command(args) -> int:
    from ..runio import write_run
    from ..scenario import load_scenario
    from ..simulation import simulate

    sc = load_scenario(args.scenario)
    seed = sc.seed if args.seed is None else args.seed
    out = args.out or Path("runs") / f"{sc.name}-{args.model}-seed{seed}"
    from ..atomic import prepare_output
    prepare_output(out, args.force)
    result = simulate(sc, args.model, seed)
    metrics = write_run(result, out, plots=not args.no_plots, force=args.force)
    status = metrics["status"] + (f" ({metrics['status_reason']})" if metrics["status_reason"] else "")
    print(f"{sc.name} / {args.model} / seed {seed}: {status}; end {metrics['end_time_s']:.2f} s; "
          f"wall {metrics['wall_time_s']:.2f} s -> {out}")
    return 0
