"""Data sheet of a JSBSim airframe: ``uavform airframe-sheet [--airframe NAME]``
writes ``reports/airframe.md`` and ``reports/airframe_drag.png`` (``airframe_<name>.md`` and
``airframe_<name>_drag.png`` for an airframe other than uav20).

It reads the geometry and the mass build-up from the airframe's parameter file
(``aircraft/<name>/airframe.yaml``, through :mod:`uavform.plants.jsbsim.params`, the same
numbers the XML was generated from) and everything it flies from JSBSim: it trims the envelope,
compares the trimmed drag with (66) and the inverse map (6), and linearises about trim with
JSBSim's own ``FGLinearization`` to get the dynamic modes.
"""

from __future__ import annotations

import sys
import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import jsbsim
import numpy as np

from uavform.plants.jsbsim.airframe import Airframe, airframe_folder, trim_condition
from uavform.plants.jsbsim.params import PARAMETER_FILE, Derived, derive, load_params
from uavform.errors import InputError, TrimError
from uavform.guidance.inverse_map import AirframeConstants, drag
from uavform.plants.jsbsim.trim import map_prediction
from uavform.textformat import fixed, md_table

def load(airframe="uav20", overrides: dict | None = None) -> Derived:
    """The airframe's parameter file, derived (the sheet's geometry and mass build-up)."""
    return derive(load_params(airframe_folder(airframe) / PARAMETER_FILE, overrides))


def mass_buildup(airframe="uav20"):
    """Rows (component, mass, x, z, Ixx, Iyy, Izz, Ixz about the total CG) and the totals,
    from the parameter file's build-up. Ixz = sum m dx dz, the same in structural and body
    axes (both x and z flip)."""
    d = load(airframe)
    rows = [(r.name, r.mass_kg, r.x_m, r.z_m, r.ixx, r.iyy, r.izz, r.ixz) for r in d.mass_rows]
    totals = {"mass_kg": d["mass"], "x_cg_m": d["x_cg"], "z_cg_m": d["z_cg"], "ixx": d["ixx"],
              "iyy": d["iyy"], "izz": d["izz"], "ixz": d["ixz"]}
    return rows, totals


# -- dynamic modes ------------------------------------------------------------------------
LONGITUDINAL = ("Vt", "Alpha", "Theta", "Q")
LATERAL = ("Beta", "Phi", "P", "R")


@dataclass(frozen=True)
class Mode:
    """One eigenmode of the linearised airframe (an eigenvalue and its name)."""

    name: str
    eigenvalue: complex

    @property
    def frequency_rps(self) -> float:
        """Natural frequency |lambda| [rad/s] of an oscillatory mode (NaN for a real root)."""
        return abs(self.eigenvalue) if self.eigenvalue.imag else float("nan")

    @property
    def damping(self) -> float:
        """Damping ratio -Re(lambda)/|lambda| of an oscillatory mode (NaN for a real root)."""
        return -self.eigenvalue.real / abs(self.eigenvalue) if self.eigenvalue.imag else float("nan")

    @property
    def time_constant_s(self) -> float:
        """-1/lambda for a real stable root; for an unstable one, minus the time to double."""
        lam = self.eigenvalue.real
        if self.eigenvalue.imag:
            return float("nan")
        return -1.0 / lam if lam < 0 else -math.log(2.0) / lam


def dynamic_modes(speed_mps: float, altitude_m: float = 80.0, airframe="uav20") -> list[Mode]:
    """Short period, phugoid, roll, spiral and Dutch roll about straight level trim, from the
    longitudinal and lateral blocks of JSBSim's linearisation (they decouple in level flight;
    heading and position states are neutral and dropped)."""
    model = Airframe(airframe=airframe)
    model.trim(speed_mps, altitude_m=altitude_m)
    lin = jsbsim.FGLinearization(model.fdm)
    a, names = lin.system_matrix, list(lin.x_names)

    def block(states):
        idx = [names.index(s) for s in states]
        return np.linalg.eigvals(a[np.ix_(idx, idx)])

    lon = sorted((e for e in block(LONGITUDINAL) if e.imag > 0), key=abs)
    if len(lon) != 2:
        raise TrimError(f"V = {speed_mps:g} m/s: longitudinal roots are not two oscillations: {block(LONGITUDINAL)}")
    lat = block(LATERAL)
    real = sorted((e for e in lat if abs(e.imag) < 1e-9), key=lambda e: e.real)
    dutch = [e for e in lat if e.imag > 1e-9]
    if len(real) != 2 or len(dutch) != 1:
        raise TrimError(f"V = {speed_mps:g} m/s: lateral roots are not roll + spiral + Dutch roll: {lat}")
    return [Mode("short period", complex(lon[1])), Mode("phugoid", complex(lon[0])),
            Mode("roll", complex(real[0].real)), Mode("spiral", complex(real[1].real)),
            Mode("Dutch roll", complex(dutch[0]))]


