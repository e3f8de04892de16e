"""Write ``tests/data/uav20_baseline.json``: trims, modes and step responses of the uav20 as
the hand-written XML flew them, before the XML was generated from its parameter file.

Kept so that ``tests/test_airframe_build.py`` checks the generated model against the
airframe it replaced (run from the repository root: ``python tests/airframe_baseline.py``).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

from uavform.plants.jsbsim.airframe import trim_condition
from uavform.plants.jsbsim.step_response import Case, fly, step_metrics
from uavform.reporting.airframe_sheet import dynamic_modes

OUT = Path(__file__).resolve().parent / "data" / "uav20_baseline.json"
TRIMS = [(35.0, 0.0, 0.0), (55.0, 0.0, 0.0), (75.0, 0.0, 0.0), (55.0, 5.0, 0.0),
         (40.0, 0.0, 45.0), (70.0, 0.0, 60.0), (55.0, -5.0, 30.0)]
FIELDS = ("alpha_deg", "theta_deg", "beta_deg", "phi_deg", "elevator_deg", "aileron_deg",
          "rudder_deg", "throttle", "thrust_n", "drag_n", "lift_n", "turn_rate_dps")
CASES = [Case("ng", 55.0, 1.0, 1.5), Case("bank", 40.0, 0.0, 60.0, 3.0),
         Case("bank", 70.0, 60.0, -60.0, 3.0, trim_bank_deg=60.0), Case("thrust", 55.0, 40.0, 100.0, 3.0)]


def main() -> None:
    trims = []
    for v, g, b in TRIMS:
        r = dataclasses.asdict(trim_condition(v, gamma_deg=g, bank_deg=b))
        trims.append({"speed_mps": v, "gamma_deg": g, "bank_deg": b, **{k: r[k] for k in FIELDS}})
    modes = [{"speed_mps": v, "mode": m.name, "real": m.eigenvalue.real, "imag": m.eigenvalue.imag}
             for v in (40.0, 55.0, 70.0) for m in dynamic_modes(v)]
    steps = [{**dataclasses.asdict(c), **step_metrics(c, fly(c))} for c in CASES]
    OUT.write_text(json.dumps({"trims": trims, "modes": modes, "steps": steps}, indent=1) + "\n")
    print(OUT)


if __name__ == "__main__":
    main()
