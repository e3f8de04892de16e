"""The comparison report's Markdown: the status banner, the scenario, the metrics side by side,
the margins, the figures, the deviations, the audit and the numbers for a closing note.

Every missing value says why (:class:`uavform.textformat.Missing`): a formation that never
settled, a run that ended at t, a scenario without obstacles, a level that did not fly.
"""

from __future__ import annotations

import numpy as np

from uavform.reporting.comparison.data import AUDIT_CHANNELS, did_not_fly, where_to_look, why_missing
from uavform.reporting.drawing import obstacle_radii
from uavform.reporting.flags import FLAG_NOTE, flagged_status, min_speed_limit, ok_flags
from uavform.textformat import Missing, cell, coordinates as _vec, md_table
from uavform.laws import law_record
from uavform.plants.spec import ResolvedAirframe, airframe_constants

def _params_text(af) -> str:
    return "" if not af.params else " with " + ", ".join(f"{k} = {v}" for k, v in sorted(af.params.items()))


def airframe_constants_text(sc) -> str:
    """Which point-mass constants the guidance's inverse map uses, and how far they are from
    the 6-DOF airframe's own (its mass and area, its polar fitted to trims over its envelope)."""
    af = ResolvedAirframe(sc.airframe)
    own, used = af.own_constants, af.constants
    followed = sc.airframe.follows_airframe()
    source = ("all four follow the 6-DOF airframe" if len(followed) == 4 else
              "stated by the scenario" if not followed else
              f"{', '.join(followed)} follow the 6-DOF airframe, the rest stated by the scenario")
    diffs = []
    for name, label in (("mass_kg", "m"), ("wing_area_m2", "S"), ("cd0", "C_D0")):
        a, b = getattr(used, name), getattr(own, name)
        diffs.append(f"{label} {100 * (a / b - 1):+.2g} %")
    k_used, k_own = used.k_d * used.k_n**2, own.k_d
    diffs.append(f"k {100 * (k_used / k_own - 1):+.2g} %")
    return (f"Inverse-map constants m, S, C_D0, k_d: {source}; against the airframe's own (m = "
            f"{own.mass_kg:.4g} kg, S = {own.wing_area_m2:.4g} m², fitted C_D0 = {own.cd0:.5g}, "
            f"k = {own.k_d:.5g}): " + ", ".join(diffs) + ".")


def mixed_constants_text(sc) -> str:
    """A mixed formation's per-UAV point-mass constants (empty for one airframe): the inverse
    map and the point mass fly each UAV with its own."""
    if not sc.mixed:
        return ""
    rows = []
    for k, u in enumerate(sc.uavs):
        c = ResolvedAirframe(sc.uav_airframe(k)).constants
        rows.append(f"UAV {u.id} `{sc.uav_airframe(k).jsbsim}` m = {c.mass_kg:.4g} kg, S = {c.wing_area_m2:.4g} m², "
                    f"C_D0 = {c.cd0:.4g}, k_d = {c.k_d:.4g}")
    return ("\n- Mixed formation: the inverse map and the point mass fly each UAV with its own constants "
            "and limits (the UAV table): " + "; ".join(rows) + ". The scenario's airframe above is the rest's.")