# -- envelope ------------------------------------------------------------------------------
def envelope(d: Derived) -> list[tuple[float, float, float]]:
    """(V, gamma, bank) trim points: five level speeds across the envelope, climbs and
    descents of 5 deg at its ends and middle, turns of 30-60 deg at the design speeds, and
    climbing/descending 60 deg turns at the outer design speeds."""
    e = d.params.envelope
    lo, hi = e.speed_min_mps, e.speed_max_mps
    level = [float(x) for x in np.linspace(lo, hi, 5)]
    design = list(e.design_speeds_mps)
    return ([(v, 0.0, 0.0) for v in level]
            + [(v, g, 0.0) for v in (lo, 0.5 * (lo + hi), hi) for g in (-5.0, 5.0)]
            + [(v, 0.0, b) for v in design for b in (30.0, 45.0, 60.0)]
            + [(v, g, 60.0) for v in (design[0], design[-1]) for g in (-5.0, 5.0)])


def constants(d: Derived) -> AirframeConstants:
    """The airframe's own point-mass constants (its parameter file's mass, area and polar)."""
    a = d.params.aerodynamics
    return AirframeConstants(mass_kg=d["mass"], wing_area_m2=d["S"], cd0=a.cd0, k_d=a.k, k_n=1.0)


def _local(result, base: AirframeConstants):
    return dataclasses.replace(base, rho_kgm3=result.rho_kgm3, g_mps2=result.g_mps2)


def _drag66(result, base: AirframeConstants):
    return float(drag(np.array([result.speed_mps]), np.array([result.load_factor]), _local(result, base))[0])


def _speed_limit(ok_speed: float, bad_speed: float, airframe="uav20", tol: float = 0.05) -> float:
    """Bisect the level-flight trim boundary between a trimmable and an untrimmable speed."""
    while abs(bad_speed - ok_speed) > tol:
        mid = 0.5 * (ok_speed + bad_speed)
        try:
            trim_condition(mid, airframe=airframe)
            ok_speed = mid
        except TrimError:
            bad_speed = mid
    return ok_speed


def _drag_plot(path: Path, trims, base: AirframeConstants, name: str, speed_range) -> None:
    import matplotlib  # noqa: PLC0415 (matplotlib: only for the drag figure (not with --no-plots))
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415 (matplotlib: only for the drag figure)

    fig, (ax, ax_err) = plt.subplots(2, 1, figsize=(7.5, 7.0), sharex=True,
                                     gridspec_kw={"height_ratios": [3, 1.3]})
    ref = trims[0][1]
    speeds = np.linspace(*speed_range, 200)
    for n, colour in ((1.0, "C0"), (1 / math.cos(math.radians(30)), "C1"),
                      (1 / math.cos(math.radians(45)), "C2"), (2.0, "C3")):
        ax.plot(speeds, drag(speeds, np.full_like(speeds, n), _local(ref, base)), color=colour, lw=1.2,
                label=f"(66), n = {n:.3f}")
    for (v, g, b), r in trims:
        marker = "o" if b == 0 and g == 0 else ("s" if b == 0 else "^")
        ax.plot(r.speed_mps, r.drag_n, marker, color="k", mfc="none", ms=6)
        ax_err.plot(r.speed_mps, 100 * (r.drag_n / _drag66(r, base) - 1), marker, color="k", mfc="none", ms=6)
    ax.plot([], [], "o", color="k", mfc="none", label="JSBSim trim, level")
    ax.plot([], [], "s", color="k", mfc="none", label="JSBSim trim, climb/descent +-5 deg")
    ax.plot([], [], "^", color="k", mfc="none", label="JSBSim trim, turn 30-60 deg bank")
    ax.set_ylabel("drag D [N]")
    ax.set_title("%s: trimmed drag against (66) at %g m (rho = %.4f kg/m$^3$)" % (name, ref.altitude_m, ref.rho_kgm3))
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    ax_err.axhline(0, color="0.5", lw=0.8)
    ax_err.set_ylim(-1, 1)
    ax_err.set_ylabel("D / D$_{66}$(V, L/W) - 1 [%]")
    ax_err.set_xlabel("true airspeed V [m/s]")
    ax_err.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def report_names(name: str) -> tuple[str, str]:
    """(markdown, figure) file names of an airframe's sheet: uav20 keeps the historic names."""
    stem = "airframe" if name == "uav20" else f"airframe_{name}"
    return f"{stem}.md", f"{stem}_drag.png"


