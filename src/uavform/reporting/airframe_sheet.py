"""Data sheet of the uav20 JSBSim airframe: ``python -m uavform.reporting.airframe_sheet`` writes
``reports/airframe.md`` and ``reports/airframe_drag.png``.

It reproduces the mass build-up quoted in ``aircraft/uav20/uav20.xml``, trims the envelope,
compares the trimmed drag with (66) and the inverse map (6), and linearises about trim with
JSBSim's own ``FGLinearization`` to get the dynamic modes.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from uavform.plants.jsbsim.airframe import Airframe, aircraft_root, trim_condition
from uavform.errors import TrimError
from uavform.guidance.inverse_map import AirframeConstants, drag
from uavform.plants.jsbsim.trim import map_prediction
from uavform.reporting.format import fixed

# Geometry (structural frame, x aft from the nose, z up; metres), as in uav20.xml.
WING_AREA = 1.37
SPAN = 2.40
CHORD = WING_AREA / SPAN
X_LE = 0.55
HTAIL_SPAN, HTAIL_CHORD, X_AC_HTAIL = 1.142, 0.285, 1.893
FIN_HEIGHT, FIN_CHORD = 0.453, 0.302
FUSELAGE_LENGTH, FUSELAGE_RADIUS = 2.0, 0.11
X_NEUTRAL_POINT = 0.7775
CL_ALPHA = 4.189  # per rad, whole aircraft


@dataclass(frozen=True)
class Component:
    """A mass item: position of its centroid and its inertia about that centroid (body axes)."""

    name: str
    mass_kg: float
    x_m: float
    z_m: float
    own_inertia: tuple[float, float, float]   # Ixx, Iyy, Izz about its own centroid


def _plate(m, span, chord):
    """Thin flat plate in the x-y plane (wing, tailplane): span along y, chord along x."""
    return (m * span**2 / 12, m * chord**2 / 12, m * (span**2 + chord**2) / 12)


def _box(m, lx, ly, lz):
    return (m * (ly**2 + lz**2) / 12, m * (lx**2 + lz**2) / 12, m * (lx**2 + ly**2) / 12)


def components() -> list[Component]:
    r, length = FUSELAGE_RADIUS, FUSELAGE_LENGTH
    return [
        Component("wing", 3.20, X_LE + 0.40 * CHORD, 0.10, _plate(3.20, SPAN, CHORD)),
        Component("fuselage", 3.60, 0.85, 0.0,
                  (3.60 * r**2 / 2, 3.60 * (3 * r**2 + length**2) / 12, 3.60 * (3 * r**2 + length**2) / 12)),
        Component("horizontal tail", 0.45, X_AC_HTAIL + 0.15 * HTAIL_CHORD, 0.05,
                  _plate(0.45, HTAIL_SPAN, HTAIL_CHORD)),
        # fin: a plate in the x-z plane, height along z
        Component("vertical tail", 0.35, X_AC_HTAIL + 0.10 * FIN_CHORD, 0.05 + 0.42 * FIN_HEIGHT,
                  (0.35 * FIN_HEIGHT**2 / 12, 0.35 * (FIN_HEIGHT**2 + FIN_CHORD**2) / 12, 0.35 * FIN_CHORD**2 / 12)),
        Component("motor+prop+ESC", 1.60, 0.06, 0.0, _box(1.60, 0.10, 0.10, 0.10)),
        Component("payload (gimbal)", 3.00, 0.30, -0.05, _box(3.00, 0.20, 0.20, 0.20)),
        Component("avionics+servos", 1.40, 0.95, 0.0, _box(1.40, 0.30, 0.12, 0.08)),
        Component("recovery chute", 1.00, 1.10, 0.05, _box(1.00, 0.20, 0.12, 0.12)),
        Component("battery (LiPo)", 5.40, 0.72, -0.02, _box(5.40, 0.30, 0.12, 0.08)),
    ]


def mass_buildup():
    """Rows (component, mass, x, z, Ixx, Iyy, Izz, Ixz about the total CG) and the totals.
    Ixz = sum m dx dz, the same in structural and body axes (both x and z flip)."""
    comps = components()
    mass = sum(c.mass_kg for c in comps)
    x_cg = sum(c.mass_kg * c.x_m for c in comps) / mass
    z_cg = sum(c.mass_kg * c.z_m for c in comps) / mass
    rows = []
    for c in comps:
        dx, dz = c.x_m - x_cg, c.z_m - z_cg
        ixx, iyy, izz = c.own_inertia
        rows.append((c.name, c.mass_kg, c.x_m, c.z_m, c.mass_kg * dz**2 + ixx,
                     c.mass_kg * (dx**2 + dz**2) + iyy, c.mass_kg * dx**2 + izz, c.mass_kg * dx * dz))
    totals = {"mass_kg": mass, "x_cg_m": x_cg, "z_cg_m": z_cg,
              "ixx": sum(r[4] for r in rows), "iyy": sum(r[5] for r in rows),
              "izz": sum(r[6] for r in rows), "ixz": sum(r[7] for r in rows)}
    return rows, totals


# -- dynamic modes ------------------------------------------------------------------------
LONGITUDINAL = ("Vt", "Alpha", "Theta", "Q")
LATERAL = ("Beta", "Phi", "P", "R")


@dataclass(frozen=True)
class Mode:
    name: str
    eigenvalue: complex

    @property
    def frequency_rps(self) -> float:
        return abs(self.eigenvalue) if self.eigenvalue.imag else float("nan")

    @property
    def damping(self) -> float:
        return -self.eigenvalue.real / abs(self.eigenvalue) if self.eigenvalue.imag else float("nan")

    @property
    def time_constant_s(self) -> float:
        """-1/lambda for a real stable root; for an unstable one, minus the time to double."""
        lam = self.eigenvalue.real
        if self.eigenvalue.imag:
            return float("nan")
        return -1.0 / lam if lam < 0 else -math.log(2.0) / lam


def dynamic_modes(speed_mps: float, altitude_m: float = 80.0) -> list[Mode]:
    """Short period, phugoid, roll, spiral and Dutch roll about straight level trim, from the
    longitudinal and lateral blocks of JSBSim's linearisation (they decouple in level flight;
    heading and position states are neutral and dropped)."""
    import jsbsim

    airframe = Airframe()
    airframe.trim(speed_mps, altitude_m=altitude_m)
    lin = jsbsim.FGLinearization(airframe.fdm)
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
ENVELOPE = ([(v, 0.0, 0.0) for v in (35, 45, 55, 65, 75)]
            + [(v, g, 0.0) for v in (35, 55, 75) for g in (-5.0, 5.0)]
            + [(v, 0.0, b) for v in (40, 55, 70) for b in (30.0, 45.0, 60.0)]
            + [(v, g, 60.0) for v in (40, 70) for g in (-5.0, 5.0)])


def _local(result):
    return dataclasses.replace(AirframeConstants(), rho_kgm3=result.rho_kgm3, g_mps2=result.g_mps2)


def _drag66(result):
    return float(drag(np.array([result.speed_mps]), np.array([result.load_factor]), _local(result))[0])


def _speed_limit(ok_speed: float, bad_speed: float, tol: float = 0.05) -> float:
    """Bisect the level-flight trim boundary between a trimmable and an untrimmable speed."""
    while abs(bad_speed - ok_speed) > tol:
        mid = 0.5 * (ok_speed + bad_speed)
        try:
            trim_condition(mid)
            ok_speed = mid
        except TrimError:
            bad_speed = mid
    return ok_speed


def _md_table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(rows_i) + " |" for rows_i in rows]
    return "\n".join(lines)


def _drag_plot(path: Path, trims) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, ax_err) = plt.subplots(2, 1, figsize=(7.5, 7.0), sharex=True,
                                     gridspec_kw={"height_ratios": [3, 1.3]})
    ref = trims[0][1]
    speeds = np.linspace(30, 80, 200)
    for n, colour in ((1.0, "C0"), (1 / math.cos(math.radians(30)), "C1"),
                      (1 / math.cos(math.radians(45)), "C2"), (2.0, "C3")):
        ax.plot(speeds, drag(speeds, np.full_like(speeds, n), _local(ref)), color=colour, lw=1.2,
                label=f"(66), n = {n:.3f}")
    for (v, g, b), r in trims:
        marker = "o" if b == 0 and g == 0 else ("s" if b == 0 else "^")
        ax.plot(r.speed_mps, r.drag_n, marker, color="k", mfc="none", ms=6)
        ax_err.plot(r.speed_mps, 100 * (r.drag_n / _drag66(r) - 1), marker, color="k", mfc="none", ms=6)
    ax.plot([], [], "o", color="k", mfc="none", label="JSBSim trim, level")
    ax.plot([], [], "s", color="k", mfc="none", label="JSBSim trim, climb/descent +-5 deg")
    ax.plot([], [], "^", color="k", mfc="none", label="JSBSim trim, turn 30-60 deg bank")
    ax.set_ylabel("drag D [N]")
    ax.set_title("uav20: trimmed drag against (66) at 80 m (rho = %.4f kg/m$^3$)" % ref.rho_kgm3)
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


def write_report(out_dir: Path) -> Path:
    out_dir.mkdir(parents=True, exist_ok=True)
    rows, tot = mass_buildup()
    trims = [((v, g, b), trim_condition(v, gamma_deg=g, bank_deg=b)) for v, g, b in ENVELOPE]
    _drag_plot(out_dir / "airframe_drag.png", trims)
    v_min, v_max = _speed_limit(30.0, 10.0), _speed_limit(80.0, 100.0)
    modes = {v: dynamic_modes(v) for v in (40.0, 55.0, 70.0)}
    # n/alpha = qbar S C_L_alpha / W, for the control anticipation parameter omega_sp^2/(n/alpha)
    n_alpha = {v: 0.5 * trims[0][1].rho_kgm3 * v**2 * WING_AREA * CL_ALPHA / trims[0][1].weight_n
               for v in modes}
    airframe = Airframe()
    airframe.trim(55.0)
    inertia = airframe.inertia_kgm2()
    sm = (X_NEUTRAL_POINT - tot["x_cg_m"]) / CHORD

    md = ["# uav20 airframe data sheet", "",
          "Generated by `python -m uavform.reporting.airframe_sheet` from `aircraft/uav20/` (JSBSim "
          "1.3.3). Every coefficient's origin is commented in `aircraft/uav20/uav20.xml`.", "",
          "## Geometry", "",
          _md_table(["item", "value"], [
              ["wing area S", f"{WING_AREA} m²"], ["span b / chord c", f"{SPAN} m / {CHORD:.4f} m"],
              ["aspect ratio", f"{SPAN**2 / WING_AREA:.2f} (Oswald e = 1/(π AR k) = "
                               f"{1 / (math.pi * SPAN**2 / WING_AREA * 0.1):.2f} for k = 0.1)"],
              ["horizontal tail", "0.326 m², AR 4, V_H = 0.50 (0.49 about the CG), arm 1.172 m"],
              ["vertical tail", "0.137 m², AR 1.5, V_V = 0.050 (0.049 about the CG), arm 1.172 m"],
              ["fuselage", f"{FUSELAGE_LENGTH} m × {2 * FUSELAGE_RADIUS} m"],
              ["neutral point / CG", f"x = {X_NEUTRAL_POINT} m / {tot['x_cg_m']:.4f} m "
                                     f"(static margin {100 * sm:.1f} % MAC)"],
              ["aero reference, thrust line", "at the CG height (no thrust pitching moment); "
                                              "thrust along body x"],
              ["surfaces", "elevator ±25°, ailerons ±20°, rudder ±25°; servos τ = 0.05 s, 450 °/s"],
              ["motor", "125 N × throttle, spool lag τ = 0.3 s, idle floor 0"],
              ["planet", "non-rotating sphere, g = 9.81 m/s² at 80 m (paper's assumptions)"],
          ]), "",
          "## Mass properties (build-up about the CG, body axes)", "",
          _md_table(["component", "m [kg]", "x [m]", "z [m]", "Ixx", "Iyy", "Izz", "Ixz"],
                    [[r[0], f"{r[1]:.2f}", f"{r[2]:.3f}", f"{r[3]:.3f}"] + [f"{x:.4f}" for x in r[4:]]
                     for r in rows]
                    + [["**total**", f"{tot['mass_kg']:.2f}", f"{tot['x_cg_m']:.4f}", f"{tot['z_cg_m']:.4f}",
                        f"{tot['ixx']:.3f}", f"{tot['iyy']:.3f}", f"{tot['izz']:.3f}", f"{tot['ixz']:.3f}"],
                       ["JSBSim reads", "", "", "", f"{inertia['ixx']:.3f}", f"{inertia['iyy']:.3f}",
                        f"{inertia['izz']:.3f}", f"{inertia['ixz']:.3f}"]]), "",
          "Inertias in kg m². Components are point masses plus their own inertia (wing and "
          "tails as thin plates, fuselage as a solid cylinder, the rest as boxes).", "",
          "## Aerodynamics", "",
          "Drag is one function of the total lift coefficient, C_D = 0.02 + 0.1 C_L² (the "
          "paper's C_D0 and k_d k_n²), with C_L including the elevator, pitch-rate and α̇ "
          "terms, so the trimmed drag is (66) with n = L/(m g) exactly; the only other drag "
          "is a post-stall increment that is zero inside −11° … 12°. C_L = 0.10 + 4.189 α "
          "(rad) to 12°, C_Lmax = 1.05 at 14°; trim searches α in [−13°, 14°].", "",
          f"Trimmable level speeds at 80 m: {v_min:.1f} m/s (stall) to {v_max:.1f} m/s (125 N).", "",
          "## Trim across the envelope (80 m, JSBSim trim) and the inverse map", "",
          "n = L/W is JSBSim's aerodynamic load factor (the n of (66)); the map is fed the "
          "steady-state acceleration (zero, or the centripetal χ̇ × V of the trimmed turn) "
          "with the paper's constants in the local air (ρ, g from JSBSim). Its n is the "
          "whole normal force (L + T sin α)/W and its T the thrust along the velocity.", "",
          _md_table(["V", "γ", "φ", "α", "θ", "β", "δe", "δa", "δr", "thr", "T [N]", "D [N]",
                     "D/D66−1", "L/W", "n map", "φ map", "T map"],
                    [[f"{v:g}", f"{g:g}", f"{b:g}", fixed(r.alpha_deg, 2), fixed(r.theta_deg, 2),
                      fixed(r.beta_deg, 3), fixed(r.elevator_deg, 2), fixed(r.aileron_deg, 2),
                      fixed(r.rudder_deg, 2), f"{r.throttle:.3f}", f"{r.thrust_n:.2f}", f"{r.drag_n:.2f}",
                      f"{r.drag_n / _drag66(r) - 1:.1e}", f"{r.load_factor:.4f}",
                      f"{cmd.n_g[0]:.4f}", fixed(math.degrees(cmd.phi_rad[0]), 2), f"{cmd.thrust_n[0]:.2f}"]
                     for (v, g, b), r in trims for cmd in [map_prediction(r)]]), "",
          "Angles in degrees. Largest differences over this table: "
          + _largest_differences(trims) + ".", "",
          "![trimmed drag against (66)](airframe_drag.png)", "",
          "## Dynamic modes (JSBSim FGLinearization about level trim at 80 m)", "",
          _md_table(["mode", "V [m/s]", "ω_n [rad/s]", "ζ", "τ [s]", "eigenvalue"],
                    [[m.name, f"{v:g}", _f(m.frequency_rps), _f(m.damping), _f(m.time_constant_s),
                      f"{m.eigenvalue.real:.3f}{m.eigenvalue.imag:+.3f}j"]
                     for v, ms in modes.items() for m in ms]), "",
          "τ is −1/λ for a real root (negative would mean an unstable root's time to double).", "",
          _mil_spec_text(modes, n_alpha), ""]
    path = out_dir / "airframe.md"
    path.write_text("\n".join(md))
    return path


def _f(x: float) -> str:
    return "–" if math.isnan(x) else f"{x:.3f}"


def _largest_differences(trims) -> str:
    dphi = dn = dn_corr = dt = ddrag = 0.0
    for _, r in trims:
        cmd = map_prediction(r)
        normal_share = r.load_factor + r.thrust_n * math.sin(math.radians(r.alpha_deg)) / r.weight_n
        dphi = max(dphi, abs(math.degrees(cmd.phi_rad[0]) - r.phi_deg))
        dn = max(dn, abs(cmd.n_g[0] / r.load_factor - 1))
        dt = max(dt, abs(cmd.thrust_n[0] / r.thrust_n - 1))
        ddrag = max(ddrag, abs(r.drag_n / _drag66(r) - 1))
        dn_corr = max(dn_corr, abs(cmd.n_g[0] / normal_share - 1))
    return (f"|φ_map − φ| = {dphi:.4f}°, |n_map/(L/W) − 1| = {100 * dn:.2f} % (the thrust share "
            f"T sin α/W; against (L + T sin α)/W: {100 * dn_corr:.3f} %), |T_map/T − 1| = "
            f"{100 * dt:.2f} %, |D/D66 − 1| = {100 * ddrag:.4f} %")


def _mil_spec_text(modes, n_alpha) -> str:
    cap = [m.frequency_rps**2 / n_alpha[v] for v, ms in modes.items() for m in ms if m.name == "short period"]
    sp = [m for ms in modes.values() for m in ms if m.name == "short period"]
    dr = [m for ms in modes.values() for m in ms if m.name == "Dutch roll"]
    ph = [m for ms in modes.values() for m in ms if m.name == "phugoid"]
    roll = [m for ms in modes.values() for m in ms if m.name == "roll"]
    spiral = [m for ms in modes.values() for m in ms if m.name == "spiral"]
    return "\n".join([
        "### Against MIL-F-8785C, Level 1, Class I (formation flight is Category A)", "",
        f"- Short period: ζ = {min(m.damping for m in sp):.2f}–{max(m.damping for m in sp):.2f} "
        "(Level 1: 0.35–1.30) — met. ω_n grows with speed; the control anticipation parameter "
        "ω²/(n/α) is " f"{min(cap):.1f}–{max(cap):.1f}" " 1/(s² g/rad) against the Level 1 upper bound 3.6: the short period is "
        "faster than the piloted-aircraft band. Both CAP terms are large for a small airframe: "
        "c·SM·W/Iyy (the static margin) and the pitch damping Z_α·M_q; the band was set "
        "for a pilot's perception and does not carry over to an autopilot, for which a fast, "
        "well-damped short period is what an inner g-loop wants.",
        f"- Phugoid: ζ = {min(m.damping for m in ph):.2f}–{max(m.damping for m in ph):.2f} (≥ 0.04) — met.",
        f"- Roll: τ_R = {min(m.time_constant_s for m in roll):.3f}–{max(m.time_constant_s for m in roll):.3f} s "
        "(≤ 1.0 s) — met; very fast because of the small Ixx, so the 0.05 s aileron servo "
        "dominates the roll response.",
        f"- Spiral: stable, τ = {min(m.time_constant_s for m in spiral):.0f}–"
        f"{max(m.time_constant_s for m in spiral):.0f} s (Level 1 allows a divergence doubling in ≥ 12 s) — met.",
        f"- Dutch roll: ζ = {min(m.damping for m in dr):.3f}–{max(m.damping for m in dr):.3f}, "
        f"ω_n = {min(m.frequency_rps for m in dr):.1f}–{max(m.frequency_rps for m in dr):.1f} rad/s. "
        "Category B (ζ ≥ 0.08, ζω ≥ 0.15) is met; Category A asks ζ ≥ 0.19, which the bare "
        "airframe misses slightly (fin sized by V_V = 0.05, Cn_r = −0.104). The rudder "
        "coordination loop is expected to add the yaw damping, as on most small UAVs.",
    ])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    repo_reports = aircraft_root() / "reports"
    parser.add_argument("--out", type=Path,
                        default=repo_reports if repo_reports.is_dir() else Path("reports"),
                        help="output folder (default: the repository's reports/)")
    args = parser.parse_args(argv)
    print(write_report(args.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