def scenario_section(sc) -> str:
    """The scenario: UAVs, obstacles, reference, weights, radii, limits, airframe, gust, timing, links, sensors."""
    index = sc.uav_index()
    lap = sc.laplacian()
    access = set(sc.reference.access)
    ids = [u.id for u in sc.uavs]
    uav_rows = [[str(u.id), _vec(u.position_m), f"{u.speed_mps:g}", f"{u.gamma_deg:g}", f"{u.chi_deg:g}",
                 _vec(sc.formation_offsets_m[k]),
                 ", ".join(str(ids[j]) for j in np.flatnonzero(lap[index[u.id]] < 0)),
                 "yes" if u.id in access else "no"] for k, u in enumerate(sc.uavs)]
    radii = obstacle_radii(sc)
    obs_rows = [[str(k + 1), _vec(o.center_m), f"{o.radius_m:g}", f"{radii['collision'][k]:g}",
                 f"{radii['safety'][k]:g}", f"{radii['detection'][k]:g}"] for k, o in enumerate(sc.obstacles)]
    w, r, lim, af, g, tm = sc.weights, sc.radii, sc.limits, sc.airframe, sc.gust, sc.timing
    pm = airframe_constants(af)
    headers = ["UAV", "initial position [m]", "V0 [m/s]", "γ0 [deg]", "χ0 [deg]", "offset σ [m]",
               "neighbours", "reference access"]
    if sc.mixed:   # a mixed formation: which UAV flew what, with its own limits
        headers += ["airframe", "T max [N]", "bank max [deg]"]
        for k, row in enumerate(uav_rows):
            own, lim_k = sc.uav_airframe(k), sc.uav_limits(k)
            row += [f"`{own.jsbsim}`{_params_text(own)}", f"{lim_k.thrust_max_n:g}", f"{lim_k.bank_max_deg:g}"]
    text = [f"## Scenario\n\n{sc.description or sc.name}\n", md_table(headers, uav_rows)]
    if obs_rows:
        text.append("\n" + md_table(["obstacle", "centre [m]", "r_k [m]", "collision r + r_k [m]",
                                     "safety r_k + r_safe [m]", "detection R + r_k [m]"], obs_rows))
    else:
        text.append("\nNo obstacles.\n")
    text.append(f"""
- Reference: from {_vec(sc.reference.start_m)} m at {_vec(sc.reference.velocity_mps)} m/s, \
known to UAV {", ".join(map(str, sc.reference.access))}.
- Weights: w_p = {w.w_p:g}, w_v = {w.w_v:g}, w_c = {w.w_c:g}, w_tp = {w.w_tp:g}, w_tv = {w.w_tv:g}.
- Radii: r = {r.uav_m:g} m, R = {r.detection_m:g} m, r_safe = {r.safe_m:g} m.
- Limits: {lim.thrust_min_n:g} ≤ T ≤ {lim.thrust_max_n:g} N, {lim.n_g_min:g} ≤ n_g ≤ {lim.n_g_max:g}, \
|φ| ≤ {lim.bank_max_deg:g} deg.
- Airframe (point mass): m = {pm.mass_kg:g} kg, S = {pm.wing_area_m2:g} m², C_D0 = {pm.cd0:g}, \
k_d = {pm.k_d:g}, k_n = {pm.k_n:g}, ρ = {pm.rho_kgm3:g} kg/m³; 6-DOF airframe `{af.jsbsim}`\
{_params_text(af)}. {airframe_constants_text(sc)}{mixed_constants_text(sc)}
- Gust (67): {"on" if g.enabled else "off"}, V_m = {g.mean_wind_mps:g} m/s, σ = {g.turbulence_sigma_mps:g} m/s \
redrawn every {g.turbulence_hold_s:g} s, toward {g.direction_deg:g} deg; JSBSim Dryden W20 = \
{sc.turbulence.wind_at_20ft_mps:.4g} m/s.
- Timing: {tm.duration_s:g} s, guidance {tm.guidance_rate_hz:g} Hz, idealized plants RK4 \
{tm.integration_step_s:g} s, JSBSim {tm.jsbsim_rate_hz:g} Hz; seed {sc.seed}.
- Communication: {_communication_text(sc.communication)}
- Sensing: {_sensing_text(sc.sensing)}
""")
    return "\n".join(text)


def _communication_text(c) -> str:
    """The communication settings in a sentence."""
    if not c.enabled:
        return "perfect (the paper's): every UAV has its neighbours' and the reference's exact states."
    loss = c.loss
    lost = ("no loss" if loss.model == "none" else
            f"Bernoulli loss {loss.probability:g}" if loss.model == "bernoulli" else
            f"Gilbert-Elliott loss (enter {loss.burst_enter_probability:g}, exit {loss.burst_exit_probability:g}, "
            f"{loss.loss_in_burst:g} in a burst, {loss.probability:g} outside)")
    held = "last value held" if c.hold == "last" else "last value extrapolated with its velocity"
    return (f"{c.update_rate_hz:g} Hz broadcasts, latency {c.latency_s:g} s + jitter {c.latency_jitter_s:g} s, "
            f"{lost}, {held}; reference {'over a link' if c.reference_link else 'exact'}.")


