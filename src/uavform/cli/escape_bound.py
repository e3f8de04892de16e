"""``uavform escape-bound``: the planar and the 3-D escape bound (``uavform.analyses.escape_bound``),

* of each obstacle encounter of a scenario flown at a level:
  ``uavform escape-bound SCENARIO [--model LEVEL] [--seed N] [--json]``;
* of one encounter given by its numbers, with the paper's limits or a scenario's:
  ``uavform escape-bound [SCENARIO] --speed V --offset D0 --range DS [--vertical-offset DH]
  [--altitude H] [--roll-in S] [--load-roll-in S] [--wind-along W] [--speed-floor V]
  [--horizontal] [--collision-distance R] [--uav ID] [--json]`` (``--uav``: in a mixed
  formation, the UAV whose airframe and limits bound it).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from uavform.cli.common import fly, seed, setup_of
from uavform.errors import UavformError
from uavform.levels import LEVELS

ENCOUNTER_OPTIONS = ("speed", "offset", "range")


def _number(kind: str):
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"a number (got {text!r})") from None
        if not math.isfinite(value) or (kind == "positive" and value <= 0) or (kind == "non-negative" and value < 0):
            raise argparse.ArgumentTypeError(f"a finite {kind} number (got {text})".replace(" any", ""))
        return value
    return parse


def configure_parser(p: argparse.ArgumentParser) -> None:
    """The options of ``uavform escape-bound``."""
    p.add_argument("scenario", type=Path, nargs="?", default=None,
                   help="scenario YAML file: flown for its encounters, or only its limits and airframe with --speed")
    p.add_argument("--model", choices=LEVELS, default="point-mass",
                   help="fidelity level the scenario is flown at, whose roll-in the bounds use (default point-mass)")
    p.add_argument("--seed", type=seed, default=None, help="random seed (default: the scenario's)")
    given = p.add_argument_group("one encounter by its numbers (all three of --speed, --offset, --range)")
    given.add_argument("--speed", type=_number("positive"), help="ground speed at first sight, m/s")
    given.add_argument("--offset", type=_number("any"), help="the object centre's lateral offset from the straight path, m")
    given.add_argument("--range", type=_number("positive"),
                       help="horizontal centre distance at first sight, m (the sensor range plus the object's radius)")
    given.add_argument("--vertical-offset", type=_number("any"), default=0.0,
                       help="the object centre's height above the UAV, m (default 0)")
    given.add_argument("--altitude", type=_number("non-negative"), default=math.inf,
                       help="the UAV's altitude above the ground, m (default: no ground)")
    given.add_argument("--roll-in", type=_number("non-negative"), default=0.0,
                       help="roll-in time of the lift (with --load-roll-in: of the bank), s (default 0: the idealized plants)")
    given.add_argument("--load-roll-in", type=_number("non-negative"), default=None,
                       help="roll-in time of the load factor for the 3-D bound, s (default: --roll-in for the lift as a whole)")
    given.add_argument("--wind-along", type=_number("any"), default=0.0, help="along-track wind, m/s (default 0)")
    given.add_argument("--speed-floor", type=_number("non-negative"), default=0.0,
                       help="the lowest speed the escape brakes to, m/s (default 0)")
    given.add_argument("--horizontal", action="store_true",
                       help="the object a vertical cylinder, the miss horizontal (default: a ball)")
    given.add_argument("--collision-distance", type=_number("non-negative"), default=None,
                       help="r + r_k, m: print the clearance beyond it too")
    given.add_argument("--uav", type=int, default=None,
                       help="in a mixed formation: the UAV id whose airframe and limits bound the encounter")
    p.add_argument("--json", action="store_true", help="print the result as JSON")


def run_command(args: argparse.Namespace) -> int:
    """Compute and print the bounds; the exit code."""
    from uavform.analyses import escape_bound  # noqa: PLC0415 (start-up time: numpy, the bound's numerics)

    given = [name for name in ENCOUNTER_OPTIONS if getattr(args, name) is not None]
    if given and len(given) < len(ENCOUNTER_OPTIONS):
        missing = ", ".join(f"--{n}" for n in ENCOUNTER_OPTIONS if n not in given)
        raise UavformError(f"escape-bound: one encounter needs --speed, --offset and --range (missing {missing})")
    if given:
        limits = airframe = None
        if args.scenario is not None:
            from uavform.plants.spec import airframe_constants  # noqa: PLC0415 (start-up time: with a scenario only)

            sc = _flown_by(setup_of(args, args.model).scenario, args)
            limits, airframe = sc.limits.to_control_limits(), airframe_constants(sc.airframe)
        result = escape_bound.bounds(args.speed, args.offset, args.range, args.vertical_offset, limits, airframe,
                                     args.roll_in, args.load_roll_in, args.wind_along, args.speed_floor,
                                     args.altitude, args.horizontal, args.collision_distance)
    elif args.scenario is None:
        raise UavformError("escape-bound: give a SCENARIO to fly, or one encounter by --speed, --offset and --range")
    else:
        setup = setup_of(args, args.model)
        result = escape_bound.encounter_bounds(fly(setup, args.model, setup.seed, quiet=True))
    print(json.dumps(result) if args.json else escape_bound.text(result), end="\n" if args.json else "")
    return 0


def _flown_by(sc, args):
    """The scenario as the UAV ``--uav`` flies it: in a mixed formation the UAVs' airframes and
    limits differ, so one of them must be named."""
    ids = [u.id for u in sc.uavs]
    if args.uav is not None and args.uav not in ids:
        raise UavformError(f"escape-bound: --uav {args.uav}: expected a UAV id of {args.scenario} "
                           f"({', '.join(map(str, ids))})")
    if not sc.mixed:
        return sc
    if args.uav is None:
        raise UavformError(f"escape-bound: {args.scenario} is a mixed formation: name the UAV whose airframe and "
                           f"limits bound the encounter with --uav ID ({', '.join(map(str, ids))})")
    return sc.as_flown_by(ids.index(args.uav))
