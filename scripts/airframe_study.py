"""The fidelity gap per airframe (issue 28, section 5): the paper's law and limit_aware on
scenarios A and B, each scaled to the airframe's speeds, at every level, on uav20, uav7,
aerosonde and c172x; with the airframe properties that may explain the gap.

    UAVFORM_CACHE_DIR=/tmp/uavform-study python scripts/airframe_study.py --out reports/airframe_study.md

The whole report is written by this script (nothing in it is edited by hand): run it again
after any change to an airframe, its autopilot or a law. Lengths are divided by s^2 (the
scaling's length factor) so that the airframes compare on the paper's scale. The gap is the
6-DOF's value minus the point mass's.
"""

from __future__ import annotations

import argparse
import itertools
import math
import re
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
AIRFRAMES = {  # airframe -> (scenario A, scenario B, s); each pair scaled by the same s
    "uav20": ("paper_a.yaml", "paper_b.yaml", 1.0),
    "uav7": ("paper_a_uav7.yaml", "paper_b_uav7.yaml", 0.6),
    "aerosonde": ("paper_a_aerosonde.yaml", "paper_b_aerosonde.yaml", 0.4),
    "c172x": ("paper_a_c172x.yaml", "paper_b_c172x.yaml", 0.85),
}
LAWS = ("wang_xin_2013", "limit_aware")
LEVELS = ("double-integrator", "point-mass", "jsbsim")
RHO_KGM3 = 1.225        # sea level, for the stall speed and the wing's load factor (the scenarios' rho)
G_MPS2 = 9.81
BANK_STEP_DEG = 60.0    # the autopilot-test's bank step 0 -> 60 deg
N_STEP_G = 1.5          # and its load-factor step 1 -> 1.5 g
STRONG_RHO = 0.8        # a rank correlation this large over four airframes: 1 in 3 by chance
# m (over s^2): a point-mass final formation error above four times the uav20's on A (2.5 m)
# is a formation the law did not hold at the level the gap is measured from
UNHELD_FORMATION_M = 10.0
# the properties the issue names (and the measured ones beside them), as the analysis ranks them
PROPERTY_COLUMNS = (
    ("wing_loading_npm2", "wing loading"), ("stall_mps", "lowest level trim"), ("roll_tau_s", "roll τ"),
    ("thrust_to_weight", "T/W"), ("n_wing_slow", "n the wing gives at the slowest UAV's speed"),
    ("t90_n_s", "n-step t90"), ("t90_bank_s", "bank-step t90"), ("t90_thrust_s", "thrust-step t90"),
)


def lowest_level_trim(folder: Path, v_ok: float, tol: float = 0.05) -> float:
    """The lowest speed [m/s] the airframe in ``folder`` trims in level flight at 80 m, by bisection from
    ``v_ok`` down to 3 m/s: its stall, or where its elevator runs out first."""
    from uavform.errors import TrimError
    from uavform.plants.jsbsim.airframe import trim_condition

    ok, bad = v_ok, 3.0
    while ok - bad > tol:
        mid = 0.5 * (ok + bad)
        try:
            trim_condition(mid, airframe=folder)
            ok = mid
        except TrimError:
            bad = mid
    return ok


def autopilot_t90s(name: str, speed: float) -> dict:
    """Rise times to 90 % [s] of the autopilot-test's steps at ``speed`` (``uavform
    autopilot-test --airframe NAME`` flies the same cases at each design speed): n 1 -> 1.5 g,
    bank 0 -> 60 deg, thrust 32 -> 80 % of the motor's maximum."""
    from uavform.plants.jsbsim import step_response as sr

    t0, t1 = sr.thrust_step(sr.thrust_max(name))
    cases = {"t90_n_s": sr.Case("ng", speed, 1.0, N_STEP_G), "t90_bank_s": sr.Case("bank", speed, 0.0, BANK_STEP_DEG),
             "t90_thrust_s": sr.Case("thrust", speed, t0, t1)}
    return {key: sr.step_metrics(case, sr.fly(case, airframe=name))["rise_time_s"] for key, case in cases.items()}