def _sensing_text(s) -> str:
    """The sensing settings in a sentence."""
    if not s.enabled:
        return "exact (the paper's): own states, objects and, at the 6-DOF level, the autopilots' inputs."
    return (f"GNSS {s.gnss_rate_hz:g} Hz, σ {s.position_sigma_m:g} m horizontal, {s.vertical_sigma_m:g} m "
            f"vertical, {s.velocity_sigma_mps:g} m/s; objects σ {s.object_sigma_m:g} m + "
            f"{s.object_sigma_per_m:g} × range; 6-DOF autopilot sensors (white per JSBSim sample) attitude "
            f"{s.attitude_sigma_deg:g} deg + bias σ {s.attitude_bias_sigma_deg:g} deg, rates {s.rate_sigma_dps:g} "
            f"deg/s, α/β {s.airdata_angle_sigma_deg:g} deg, airspeed {s.airspeed_sigma_mps:g} m/s, load factor "
            f"{s.load_factor_sigma_g:g} g.")


def key_rows(sc, runs) -> list[list]:
    """The metrics side by side; a missing value says why (see ``data.why_missing``)."""
    levels = list(runs)
    m = {lv: runs[lv][1] for lv in levels}
    ids = [str(u.id) for u in sc.uavs]

    def row(label, get, key=""):
        def cell(x):
            value = get(x)
            return why_missing(key, x, sc) if value is None else value
        return [label, *(cell(m[lv]) for lv in levels)]

    def sub(key, *path):
        def get(x):
            value = x.get(key)
            for p in path:
                value = None if value is None else value.get(p)
            return value
        return get

    def final(get):  # a final value of a run that ended early says when it was taken
        def at(x):
            value = get(x)
            return f"{cell(value)} at t = {x['final_time_s']:.2f} s" if value is not None and x.get("ended_early") \
                else value
        return at

    rows = [row("status", lambda x: flagged_status(x, min_speed_limit(sc))
                + (f" ({x['status_reason']})" if x.get("status_reason") else "")),
            row("end time [s]", sub("end_time_s")),
            row("min separation [m]", sub("min_separation_m"), "min_separation_m"),
            row("min separation pair", lambda x: "-".join(map(str, x["min_separation_pair"]))
                if x.get("min_separation_pair") else None, "min_separation_pair"),
            row("min separation time [s]", sub("min_separation_time_s"), "min_separation_time_s"),
            row("min obstacle distance [m]", sub("min_obstacle_distance_m"), "min_obstacle_distance_m")]
    for k in range(len(sc.obstacles)):
        rows.append(row(f"obstacle {k + 1} clearance d − r − r_k [m]", lambda x, k=k: clearance_text(x, k + 1),
                        "obstacle"))
    rows += [row("collision (metrics flag)", sub("collision")),
             row("collisions: entry, deepest penetration r + r_k − d", collisions_text),
             row("formation error final [m]", final(sub("formation_error_final_m"))),
             row("formation velocity spread final [m/s]", final(sub("formation_velocity_spread_final_mps"))),
             row("formation settle time [s]", sub("formation_settle_time_s"), "formation_settle_time_s"),
             row("tracking error final [m]", final(sub("tracking_error_final_m"))),
             row("tracking velocity error final [m/s]", final(sub("tracking_velocity_error_final_mps")))]
    rows += [row(f"final altitude UAV {i} [m]", final(sub("final_altitude_m", i))) for i in ids]
    rows += [row(f"final velocity UAV {i} [m/s]",
                 final(lambda x, i=i: _vec([round(c, 2) for c in x["final_velocity_mps"][i]])
                       if "final_velocity_mps" in x else None)) for i in ids]
    rows += [row(f"min speed UAV {i} [m/s]", sub("min_speed_mps", i)) for i in ids]
    rows += [row(f"saturated n_g / φ / T UAV {i} [% of ticks]",
                 lambda x, i=i: " / ".join(f"{100 * x['saturation_fraction'][i][c]:.1f}"
                                           for c in ("n_g", "phi", "thrust"))
                 if "saturation_fraction" in x else None) for i in ids]
    rows.append(row("wall time [s]", sub("wall_time_s")))
    return rows