def _lifting_surface_section(d) -> list[str]:
    """The derivatives beside a vortex-lattice solution of the same geometry, when the
    optional extra is installed (``pip install -e '.[vlm]'``); one line saying so otherwise."""
    from uavform.airframes import vlm  # noqa: PLC0415 (the optional extra, only for the sheet)

    v_ref = d.params.envelope.reference_speed_mps
    head = [f"## Derivatives against a lifting-surface solution (VLM, {v_ref:g} m/s, alpha 2°)", ""]
    if not vlm.available():
        return head + ["Not computed: the optional extra is not installed (`pip install -e '.[vlm]'`).", ""]
    c = vlm.compare(d, v_ref)
    return head + [_vlm_table(c), "",
                   "Formulas: this sheet's derivation (Helmbold, DATCOM's downwash, Munk's fuselage, "
                   "lifting line, Nelson, Raymer; docs/airframes.md). VLM: AeroSandbox's vortex lattice on "
                   "the wing and tails as sized here, about the CG, body axes, the fuselage's Cm_alpha, "
                   "C_Y_beta, C_n_beta and the wing-height C_l_beta added as the formulas have them "
                   "(`src/uavform/airframes/vlm.py`). The shipped autopilots are designed on the "
                   "formulas' column; `tests/test_vlm.py` bounds each ratio.", ""]