def properties(name: str) -> dict:
    """Mass, wing loading, lowest level trim, roll time constant at the reference speed,
    thrust-to-weight, n limit, the stall protection's C_L and the n it lets the wing give at the
    slowest UAV's speed, and the autopilot's step t90s at the reference speed."""
    from uavform.airframes import design, foreign
    from uavform.airframes.polar import fit_polar
    from uavform.plants.jsbsim.properties import declared_envelope

    folder = foreign.resolve_folder(name)
    fit = fit_polar(folder)
    env = declared_envelope(folder)
    info = foreign.stamp(folder)
    if info is not None:
        v_ref = info["reference_speed_mps"]
    else:
        from uavform.airframes.params import PARAMETER_FILE, load_params
        v_ref = load_params(folder / PARAMETER_FILE).envelope.reference_speed_mps
    lin = design.linearise(foreign._design_namespace(0.0), v_ref, folder)
    w = fit.mass_kg * G_MPS2
    # the stall protection's C_L (the autopilot's ap/ng-lift-max), and the load factor it lets the
    # wing give at the scenario's slowest UAV speed
    ap_file = next(p for p in (folder / "Systems").glob("*.xml") if "ap/ng-lift-max" in p.read_text())
    cl_prot = float(re.search(r'name="ap/ng-lift-max">.*?<value>([-+\d.eE]+)</value>', ap_file.read_text(), re.S).group(1))
    scenario_a = yaml.safe_load((ROOT / "scenarios" / AIRFRAMES[name][0]).read_text())
    v_slow = min(u["speed_mps"] for u in scenario_a["uavs"])
    return {"mass_kg": fit.mass_kg, "wing_loading_npm2": w / fit.wing_area_m2, "v_ref_mps": v_ref,
            "stall_mps": lowest_level_trim(folder, v_ref), "roll_tau_s": -1.0 / lin.a_lat[1, 1],
            "thrust_to_weight": env.thrust_max_n / w, "n_max": env.n_g_max, "n_flown": scenario_a["limits"]["n_g_max"],
            "cl_protected": cl_prot, "v_slow_mps": v_slow,
            "n_wing_slow": 0.5 * RHO_KGM3 * v_slow**2 * fit.wing_area_m2 * cl_prot / w, **autopilot_t90s(name, v_ref)}


def law_params(law: str, s: float) -> dict:
    """The params a law flies on an airframe scaled by ``s``: limit_aware's speed band (its
    defaults are the uav20's, 35-80 m/s) scaled by s as the scenario's speeds are, so that it
    holds each airframe inside its own speeds (at the uav20's band the uav7 and the aerosonde
    could not fly their references); the paper's law has no params."""
    if law != "limit_aware":
        return {}
    from uavform.laws.limit_aware import LimitAwareParams

    fields = LimitAwareParams.model_fields
    return {key: round(fields[key].default * s, 3) for key in ("speed_floor_mps", "speed_ceiling_mps")}


def fly(name: str, scenario: str, law: str, level: str) -> dict:
    from uavform.api import simulate
    from uavform.setup import load_scenario

    data = yaml.safe_load((ROOT / "scenarios" / scenario).read_text())
    data["law"] = {"name": law, "params": law_params(law, AIRFRAMES[name][2])}
    path = Path(tempfile.mkdtemp(prefix="airframe_study_")) / f"{name}_{Path(scenario).stem}_{law}.yaml"
    path.write_text(yaml.safe_dump(data))
    run = simulate(load_scenario(path), level=level)
    m = run.metrics
    return {"status": run.status, "end_s": run.end_time_s, "duration_s": data["timing"]["duration_s"],
            "law": m.get("law"), "reference_mps": float(np.linalg.norm(data["reference"]["velocity_mps"])),
            "min_sep": m.get("min_separation_m"), "min_obst": m.get("min_obstacle_distance_m"),
            "form": m.get("formation_error_final_m"), "track": m.get("tracking_error_final_m"),
            # the largest fraction of ticks any UAV spent with any command on its limit
            "sat": max((max(c.values()) for c in (m.get("saturation_fraction") or {}).values()), default=None)}


def _f(x, s2=1.0, digits=1):
    return "–" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x / s2:.{digits}f}"


def ranks(values: list[float]) -> np.ndarray:
    """Ranks 1..n, ties sharing their mean rank."""
    v = np.asarray(values, dtype=float)
    order = np.argsort(v, kind="stable")
    r = np.empty(len(v))
    r[order] = np.arange(1, len(v) + 1)
    for x in set(v.tolist()):
        tie = v == x
        r[tie] = r[tie].mean()
    return r


def spearman(a: list[float], b: list[float]) -> float:
    """Spearman's rank correlation of two equally long lists (NaN when either is constant)."""
    ra, rb = ranks(a), ranks(b)
    if ra.std() == 0 or rb.std() == 0:
        return math.nan
    return float(np.corrcoef(ra, rb)[0, 1])


def chance_of_at_least(rho: float, n: int) -> float:
    """The probability that n points in random order have |Spearman rho| >= |rho| (exact, by
    enumerating the n! orders): how often a property would rank with a gap by chance."""
    base = list(range(n))
    hits = total = 0
    for perm in itertools.permutations(base):
        total += 1
        hits += abs(spearman(base, list(perm))) >= abs(rho) - 1e-12
    return hits / total