def clearance_text(metrics: dict, obstacle: int) -> str | None:
    """An obstacle's clearance as measured: the deepest point of a collision with it (or the
    point where the run stopped inside it), 'not reached' for a run that ended before any UAV
    came near it, else the closest approach."""
    o = next((d for d in metrics.get("obstacle_distances_m", []) if d["obstacle"] == obstacle), None)
    if o is None:
        return None
    if o["clearance_m"] is None:
        return o.get("not_measured", "not measured")
    hits = [c for c in metrics.get("collisions", []) if c["object"] == f"obstacle {obstacle}"]
    if hits:
        first = min(hits, key=lambda c: c["entry_time_s"])
        inside = any(not c["penetration_complete"] for c in hits)
        return (f"{o['clearance_m']:.2f} {'when the run ended inside, not the deepest' if inside else 'deepest'} "
                f"(UAV {o['uav']}, t = {o['time_s']:.2f} s; first entry t = {first['entry_time_s']:.2f} s)")
    text = f"{o['clearance_m']:.2f} (UAV {o['uav']}, t = {o['time_s']:.2f} s)"
    return text if o.get("reached", True) else text + ", never within its detection range"


def collisions_text(metrics: dict) -> str | None:
    """Every collision: who, what, entry time, deepest penetration, exit (or still inside)."""
    if "collisions" not in metrics:
        return None
    parts = [f"UAV {c['uav']} / {c['object']}: in at {c['entry_time_s']:.2f} s, "
             + (f"{c['penetration_m']:.2f} m deepest, out at {c['exit_time_s']:.2f} s" if c["exit_time_s"] is not None
                else f"{c['penetration_m']:.2f} m deep when the run ended inside (not the deepest)")
             for c in metrics["collisions"]]
    return "; ".join(parts) or f"none (on_collision: {metrics.get('on_collision', 'stop')})"


def margins_section(sc, runs, margins) -> str:
    """Min distances against the collision distances and the safety circles."""
    rows = []
    for lv, mg in margins.items():
        single = Missing("a single UAV") if sc.n_uav < 2 else did_not_fly(runs[lv][1])

        def known(value):
            return single if value is None else value

        rows.append([lv, "UAV-UAV", known(mg["min_separation_m"]), mg["collision_distance_m"],
                     known(mg["separation_margin_m"]), known(mg["separation_safety_gap_m"]),
                     known(mg["entered_collision_region"])])
        for o in mg["obstacles"]:
            where = "not reached" if o["time_s"] is None else f"UAV {o['uav']}, t = {o['time_s']:.2f} s"
            unmeasured = Missing(o.get("not_measured") or "not measured")

            def measured(value):
                return unmeasured if value is None else value

            rows.append([lv, f"obstacle {o['obstacle']} ({where})",
                         measured(o["min_distance_m"]), o["collision_distance_m"], measured(o["clearance_m"]),
                         measured(o["safety_gap_m"]), measured(o["entered_collision_region"])])
    reading = ("Centre distances are 3-D, to an obstacle horizontal (its collision region a vertical cylinder "
               "under the `horizontal` reading)." if sc.readings.avoidance_distance == "horizontal"
               else "Centre distances are 3-D.")
    return ("## Safety margins\n\n" + reading + " Margin = min distance − collision distance "
            "(2r between UAVs, r + r_k to an obstacle); safety gap = min distance − r̄ − r_safe (negative: "
            "the UAV was inside the safety circle the avoidance steers for). 'Entered' is recomputed from the "
            "logged distances at the guidance ticks.\n\n"
            + md_table(["level", "pair", "min distance [m]", "collision distance [m]", "margin [m]",
                        "safety gap [m]", "entered collision region"], rows))