def write_report(out_dir: Path, airframe="uav20", plots: bool = True) -> Path:
    """Write the data sheet of ``airframe`` into ``out_dir`` (its drag figure unless ``plots``
    is False); returns the markdown path."""
    d = load(airframe)
    p, v = d.params, d.values
    if p.published:   # the sheet's tables are the geometry derivation's
        raise InputError(airframe_folder(airframe) / PARAMETER_FILE, "aerodynamics.form",
                         "geometry-derived aerodynamics for the data sheet (a published derivative set is "
                         "validated by tests/test_aerosonde.py; docs/airframes.md)")
    out_dir.mkdir(parents=True, exist_ok=True)
    name = p.name
    md_name, png_name = report_names(name)
    base = constants(d)
    rows, tot = mass_buildup(airframe)
    e = p.envelope
    points = envelope(d)
    trims, untrimmable = [], []
    for sp, g, b in points:
        try:
            trims.append(((sp, g, b), trim_condition(sp, gamma_deg=g, bank_deg=b, altitude_m=e.altitude_m,
                                                     airframe=airframe)))
        except TrimError as exc:   # outside this airframe's envelope: listed, not hidden
            untrimmable.append(f"V = {sp:g} m/s, γ = {g:g}°, φ = {b:g}°: {exc}")
    if plots:
        _drag_plot(out_dir / png_name, trims, base, name, (e.speed_min_mps - 5, e.speed_max_mps + 5))
    v_min = _speed_limit(e.speed_min_mps - 5, 0.3 * e.speed_min_mps, airframe)
    v_max = _speed_limit(e.speed_max_mps + 5, 1.4 * e.speed_max_mps, airframe)
    modes = {sp: dynamic_modes(sp, e.altitude_m, airframe) for sp in e.design_speeds_mps}
    # n/alpha = qbar S C_L_alpha / W, for the control anticipation parameter omega_sp^2/(n/alpha)
    n_alpha = {sp: 0.5 * trims[0][1].rho_kgm3 * sp**2 * v["S"] * v["CL_alpha"] / trims[0][1].weight_n
               for sp in modes}
    model = Airframe(airframe=airframe)
    model.trim(e.reference_speed_mps, altitude_m=e.altitude_m)
    inertia = model.inertia_kgm2()
    a, s_, mo = p.aerodynamics, p.surfaces, p.motor
    ht, vt, fu = p.geometry.horizontal_tail, p.geometry.vertical_tail, p.geometry.fuselage
    lo, hi = a.linear_alpha_deg
    cl_max = max(c for _, c in a.stall_lift)
    wing_loading = v["mass"] * p.planet.g_mps2 / v["S"]
    md = [f"# {name} airframe data sheet", "",
          f"Generated by `uavform airframe-sheet --airframe {name}` from "
          f"`aircraft/{name}/airframe.yaml` (geometry, mass build-up) and JSBSim 1.3.3 (everything "
          f"flown). Every coefficient's origin is commented in `aircraft/{name}/{name}.xml`, which "
          f"`uavform airframe build {name}` generates from the same file.", "",
          _wrap_description(p.description), "",
          "## Geometry", "",
          md_table(["item", "value"], [
              ["wing area S", f"{v['S']:g} m²"], ["span b / chord c", f"{v['b']:g} m / {v['c']:.4f} m"],
              ["aspect ratio", f"{v['AR']:.2f} (Oswald e = 1/(π AR k) = {v['e_oswald']:.2f} for k = {a.k:g})"],
              ["wing loading W/S", f"{wing_loading:.1f} N/m² ({v['mass'] / v['S']:.2f} kg/m²)"],
              ["horizontal tail", f"{v['S_h']:.3f} m², AR {ht.aspect_ratio:g}, V_H = {ht.volume:.2f} "
                                  f"({v['V_H_cg']:.2f} about the CG), arm {v['l_t']:.3f} m"],
              ["vertical tail", f"{v['S_v']:.3f} m², AR {vt.aspect_ratio:g}, V_V = {vt.volume:.3f} "
                                f"({v['V_V_cg']:.3f} about the CG), arm {v['l_v']:.3f} m"],
              ["fuselage", f"{fu.length_m:g} m × {fu.diameter_m:g} m"],
              ["neutral point / CG", f"x = {v['x_np']:.4f} m / {tot['x_cg_m']:.4f} m "
                                     f"(static margin {100 * v['static_margin']:.1f} % MAC)"],
              ["aero reference, thrust line", "at the CG height (no thrust pitching moment); "
                                              "thrust along body x"],
              ["surfaces", f"elevator ±{s_.elevator.max_deg:g}°, ailerons ±{s_.aileron.max_deg:g}°, "
                           f"rudder ±{s_.rudder.max_deg:g}°; servos τ = {s_.servo.tau_s:g} s, "
                           f"{s_.servo.rate_dps:g} °/s"],
              ["motor", f"{mo.thrust_max_n:g} N × throttle, spool lag τ = {mo.spool_tau_s:g} s, idle floor 0"],
              ["planet", f"non-rotating sphere, g = {p.planet.g_mps2:g} m/s² at {p.planet.g_altitude_m:g} m "
                         "(paper's assumptions)"],
          ]),
          "## Mass properties (build-up about the CG, body axes)", "",
          md_table(["component", "m [kg]", "x [m]", "z [m]", "Ixx", "Iyy", "Izz", "Ixz"],
                    [[r[0], f"{r[1]:.2f}", f"{r[2]:.3f}", f"{r[3]:.3f}"] + [f"{x:.4f}" for x in r[4:]]
                     for r in rows]
                    + [["**total**", f"{tot['mass_kg']:.2f}", f"{tot['x_cg_m']:.4f}", f"{tot['z_cg_m']:.4f}",
                        f"{tot['ixx']:.3f}", f"{tot['iyy']:.3f}", f"{tot['izz']:.3f}", f"{tot['ixz']:.3f}"],
                       # JSBSim's inertia/ixz is its matrix element, minus the product of inertia
                       ["JSBSim reads (Ixz: −J₁₃)", "", "", "", f"{inertia['ixx']:.3f}", f"{inertia['iyy']:.3f}",
                        f"{inertia['izz']:.3f}", f"{-inertia['ixz']:.3f}"]]),
          "Inertias in kg m². Components are point masses plus their own inertia (wing and "
          "tails as thin plates, fuselage as a solid cylinder, the rest as boxes)"
          + ("." if p.mass.ixx_factor == 1.0 else
             f"; Ixx is {p.mass.ixx_factor:g} × the build-up's (`mass.ixx_factor`)."), "",
          "## Aerodynamics", "",
          f"Drag is one function of the total lift coefficient, C_D = {a.cd0:g} + {a.k:g} C_L² (the "
          "point-mass model's C_D0 and k_d k_n²), with C_L including the elevator, pitch-rate and α̇ "
          "terms, so the trimmed drag is (66) with n = L/(m g) exactly; the only other drag "
          f"is a post-stall increment that is zero inside {lo:g}° … {hi:g}°. C_L = {a.cl0:g} + "
          f"{v['CL_alpha']:.3f} α (rad) over that range, C_Lmax = {cl_max:g}; trim searches α in "
          f"[{a.alpha_limits_deg[0]:g}°, {a.alpha_limits_deg[1]:g}°].", "",
          f"Trimmable level speeds at {e.altitude_m:g} m: {v_min:.1f} m/s (stall) to {v_max:.1f} m/s "
          f"({mo.thrust_max_n:g} N).", "",
          f"## Trim across the envelope ({e.altitude_m:g} m, JSBSim trim) and the inverse map", "",
          "n = L/W is JSBSim's aerodynamic load factor (the n of (66)); the map is fed the "
          "steady-state acceleration (zero, or the centripetal χ̇ × V of the trimmed turn) "
          "with this airframe's constants in the local air (ρ, g from JSBSim). Its n is the "
          "whole normal force (L + T sin α)/W and its T the thrust along the velocity.", "",
          md_table(["V", "γ", "φ", "α", "θ", "β", "δe", "δa", "δr", "thr", "T [N]", "D [N]",
                     "D/D66−1", "L/W", "n map", "φ map", "T map"],
                    [[f"{sp:g}", f"{g:g}", f"{b:g}", fixed(r.alpha_deg, 2), fixed(r.theta_deg, 2),
                      fixed(r.beta_deg, 3), fixed(r.elevator_deg, 2), fixed(r.aileron_deg, 2),
                      fixed(r.rudder_deg, 2), f"{r.throttle:.3f}", f"{r.thrust_n:.2f}", f"{r.drag_n:.2f}",
                      fixed(r.drag_n / _drag66(r, base) - 1, 4), f"{r.load_factor:.4f}",
                      f"{cmd.n_g[0]:.4f}", fixed(math.degrees(cmd.phi_rad[0]), 2), f"{cmd.thrust_n[0]:.2f}"]
                     for (sp, g, b), r in trims for cmd in [map_prediction(r, base)]]),
          *([f"Not trimmable ({len(untrimmable)} of {len(points)} points): " + "; ".join(untrimmable), ""]
            if untrimmable else []),
          "Angles in degrees. Largest differences over this table: "
          + _largest_differences(trims, base) + ".", "",
          *([f"![trimmed drag against (66)]({png_name})", ""] if plots else []),
          f"## Dynamic modes (JSBSim FGLinearization about level trim at {e.altitude_m:g} m)", "",
          md_table(["mode", "V [m/s]", "ω_n [rad/s]", "ζ", "τ [s]", "eigenvalue"],
                    [[m.name, f"{sp:g}", _f(m.frequency_rps), _f(m.damping), _f(m.time_constant_s),
                      f"{m.eigenvalue.real:.3f}{m.eigenvalue.imag:+.3f}j"]
                     for sp, ms in modes.items() for m in ms]),
          "τ is −1/λ for a real root (negative would mean an unstable root's time to double).", "",
          _mil_spec_text(modes, n_alpha), "", *_lifting_surface_section(d)]
    path = out_dir / md_name
    path.write_text("\n".join(md))
    return path