def law_params_lines(results: dict) -> list[str]:
    """The params each law flew (:func:`law_params`), and where a speed floor it holds is above
    the scenario's reference speed, so it cannot track it."""
    out = ["Law params flown (as the runs record them; limit_aware's speed band is its default, the uav20's, "
           "scaled by s as the scenario's speeds are): "]
    seen, floors = {}, []
    for (name, scenario, law, level), r in results.items():
        params = (r["law"] or {}).get("params", {})
        seen.setdefault(law, set()).add(", ".join(f"{k} = {v}" for k, v in sorted(params.items())) or "none")
        floor = params.get("speed_floor_mps")
        if level == "jsbsim" and floor is not None and floor > r["reference_mps"]:
            floors.append(f"{name} {Path(scenario).stem} ({floor:g} m/s against {r['reference_mps']:g} m/s)")
    out[0] += "; ".join(f"`{law}`: {' | '.join(sorted(v))}" for law, v in seen.items()) + "."
    if floors:
        out[0] += (" A speed floor above the scenario's reference speed holds every UAV faster than the reference "
                   "it is to track, at every level: " + "; ".join(floors) + ".")
    return out + [""]


def gap_rows(results: dict) -> list[dict]:
    """Per airframe, scenario and law: the 6-DOF minus point-mass gaps (lengths / s^2)."""
    out = []
    for name, (a, b, s) in AIRFRAMES.items():
        for label, scenario in (("A", a), ("B", b)):
            for law in LAWS:
                pm, js = results[name, scenario, law, "point-mass"], results[name, scenario, law, "jsbsim"]
                d_sep = None if None in (pm["min_sep"], js["min_sep"]) else (js["min_sep"] - pm["min_sep"]) / s**2
                d_form = None if None in (pm["form"], js["form"]) else (js["form"] - pm["form"]) / s**2
                out.append({"airframe": name, "scenario": scenario, "case": f"{label}, {law}", "d_sep": d_sep,
                            "d_form": d_form, "pm": pm, "js": js})
    return out


