"""Write ``tests/data/vlm_reference.json``: the lifting-surface (vortex-lattice) derivatives of
the uav20 and uav7 at their reference speeds, alpha 2 deg, that ``tests/test_vlm.py`` checks
the geometry formulas against without the optional extra. Needs it; from the repository root:

    pip install -e '.[test,vlm]'
    python tests/vlm_reference.py

The VLM panels the geometry about the CG the formulas place, so the file is written again
whenever a formula that moves the neutral point (or the geometry) changes; the live test in
``tests/test_vlm.py`` fails while it is stale.
"""

from __future__ import annotations

import json
from pathlib import Path

from uavform.airframes import vlm
from uavform.airframes.params import PARAMETER_FILE, derive, load_params
from uavform.plants.jsbsim.airframe import aircraft_root

OUT = Path(__file__).resolve().parent / "data" / "vlm_reference.json"
AIRFRAMES = ("uav20", "uav7")
ALPHA_DEG = 2.0


def reference() -> dict:
    """Each airframe's compared derivatives as the VLM gives them (the fuselage terms added)."""
    import aerosandbox  # noqa: PLC0415 (the optional extra)

    out = {"command": "python tests/vlm_reference.py", "aerosandbox": aerosandbox.__version__,
           "alpha_deg": ALPHA_DEG, "airframes": {}}
    for name in AIRFRAMES:
        d = derive(load_params(aircraft_root() / "aircraft" / name / PARAMETER_FILE))
        speed = d.params.envelope.reference_speed_mps
        c = vlm.compare(d, speed, ALPHA_DEG)
        out["airframes"][name] = {"speed_mps": speed, "x_cg_m": d["x_cg"],
                                  "vlm": {label: theirs for label, _, theirs in c.rows}}
    return out


if __name__ == "__main__":
    OUT.write_text(json.dumps(reference(), indent=1) + "\n")
    print(OUT)