def faults_section(sc, metrics: dict) -> str:
    """The scripted faults as each level applied them, and their resilience metrics (none: "")."""
    if not sc.faults.events:
        return ""
    text = ["## Faults in flight\n",
            f"Scripted events (docs/faults.md); a lost UAV is treated as `{sc.faults.lost_uav}`. "
            "Errors and recovery over the survivors (neither lost nor with a failed motor); settled = "
            "formation error < 5 m and velocity spread < 1 m/s to the end.\n"]
    rows = []
    for level, m in metrics.items():
        applied = {e["event"]: e for e in m.get("faults", {}).get("events", [])}
        for entry in m.get("resilience", []):
            end = entry.get("failed_uav_end")
            healthy = entry.get("healthy_uav_end")
            rows.append([level, f"{entry['kind']}" + ("" if entry["uav"] is None else f" UAV {entry['uav']}"),
                         cell(entry["at_s"]), applied[entry["event"]]["effect"],
                         "yes" if entry["recovered"] else "**no**", cell(entry["time_to_recover_s"]),
                         cell(entry["formation_error_final_m"]), cell(entry["tracking_error_final_m"]),
                         cell(entry["closest_survivors_after_m"]),
                         "-" if end is None else f"{end['status']} at {cell(end['time_s'])} s",
                         "-" if healthy is None else f"UAV {healthy['uav']} {healthy['status']} at {cell(healthy['time_s'])} s"])
        if not m.get("resilience"):
            rows.append([level, "(not reached: the run ended before)", "", "", "", "", "", "", "", "", ""])
    text.append(md_table(["level", "fault", "at [s]", "effect at the level", "recovered", "to recover [s]",
                          "form. err. final [m]", "track. err. final [m]", "closest survivors after [m]",
                          "failed UAV's end", "healthy UAV's end"], rows))
    return "\n".join(text)


def deviation_section(sc, dev_stats, with_figure: bool = True) -> str:
    """The trajectory deviation between neighbouring levels."""
    if not dev_stats:
        return ""
    text = ["## Cost of the idealizations: trajectory deviation between levels\n",
            "‖p(level) − p(baseline)‖ per UAV, same seed, the baseline interpolated onto the level's ticks "
            "where both runs exist. Point mass vs double integrator is the cost of the paper's own plant "
            "against its design model; jsbsim vs point mass is the cost of the paper's point-mass "
            "idealizations.\n"]
    rows = []
    for (level, base), st in dev_stats.items():
        for uav, s in st["per_uav"].items():
            rows.append([f"{level} vs {base}", uav, s["max_m"], s["time_of_max_s"], s["final_m"], st["t_end_s"]])
    text.append(md_table(["comparison", "UAV", "max [m]", "t of max [s]", "final [m]", "compared up to t [s]"], rows))
    if with_figure:
        text.append("\n![trajectory deviation](deviation.png)\n")
    return "\n".join(text)


def audit_section(sc, audit, jsbsim_metrics: dict | None, drawn: frozenset | set = frozenset()) -> str:
    """The 6-DOF idealization audit, or why there is none."""
    if audit is None:
        why = ("No jsbsim run in this comparison" if jsbsim_metrics is None else
               f"The jsbsim run did not fly ({jsbsim_metrics['status']}: {jsbsim_metrics.get('status_reason', '')})")
        return (f"## Idealization audit (jsbsim)\n\n{why}: the audit of the paper's idealizations (instant "
                "controls, thrust along the velocity, coordinated flight) is skipped.\n")
    text = ["## Idealization audit (jsbsim)\n",
            "Commanded = the saturated command the guidance handed the plant; achieved = what the 6-DOF "
            "airframe flew. The paper's point mass achieves its command instantly and exactly.\n"]
    label = {cmd: lab for cmd, _, lab, _ in AUDIT_CHANNELS}
    rows = [[label[ch], uav, s["rms"], s["mean"], s["max_abs"]] for ch, per in audit["tracking"].items()
            for uav, s in per.items()]
    if rows:
        text.append(md_table(["channel", "UAV", "RMS cmd − ach", "mean cmd − ach",
                              "max |cmd − ach|"], rows))
        if "audit_controls.png" in drawn:
            text.append("\n![commanded vs achieved](audit_controls.png)\n")
    ang = audit["angles"]
    if "alpha" in ang or "beta" in ang:
        share = ang.get("thrust_lift_share_max", {})
        not_logged = Missing("not logged by this plant")

        def stat(name, uav, key):
            value = ang.get(name, {}).get(uav, {}).get(key)
            return not_logged if value is None else value

        rows = [[uav, stat("alpha", uav, "rms_deg"), stat("alpha", uav, "max_abs_deg"), stat("beta", uav, "rms_deg"),
                 stat("beta", uav, "max_abs_deg"), share.get(uav, not_logged)] for uav in (str(u.id) for u in sc.uavs)]
        text.append("\n" + md_table(["UAV", "α RMS [deg]", "max |α| [deg]", "β RMS [deg]", "max |β| [deg]",
                                     "max |T sin α| / (m g)"], rows))
        if "audit_alpha_beta.png" in drawn:
            text.append("\n![alpha and beta](audit_alpha_beta.png)\n")
    return "\n".join(text)