def analysis(props: dict, gaps: list[dict]) -> list[str]:
    """Which properties rank the airframes as the gap does, said with what four points allow."""
    names = list(AIRFRAMES)
    n = len(names)
    lines = ["## Which properties rank the airframes as the gap does", "",
             f"Per case (scenario, law): Spearman's rank correlation, across the {n} airframes, of the size of the gap "
             "|Δ final formation error| / s² with each property. With "
             f"{n} airframes the ranks are all there is: |ρ| = 1 (the same order) arises by chance with probability "
             f"{chance_of_at_least(1.0, n):.3f} and |ρ| ≥ {STRONG_RHO:g} with {chance_of_at_least(STRONG_RHO, n):.3f} "
             f"(exact, over the {math.factorial(n)} orders), so one case's ρ says little, and a property that "
             "ranks the airframes as the gap does in every case is evidence only if the properties do not rank "
             "them alike themselves (next table).", ""]
    header = ["case"] + [label for _, label in PROPERTY_COLUMNS]
    table = []
    agree = {key: 0 for key, _ in PROPERTY_COLUMNS}
    cases = sorted({g["case"] for g in gaps})
    for case in cases:
        rows = {g["airframe"]: g for g in gaps if g["case"] == case}
        size = [abs(rows[a]["d_form"]) if rows[a]["d_form"] is not None else math.nan for a in names]
        if any(math.isnan(x) for x in size):
            table.append([case] + ["–"] * len(PROPERTY_COLUMNS))
            continue
        cells = []
        for key, _ in PROPERTY_COLUMNS:
            rho = spearman([props[a][key] for a in names], size)
            agree[key] += 0 if math.isnan(rho) else abs(rho) >= STRONG_RHO - 1e-9
            cells.append("–" if math.isnan(rho) else f"{rho:+.2f}")
        table.append([case] + cells)
    lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in table]
    order = {a: i + 1 for i, a in enumerate(sorted(names, key=lambda a: props[a]["wing_loading_npm2"]))}
    lines += ["", "How the properties rank the airframes against each other (Spearman ρ across the "
              f"{n} airframes; ±1: the same order, so the gap cannot tell the two apart):", ""]
    keys = [k for k, _ in PROPERTY_COLUMNS]
    labels = dict(PROPERTY_COLUMNS)
    lines += ["| | " + " | ".join(labels[k] for k in keys) + " |", "|" + "---|" * (len(keys) + 1)]
    alike = []
    for i, k in enumerate(keys):
        cells = []
        for j, k2 in enumerate(keys):
            rho = spearman([props[a][k] for a in names], [props[a][k2] for a in names])
            cells.append("–" if math.isnan(rho) else f"{rho:+.2f}")
            if j > i and not math.isnan(rho) and abs(rho) >= 1.0 - 1e-9:
                alike.append(f"{labels[k]} and {labels[k2]}")
        lines.append(f"| {labels[k]} | " + " | ".join(cells) + " |")
    best = max(agree.values())
    leaders = [labels[k] for k in keys if agree[k] == best]
    unheld = [f"{g['airframe']} {g['case']} ({g['pm']['form'] / AIRFRAMES[g['airframe']][2] ** 2:.1f} m)" for g in gaps
              if g["pm"]["status"] == "ok" and g["pm"]["form"] is not None
              and g["pm"]["form"] / AIRFRAMES[g["airframe"]][2] ** 2 > UNHELD_FORMATION_M]
    early = [f"{g['airframe']} {g['case']} ({g['js']['status']} at {g['js']['end_s']:.1f} s)" for g in gaps
             if g["js"]["status"] != "ok" and g["pm"]["status"] == "ok"]
    both = [f"{g['airframe']} {g['case']} ({g['pm']['status']} at {g['pm']['end_s']:.1f} / {g['js']['end_s']:.1f} s)"
            for g in gaps if g["js"]["status"] != "ok" and g["pm"]["status"] != "ok"]
    sat = {a: results_sat for a, results_sat in ((g["airframe"], g["pm"]["sat"]) for g in gaps
                                                  if g["case"] == "A, wang_xin_2013")}
    tw = [props[a]["thrust_to_weight"] for a in names]
    rho_sat = spearman(tw, [sat[a] for a in names])
    # the pairs whose saturation is not in the inverse order of their T/W
    swapped = [f"{a} and {b}" for (i, a), (j, b) in itertools.combinations(enumerate(names), 2)
               if (tw[i] - tw[j]) * (sat[a] - sat[b]) > 0]
    lines += ["", "What this shows, and what it cannot:", "",
              "* 6-DOF runs that ended early where the point mass flew the whole duration: "
              + ("; ".join(early) if early else "none") + "; both levels ended early: " + ("; ".join(both) if both else "none")
              + ";",
              f"* cases whose point mass did not hold the formation (final formation error / s² above "
              f"{UNHELD_FORMATION_M:g} m, four times the uav20's on A): " + ("; ".join(unheld) if unheld else "none")
              + ": their gap is the difference between two flights that did not form;",
              "* the paper's law's largest saturated fraction at the point mass on A ("
              + ", ".join(f"{a} {sat[a]:.3f}" for a in names) + f") against T/W: ρ = {rho_sat:+.2f} ("
              + (f"out of the inverse order: {'; '.join(swapped)}" if swapped else "exactly the inverse order")
              + "). The scaled scenario asks every airframe for the same accelerations at corresponding times, so "
              "where the thrust over the weight is low the command is on a limit already at the point mass;",
              "* the cases' |Δ| include the flights above that did not form or ended early, so the ranks above mix "
              "fidelity gaps with failures at both levels;",
              f"* ranking the airframes by wing loading gives {', '.join(f'{a} {order[a]}' for a in names)} "
              "(1 the lightest loaded);",
              f"* the properties that rank them as the gap does (|ρ| ≥ {STRONG_RHO:g}) in the most cases, {best} of "
              f"{len(cases)}: {', '.join(leaders)};",
              "* properties in the same order across these airframes (|ρ| = 1), which these runs cannot tell apart: "
              + ("; ".join(alike) if alike else "none") + ";",
              f"* {n} airframes are few points: no property is singled out by a rank correlation alone. What separates "
              "them is read from the runs themselves (the saturated fractions, the 6-DOF statuses and the gap tables "
              "above), and from a property changed on one airframe with the rest held (the roll-inertia sweep of "
              "`uavform roll-agility`, the load-factor and drag bounds of `scenarios/studies/limits_b.yaml`), not from "
              "this table."]
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "reports" / "airframe_study.md")
    args = ap.parse_args(argv)
    started = time.perf_counter()
    props = {name: properties(name) for name in AIRFRAMES}
    shown = args.out.resolve().relative_to(ROOT) if args.out.resolve().is_relative_to(ROOT) else args.out
    scales = ", ".join(f"{name} {s:g}" for name, (_, _, s) in AIRFRAMES.items())
    lines = [f"# The fidelity gap per airframe: {', '.join(AIRFRAMES)}", "",
             f"Reproduce: `UAVFORM_CACHE_DIR=/tmp/uavform-study python scripts/airframe_study.py --out {shown}` "
             f"(the whole report; seed 1, the scenarios' own; lengths / s², s the scaling factor: {scales}). "
             "Scenarios: " + "; ".join(f"{name} `scenarios/{a}`, `scenarios/{b}`" for name, (a, b, _) in AIRFRAMES.items())
             + ".", "",
             "## The airframes", "",
             "Mass and wing area from the airframe's files, T/W its declared maximum thrust over its weight; lowest "
             f"level trim: the slowest speed it trims level at 80 m (bisection to 0.05 m/s; its stall, or where its "
             f"elevator runs out first); roll τ: the roll-subsidence time constant −1/L_p of its linearisation at "
             f"V_ref; n limit: the structural one it declares / the one the scenarios fly; the t90s: rise to 90 % of "
             f"the autopilot-test's steps at V_ref (n 1 → {N_STEP_G:g} g, bank 0 → {BANK_STEP_DEG:g}°, thrust 32 → 80 % "
             "of the maximum; `uavform autopilot-test --airframe NAME` at each design speed); the wing's n: the load "
             f"factor the stall protection's C_L gives at the slowest UAV's speed (ρ = {RHO_KGM3:g} kg/m³).", "",
             "| airframe | mass kg | wing loading N/m² | lowest level trim m/s | roll τ at V_ref s | V_ref m/s | T/W | "
             "n limit g (declared / flown) | t90 n / bank / thrust s | stall-protection C_L | "
             "n the wing gives at the slowest UAV's speed |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, p in props.items():
        lines.append(f"| {name} | {p['mass_kg']:.1f} | {p['wing_loading_npm2']:.0f} | {p['stall_mps']:.1f} | "
                     f"{p['roll_tau_s']:.3f} | {p['v_ref_mps']:g} | {p['thrust_to_weight']:.2f} | "
                     f"{p['n_max']:.2f} / {p['n_flown']:g} | {_f(p['t90_n_s'], 1, 2)} / {_f(p['t90_bank_s'], 1, 2)} / "
                     f"{_f(p['t90_thrust_s'], 1, 2)} | {p['cl_protected']:.3f} | {p['n_wing_slow']:.2f} at "
                     f"{p['v_slow_mps']:g} m/s |")
    print(f"airframe table: {time.perf_counter() - started:.0f} s", file=sys.stderr)
    lines += ["", "A t90 shown as – was not reached within the step's measured span (`uavform autopilot-test`).", "",
              "## Runs", "",
              "| airframe | scenario | law | level | status (end s) | min separation / s² m | min obstacle distance / s² m | "
              "final formation error / s² m | final tracking error / s² m | largest saturated fraction |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    results = {}
    for name, (a, b, s) in AIRFRAMES.items():
        s2 = s * s
        for scenario in (a, b):
            for law in LAWS:
                for level in LEVELS:
                    r = results[name, scenario, law, level] = fly(name, scenario, law, level)
                    status = r["status"] if r["status"] == "ok" else f"{r['status']} ({r['end_s']:.1f})"
                    lines.append(f"| {name} | {Path(scenario).stem} | {law} | {level} | {status} | {_f(r['min_sep'], s2)} | "
                                 f"{_f(r['min_obst'], s2)} | {_f(r['form'], s2)} | {_f(r['track'], s2)} | "
                                 f"{_f(r['sat'], 1.0, 3)} |")
                    print(name, scenario, law, level, status, f"{time.perf_counter() - started:.0f} s", file=sys.stderr)
    gaps = gap_rows(results)
    lines += [""] + law_params_lines(results)
    lines += ["", "A run that ended early (collision, stall, ...) has its values at its end: a gap with such a run is "
              "a gap between a flight and its interruption.", "",
              "## The gap: 6-DOF minus point mass (lengths / s²)", "",
              "| airframe | scenario | law | Δ min separation m | Δ final formation error m | point-mass status | 6-DOF status |",
              "|---|---|---|---|---|---|---|"]
    for g in gaps:
        def st(r):
            return r["status"] if r["status"] == "ok" else f"{r['status']} at {r['end_s']:.1f} s"
        lines.append(f"| {g['airframe']} | {Path(g['scenario']).stem} | {g['case'].split(', ')[1]} | "
                     f"{_f(g['d_sep'], 1, 2)} | {_f(g['d_form'], 1, 2)} | {st(g['pm'])} | {st(g['js'])} |")
    lines += [""] + analysis(props, gaps)
    args.out.write_text("\n".join(lines) + "\n")
    print(f"{args.out}: {len(results)} runs, {time.perf_counter() - started:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