def _wrap_description(text: str) -> str:
    return " ".join(text.split())


def _f(x: float) -> str:
    return fixed(x, 3, missing="–")


def _largest_differences(trims, base: AirframeConstants) -> str:
    dphi = dn = dn_corr = dt = ddrag = 0.0
    for _, r in trims:
        cmd = map_prediction(r, base)
        normal_share = r.load_factor + r.thrust_n * math.sin(math.radians(r.alpha_deg)) / r.weight_n
        dphi = max(dphi, abs(math.degrees(cmd.phi_rad[0]) - r.phi_deg))
        dn = max(dn, abs(cmd.n_g[0] / r.load_factor - 1))
        dt = max(dt, abs(cmd.thrust_n[0] / r.thrust_n - 1))
        ddrag = max(ddrag, abs(r.drag_n / _drag66(r, base) - 1))
        dn_corr = max(dn_corr, abs(cmd.n_g[0] / normal_share - 1))
    return (f"|φ_map − φ| = {dphi:.4f}°, |n_map/(L/W) − 1| = {100 * dn:.2f} % (the thrust share "
            f"T sin α/W; against (L + T sin α)/W: {100 * dn_corr:.3f} %), |T_map/T − 1| = "
            f"{100 * dt:.2f} %, |D/D66 − 1| = {100 * ddrag:.4f} %")


