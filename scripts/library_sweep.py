"""Every aircraft of JSBSim's library through the foreign-aircraft pipeline: its engines,
whether it trims level, whether the testbed generates and designs it (else the reason it
is refused), and how paper_a scaled to it flies at the jsbsim level with the paper's law
(wang_xin_2013) and with limit_aware.

    UAVFORM_CACHE_DIR=/tmp/uavform-sweep python scripts/library_sweep.py \
        --duration 10 --out reports/library_aircraft.md

--duration shortens every flight (default: the scaled scenario's own); --only NAME ... limits
the aircraft; --n-g-min G sets the scaled scenario's minimum load factor (default: the
paper's, capped at the aircraft's declared envelope). One aircraft's failure never stops the
sweep: it is a row.
"""

from __future__ import annotations

import argparse
import tempfile
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
LAWS = ("wang_xin_2013", "limit_aware")


def _engines(name: str) -> int | None:
    from uavform.airframes import foreign

    try:
        return len(list(ET.parse(foreign.library_root() / "aircraft" / name / f"{name}.xml").getroot().iter("engine")))
    except (OSError, ET.ParseError):
        return None


def _fly(name: str, folder: Path, duration: float | None, law: str, n_g_min: float | None = None) -> str:
    from uavform.airframes.foreign import stamp
    from uavform.airframes.scaling import scale_factor, scaled_scenario
    from uavform.api import simulate
    from uavform.config.scenario import load_scenario as load_data
    from uavform.plants.jsbsim.properties import declared_envelope
    from uavform.setup import check

    info = stamp(folder)
    base = yaml.safe_load((ROOT / "scenarios" / "paper_a.yaml").read_text())
    data = scaled_scenario(base, scale_factor(info["design_speeds_mps"][0], info["speed_max_mps"]), name,
                           declared_envelope(folder))
    data["law"] = {"name": law}
    if duration is not None:
        data["timing"]["duration_s"] = duration
    if n_g_min is not None:
        data["limits"]["n_g_min"] = n_g_min
    path = Path(tempfile.mkdtemp(prefix="library_sweep_")) / f"{name}_{law}.yaml"
    path.write_text(yaml.safe_dump(data))
    sc = load_data(path)
    check(sc, path)
    run = simulate(sc, level="jsbsim")
    return "ok" if run.status == "ok" else f"{run.status} at {run.end_time_s:.1f} s ({run.status_reason})"


def row(name: str, duration: float | None, n_g_min: float | None = None) -> dict:
    from uavform.airframes import foreign

    out = {"aircraft": name, "engines": _engines(name), "trims": "", "verdict": "", "why": "", "flights": {}}
    try:
        folder = foreign.materialize(name)
    except Exception as exc:  # noqa: BLE001 (every refusal is a row, whatever raised it)
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        out.update(verdict="refused", why=reason.removeprefix(f"{name}: "))
        out["trims"] = "no" if "trims in level flight at no speed" in reason else "?"
        return out
    info = foreign.stamp(folder)
    out["trims"] = f"{info['speed_min_mps']:g}-{info['speed_max_mps']:g} m/s"
    out["mass_kg"] = info["mass_kg"]
    out["design"] = info["design_speeds_mps"]
    from uavform.errors import InputError

    for law in LAWS:
        try:
            out["flights"][law] = _fly(name, folder, duration, law, n_g_min)
        except InputError as exc:   # the scaled scenario is refused at load: so is the aircraft, for paper_a
            out.update(verdict="refused", why=f"paper_a scaled to it is refused at load: field '{exc.field}': "
                                              f"{exc.expected}")
            out["flights"] = {}
            return out
        except Exception as exc:  # noqa: BLE001
            out["flights"][law] = f"error: {str(exc).splitlines()[0][:200]}"
    ok = [law for law, v in out["flights"].items() if v == "ok"]
    out["verdict"] = ("flies with both laws" if len(ok) == len(LAWS) else
                      f"flies with {', '.join(ok)}; the other ends early" if ok else "ends early with both laws")
    return out


def markdown(rows: list[dict], command: str) -> str:
    lines = ["# JSBSim's aircraft library through the foreign-aircraft pipeline", "",
             f"Reproduce: `{command}`", "",
             "Each aircraft: its engines, its level-trim speed range at 80 m (the sweep of "
             "`src/uavform/airframes/foreign.py`), and paper_a scaled to it (`src/uavform/airframes/scaling.py`) "
             "flown at the jsbsim level with the paper's law and with limit_aware; or the reason it is refused "
             "at load.", "",
             "| aircraft | engines | trims level | mass kg | design speeds m/s | verdict | paper's law | limit_aware | why refused |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        fl = r["flights"]
        lines.append(f"| {r['aircraft']} | {r['engines'] if r['engines'] is not None else '?'} | {r['trims']} | "
                     f"{r.get('mass_kg', float('nan')):.0f} | {'/'.join(f'{v:g}' for v in r.get('design', []))} | "
                     f"{r['verdict']} | {fl.get('wang_xin_2013', '')} | {fl.get('limit_aware', '')} | "
                     f"{r['why'].replace('|', '/')} |")
    counts = {}
    for r in rows:
        counts[r["verdict"]] = counts.get(r["verdict"], 0) + 1
    lines += ["", "Totals: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())), ""]
    return "\n".join(lines)


def main(argv=None) -> int:
    from uavform.airframes import foreign

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=None)
    ap.add_argument("--only", nargs="*", default=None)
    ap.add_argument("--n-g-min", type=float, default=None)
    ap.add_argument("--out", type=Path, default=ROOT / "reports" / "library_aircraft.md")
    args = ap.parse_args(argv)
    names = args.only or foreign.library_aircraft()
    rows = []
    for name in names:
        t0 = time.time()
        rows.append(row(name, args.duration, args.n_g_min))
        print(f"{name}: {rows[-1]['verdict']} {rows[-1]['why'][:100]} ({time.time() - t0:.0f} s)", file=sys.stderr)
        args.out.write_text(markdown(rows, "python scripts/library_sweep.py " + " ".join(argv or sys.argv[1:])))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