def closing_numbers(sc, runs, margins, dev_stats, audit) -> str:
    """The headline numbers per level as sentences, to quote."""
    lines = ["## Numbers for the closing note\n"]
    for lv, (_, m) in runs.items():
        mg = margins[lv]

        def fmt(key, unit, source=m):
            value = source.get(key)
            return f"{cell(value)} {unit}" if value is not None else str(why_missing(key, m, sc))

        obs = "; ".join(f"obstacle {o['obstacle']}: " + (o.get("not_measured", "") if o["min_distance_m"] is None else
                        f"{o['min_distance_m']:.2f} m (clearance {clearance_text(m, o['obstacle'])}, "
                        f"safety gap {o['safety_gap_m']:.2f} m)") for o in mg["obstacles"])
        end = "" if m["status"] == "ok" else f" at t = {m['end_time_s']:.2f} s ({m['status_reason']})"
        at = f" at t = {m['final_time_s']:.2f} s" if m.get("ended_early") else ""
        hits = collisions_text(m)
        lines.append(f"- **{lv}**: {m['status']}{end}; min separation {fmt('min_separation_m', 'm')} "
                     f"(margin {fmt('separation_margin_m', 'm', mg)} over 2r); {obs or 'no obstacles'}; "
                     + (f"collisions {hits}; " if hits else "")
                     + f"formation error final{at} {fmt('formation_error_final_m', 'm')}, settle time "
                     f"{fmt('formation_settle_time_s', 's')}; tracking error final{at} "
                     f"{fmt('tracking_error_final_m', 'm')} / "
                     f"{fmt('tracking_velocity_error_final_mps', 'm/s')}; "
                     f"wall {fmt('wall_time_s', 's')}.")
    for (level, base), st in dev_stats.items():
        worst = max(st["per_uav"].items(), key=lambda kv: -1 if kv[1]["max_m"] is None else kv[1]["max_m"])
        lines.append(f"- Deviation {level} vs {base}: largest {cell(worst[1]['max_m'])} m (UAV {worst[0]}, "
                     f"t = {cell(worst[1]['time_of_max_s'])} s), compared up to t = {cell(st['t_end_s'])} s.")
    if audit is not None:
        for ch, per in audit["tracking"].items():
            worst = max(per.items(), key=lambda kv: kv[1]["rms"])
            lines.append(f"- jsbsim {ch} tracking: worst RMS {worst[1]['rms']:.3g} (UAV {worst[0]}), "
                         f"max |error| {max(s['max_abs'] for s in per.values()):.3g}.")
        for name in ("alpha", "beta"):
            if name in audit["angles"]:
                lines.append(f"- jsbsim max |{name}|: "
                             f"{max(s['max_abs_deg'] for s in audit['angles'][name].values()):.2f} deg.")
    lines.append("\nAll numbers are in `summary.json`; every metric per level is in `comparison.csv`.\n")
    return "\n".join(lines)




def status_banner(sc, runs, figures: set[str]) -> str:
    """The report's first lines: per level what ended the run, when, and where to look."""
    rows = []
    for lv, (hist, m) in runs.items():
        status, reason = m.get("status", "ok"), m.get("status_reason") or ""
        end = m.get("end_time_s")
        if status == "ok":
            ended = f"flew its whole duration ({sc.timing.duration_s:g} s)"
            flags = ok_flags(m, min_speed_limit(sc))
            if flags:  # ok, but not as an aircraft can fly or as the law was asked to
                ended += ", **⚑ " + "; ".join(flags) + "**"
        elif status == "setup_failure":
            ended = f"**did not fly**: {reason}"
        else:
            ended = f"**{status}**: {reason}" if reason else f"**{status}**"
        looks = where_to_look(m, figures)
        if status == "ok" and ok_flags(m, min_speed_limit(sc)) and "compare_flight_angles.png" in figures:
            looks = [("V, γ, χ", "compare_flight_angles.png"), *looks]  # where the flags show
        look = ", ".join(f"[{text}]({name})" for text, name in looks) or (
            f"`{lv}/metrics.json`" if status == "setup_failure" else Missing("figures not drawn (--no-plots)"))
        rows.append([lv, ended, end if end is not None else did_not_fly(m), look])
    flagged = any(ok_flags(m, min_speed_limit(sc)) for _, m in runs.values())
    return ("**Status of each run.**\n\n"
            + md_table(["level", "what ended the run", "at t [s]", "where to look"], rows)
            + ("\n" + FLAG_NOTE + "\n" if flagged else ""))


