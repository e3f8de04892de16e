"""Write a paper scenario scaled to an airframe's speeds (src/uavform/airframes/scaling.py).

    python scripts/scale_scenario.py scenarios/paper_a.yaml c172x scenarios/paper_a_c172x.yaml
    python scripts/scale_scenario.py scenarios/paper_b.yaml aerosonde scenarios/paper_b_aerosonde.yaml \
        --s 0.4 --guidance-rate-hz 40

s is the rule's (the airframe's lowest design speed over the uav20's 40 m/s, lowered where the
paper's fastest UAV would fly above 0.95 of its top level speed), from the airframe's trimmed
sweep for a foreign aircraft and from its airframe.yaml envelope for a shipped one. ``--s`` takes
a smaller one (to pair a scenario with one already scaled so); a larger one is refused, since
the fastest UAV would then fly beyond what the rule allows. ``--guidance-rate-hz`` sets the
guidance rate (and one integration step per tick) where the guidance step is scaled as a time
too (the aerosonde: scenarios/paper_a_aerosonde.yaml says why).
"""

import argparse
import sys
from pathlib import Path

import yaml

from uavform.airframes.foreign import resolve_folder, stamp
from uavform.airframes.scaling import scale_factor, scaled_scenario
from uavform.plants.jsbsim.properties import declared_envelope


def speeds(folder: Path) -> tuple[float, float | None]:
    """(lowest design speed, top level speed) of the airframe in ``folder`` [m/s]: its trimmed
    sweep's (a foreign aircraft) or its airframe.yaml envelope's (a shipped one)."""
    info = stamp(folder)
    if info is not None:
        return info["design_speeds_mps"][0], info["speed_max_mps"]
    from uavform.airframes.params import PARAMETER_FILE, load_params

    if (folder / PARAMETER_FILE).is_file():
        env = load_params(folder / PARAMETER_FILE).envelope
        return env.design_speeds_mps[0], env.speed_max_mps
    return 40.0, None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("base")
    ap.add_argument("airframe")
    ap.add_argument("out")
    ap.add_argument("--s", type=float, default=None, help="a scale factor below the rule's")
    ap.add_argument("--guidance-rate-hz", type=float, default=None,
                    help="the guidance rate (one integration step per tick) in place of the base's")
    args = ap.parse_args(argv)
    folder = resolve_folder(args.airframe)
    lowest, top = speeds(folder)
    rule = scale_factor(lowest, top)
    s = rule if args.s is None else args.s
    if not 0 < s <= rule:
        print(f"{args.out}: --s {s:g}: expected 0 < s <= {rule:.4g} (the rule's for the {args.airframe})", file=sys.stderr)
        return 2
    data = scaled_scenario(yaml.safe_load(Path(args.base).read_text()), s, args.airframe, declared_envelope(folder))
    command = " ".join(["python scripts/scale_scenario.py", args.base, args.airframe, args.out]
                       + ([f"--s {args.s:g}"] if args.s is not None else [])
                       + ([f"--guidance-rate-hz {args.guidance_rate_hz:g}"] if args.guidance_rate_hz else []))
    why = (f"the {args.airframe}'s lowest design speed {lowest:g} m/s over the uav20's 40 m/s"
           + (f", capped so that the paper's 70 m/s becomes 0.95 of its top level speed {top:g} m/s"
              if top is not None and rule < lowest / 40.0 else ""))
    s_line = (f"s = {s:.4g}: {why}" if args.s is None
              else f"s = {s:.4g}, below the rule's {rule:.4g} ({why})")
    if args.guidance_rate_hz:
        rate = args.guidance_rate_hz
        data["timing"].update(guidance_rate_hz=rate, integration_step_s=float(f"{1.0 / rate:.6g}"))
    head = (f"# {Path(args.base).stem} scaled to the {args.airframe} (generated: {command}).\n# {s_line};\n"
            f"# speeds x s, lengths x s^2, times x s, law weights w_p x s^-1.5, w_v x s^-0.5, w_c x s^0.5, w_tp x 1/s "
            f"(docs/airframes.md, 'Scenarios scaled to an airframe');\n# limits capped at the airframe's declared "
            f"envelope (thrust, bank, n)"
            + (f"; the guidance at {args.guidance_rate_hz:g} Hz, its step scaled as a time too" if args.guidance_rate_hz
               else "") + ".\n")
    Path(args.out).write_text(head + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=110))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