def _met(ok: bool) -> str:
    return "met" if ok else "**not met**"


def _mil_spec_text(modes, n_alpha) -> str:
    cap = [m.frequency_rps**2 / n_alpha[v] for v, ms in modes.items() for m in ms if m.name == "short period"]
    sp = [m for ms in modes.values() for m in ms if m.name == "short period"]
    dr = [m for ms in modes.values() for m in ms if m.name == "Dutch roll"]
    ph = [m for ms in modes.values() for m in ms if m.name == "phugoid"]
    roll = [m for ms in modes.values() for m in ms if m.name == "roll"]
    spiral = [m for ms in modes.values() for m in ms if m.name == "spiral"]
    sp_ok = all(0.35 <= m.damping <= 1.30 for m in sp)
    spiral_stable = all(m.time_constant_s > 0 for m in spiral)
    spiral_ok = all(m.time_constant_s > 0 or -m.time_constant_s >= 12.0 for m in spiral)
    cat_b = all(m.damping >= 0.08 and m.damping * m.frequency_rps >= 0.15 for m in dr)
    cat_a = all(m.damping >= 0.19 for m in dr)
    return "\n".join([
        "### Against MIL-F-8785C, Level 1, Class I (formation flight is Category A)", "",
        f"- Short period: ζ = {min(m.damping for m in sp):.2f}–{max(m.damping for m in sp):.2f} "
        f"(Level 1: 0.35–1.30) — {_met(sp_ok)}. The control anticipation parameter "
        f"ω²/(n/α) is {min(cap):.1f}–{max(cap):.1f} 1/(s² g/rad) against the Level 1 upper bound 3.6"
        + (": the short period is faster than the piloted-aircraft band, a band set for a pilot's "
           "perception that does not carry over to an autopilot, for which a fast, well-damped "
           "short period is what an inner g-loop wants." if max(cap) > 3.6 else "."),
        f"- Phugoid: ζ = {min(m.damping for m in ph):.2f}–{max(m.damping for m in ph):.2f} (≥ 0.04) — "
        f"{_met(all(m.damping >= 0.04 for m in ph))}.",
        f"- Roll: τ_R = {min(m.time_constant_s for m in roll):.3f}–{max(m.time_constant_s for m in roll):.3f} s "
        f"(≤ 1.0 s) — {_met(all(0 < m.time_constant_s <= 1.0 for m in roll))}.",
        f"- Spiral: {'stable' if spiral_stable else 'divergent'}, τ = "
        f"{min(m.time_constant_s for m in spiral):.0f}–{max(m.time_constant_s for m in spiral):.0f} s "
        f"(Level 1 allows a divergence doubling in ≥ 12 s) — {_met(spiral_ok)}.",
        f"- Dutch roll: ζ = {min(m.damping for m in dr):.3f}–{max(m.damping for m in dr):.3f}, "
        f"ω_n = {min(m.frequency_rps for m in dr):.1f}–{max(m.frequency_rps for m in dr):.1f} rad/s. "
        f"Category B (ζ ≥ 0.08, ζω ≥ 0.15): {_met(cat_b)}; Category A (ζ ≥ 0.19): {_met(cat_a)}"
        + ("" if cat_a else "; the rudder coordination loop adds the yaw damping, as on most small UAVs") + ".",
    ])


def main(argv: list[str] | None = None) -> int:
    """``python -m uavform.reporting.airframe_sheet``: the same as ``uavform airframe-sheet``."""
    from uavform.cli import main as cli  # noqa: PLC0415 (the command line owns the options)

    return cli(["airframe-sheet", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":
    raise SystemExit(main())


def _vlm_table(c) -> str:
    """The lifting-surface comparison (``airframes.vlm.Comparison``) as a data-sheet table."""
    rows = [[label, f"{ours:.4g}", f"{theirs:.4g}", f"{ours / theirs:.2f}" if theirs != 0 else "—"]
            for label, ours, theirs in c.rows]
    return md_table(["derivative", "formulas (`airframe.yaml`)", "lifting surface (VLM)", "ratio"], rows).rstrip("\n")