def law_text(sc, rec: dict | None = None) -> str:
    """The law and the sensor range of a scenario, as every report states them (``rec``: the
    law's record as the runs made it, ``{name, params}``; else the scenario's law is resolved)."""
    if rec is None:
        rec = law_record(sc)
    params = ", ".join(f"{k} = {v}" for k, v in rec["params"].items()) or "none"
    if sc.radii.sensor_range_m is None:
        sensor = f"{sc.sensor_range_m():g} m from an object's surface (the detection radius R)"
    else:
        sensor = f"{sc.sensor_range_m():g} m from an object's surface (set in the scenario; R = {sc.radii.detection_m:g} m)"
    return f"Law: `{rec['name']}` (params: {params}). Sensor range: {sensor}."


def _roll_in_cell(r) -> str:
    bank, load = r["roll_in_3d_s"]
    if load is None:
        return cell(r["roll_in_s"]) if bank == r["roll_in_s"] else f"{cell(r['roll_in_s'])} / {cell(bank)}"
    return f"{cell(r['roll_in_s'])} / n {cell(load)}, φ {cell(bank)}"


def escape_section(rows: list[dict]) -> str:
    """The obstacle encounters beside their escape bounds, 3-D and planar (``data.escape_rows``)."""
    if not rows:
        return ""
    # a mixed formation: the UAV's airframe beside it, whose limits and roll-in its bounds take
    table = [[r["level"], str(r["obstacle"]),
              "—" if r["uav"] is None else str(r["uav"]) + (f" ({r['airframe']})" if r.get("airframe") else ""),
              cell(r["clearance_m"]) if r["clearance_m"] is not None else "—",
              *([cell(r["first_sight_s"]), cell(r["speed_mps"]), cell(r["offset_m"]), cell(r["height_m"]),
                 _roll_in_cell(r), cell(r["planar_bound_clearance_m"]), cell(r["bound_clearance_m"]), r["manoeuvre"],
                 "yes" if r["bound_clearance_m"] > 0 else "**no law could**"]
                if r["seen"] else ["never seen"] + [""] * 8)]
             for r in rows]
    return ("## Obstacle encounters and the escape bound\n\nFor each obstacle, the UAV that came closest: the "
            "clearance it kept (distance − r − r_k, horizontal under the `horizontal` reading) against the escape "
            "bounds, the largest clearance a law could keep from the moment that UAV first saw the obstacle (its "
            "speed, the obstacle's lateral offset from its straight path and height above the UAV). The **3-D bound** "
            "(`uavform.laws.escape_bound_3d`) is over every manoeuvre the limits admit (load factor, bank and thrust "
            "in any time history), with the ground as the only vertical limit and the obstacle a ball (a vertical "
            "cylinder under `horizontal`); its manoeuvre is the extremal's (level turn, descending turn, push-over). "
            "The **planar bound** (`uavform.laws.escape_bound`) is over level turns only. Both build the turn up "
            "over the airframe's roll-in (planar: one time for the lateral acceleration; 3-D: the load factor n and "
            "the bank φ each over its own), brake with the minimum thrust and use no speed floor. Survivable: by the "
            "3-D bound. The double integrator has no limits: the bounds do not bind it."
            + (" In this mixed formation each bound is that of the UAV that flies the encounter: its airframe "
               "(beside the UAV), its limits and its roll-in." if any(r.get("airframe") for r in rows) else "")
            + "\n\n"
            + md_table(["level", "obstacle", "UAV", "clearance [m]", "first seen [s]", "V [m/s]", "offset [m]",
                        "height [m]", "roll-in [s] (planar / 3-D)", "planar bound [m]", "3-D bound [m]",
                        "manoeuvre", "survivable"], table))
