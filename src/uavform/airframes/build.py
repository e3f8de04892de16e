"""Generate an airframe's JSBSim files from its parameter file (``uavform airframe build``).

``aircraft/<name>/airframe.yaml`` -> ``<name>.xml`` (metrics, mass balance, propulsion, FCS,
aerodynamics, each derived coefficient with its formula and value in a comment; the template
``model_template.xml`` beside this module, filled by :func:`model_xml`),
``Engines/motor.xml`` and ``Engines/direct.xml``, and ``Systems/autopilot.xml`` (the shared
inner-loop template, ``autopilot_template.xml`` beside this module, filled with the
airframe's constants and gains). The output is a pure function of the parameter file: the
same file gives the same bytes, so a test can compare the committed XML with a fresh build.
"""

from __future__ import annotations

import math
from pathlib import Path
from string import Template

from uavform.config.constants import PAPER_LIMITS
from uavform.plants.jsbsim import properties as props
from uavform.airframes import published
from uavform.airframes.params import PARAMETER_FILE, AirframeParams, Derived, derive, load_params, munk_k2_minus_k1
from uavform.plants.jsbsim.properties import M_PER_FT as FT_TO_M
from uavform.plants.jsbsim.properties import N_PER_LBF as LBF_TO_N
from uavform.plants.jsbsim.properties import PSF_PER_PA as PA_TO_PSF

TEMPLATE = Path(__file__).with_name("autopilot_template.xml")
MODEL_TEMPLATE = Path(__file__).with_name("model_template.xml")  # <name>.xml, filled by model_xml
WATT_PER_HP, FTLBF_S_PER_HP = 745.7, 550.0   # JSBSim's direct thruster: lbf = W throttle / 745.7 * 550


def _g(x: float, digits: int = 5) -> str:
    """A coefficient with ``digits`` significant digits (no trailing noise, always readable)."""
    text = f"{x:.{digits}g}"
    return "0.0" if text in ("0", "-0") else text


def _f(x: float, decimals: int = 4) -> str:
    text = f"{x:.{decimals}f}"
    return text[1:] if text.startswith("-") and float(text) == 0 else text


def air_density(altitude_m: float) -> float:
    """ISA troposphere density [kg/m3] (the standard atmosphere JSBSim uses)."""
    t = 288.15 - 0.0065 * altitude_m
    return 1.225 * (t / 288.15) ** 4.255876


def _alpha_table(points: list[tuple[float, float]], indent: str) -> str:
    return "\n".join(f"{indent}{math.radians(a):8.4f}  {value:8.4f}" for a, value in points)


def _planet_xml(p: AirframeParams) -> str:
    """The template's PLANET block (comment and element) for ``p``."""
    text = MODEL_TEMPLATE.read_text()
    block = text[text.index("  <!--\n    PLANET"):text.index("</planet>") + len("</planet>")]
    return Template(block).substitute(
        p_planet_radius_m=f"{p.planet.radius_m:.0f}", p_planet_g_mps2=f"{p.planet.g_mps2:g}",
        p_planet_g_altitude_m=f"{p.planet.g_altitude_m:g}", radius_ft=f"{p.planet.radius_m / FT_TO_M:.5f}",
        gm_ft3=f"{p.planet.g_mps2 * (p.planet.radius_m + p.planet.g_altitude_m) ** 2 / FT_TO_M**3:.7e}")


def model_xml(d: Derived) -> str:
    """The airframe's ``<name>.xml``."""
    p: AirframeParams = d.params
    v = d.values
    if p.published:
        refs = "\n".join(f'    <reference refID="{r.id}" author="{r.author}" title="{r.title}" date="{r.date}"/>'
                         for r in p.references)
        return published.model_xml(d, envelope_xml(p), refs, _planet_xml(p))
    a, s, m, mo = p.aerodynamics, p.surfaces, p.mass, p.motor
    w, ht, vt, fu = p.geometry.wing, p.geometry.horizontal_tail, p.geometry.vertical_tail, p.geometry.fuselage
    name = p.name
    radius_ft = p.planet.radius_m / FT_TO_M
    gm_ft3 = p.planet.g_mps2 * (p.planet.radius_m + p.planet.g_altitude_m) ** 2 / FT_TO_M**3
    refs = "\n".join(f'    <reference refID="{r.id}" author="{r.author}" title="{r.title}" date="{r.date}"/>'
                     for r in p.references)
    lo, hi = a.linear_alpha_deg
    lift_points = ([pt for pt in a.stall_lift if pt[0] < lo]
                   + [(lo, a.cl0 + v["CL_alpha"] * math.radians(lo)), (hi, a.cl0 + v["CL_alpha"] * math.radians(hi))]
                   + [pt for pt in a.stall_lift if pt[0] > hi])
    drag_points = ([pt for pt in a.stall_drag if pt[0] < lo] + [(lo, 0.0), (hi, 0.0)]
                   + [pt for pt in a.stall_drag if pt[0] > hi])
    hold = math.radians(a.cm_alpha_hold_deg)
    cm_hold = -v["Cm_alpha"] * hold
    mass_rows = "\n".join(
        f"      {r.name:<17}{r.mass_kg:6.2f}   {r.x_m:.3f}  {r.z_m:6.3f}   {r.ixx:.4f}  {r.iyy:.4f}  "
        f"{r.izz:.4f}  {r.ixz:7.4f}" for r in d.mass_rows)
    ixx_note = ("" if m.ixx_factor == 1.0 else
                f"\n    Ixx written below = {m.ixx_factor:g} x the build-up's {v['ixx_buildup']:.3f} (mass.ixx_factor).")
    kx = 2 * math.sqrt(v["ixx"] / v["mass"]) / v["b"]
    ky = 2 * math.sqrt(v["iyy"] / v["mass"]) / v["L_f"]
    kz = 2 * math.sqrt(v["izz"] / v["mass"]) / ((v["b"] + v["L_f"]) / 2)
    de, da, dr = (math.radians(x.max_deg) for x in (s.elevator, s.aileron, s.rudder))
    lag = 1 / s.servo.tau_s
    rate = math.radians(s.servo.rate_dps)
    spool = 1 / mo.spool_tau_s
    z_cg = v["z_cg"]
    return Template(MODEL_TEMPLATE.read_text()).substitute({
        "name": f"{name}",
        "wrap_p_description_6": f"{_wrap(p.description, 6)}",
        "refs": f"{refs}",
        "p_planet_radius_m": f"{p.planet.radius_m:.0f}",
        "p_planet_g_mps2": f"{p.planet.g_mps2:g}",
        "p_planet_g_altitude_m": f"{p.planet.g_altitude_m:g}",
        "radius_ft": f"{radius_ft:.5f}",
        "gm_ft3": f"{gm_ft3:.7e}",
        "s": f"{v['S']:g}",
        "b": f"{v['b']:.2f}",
        "c": f"{v['c']:.4f}",
        "ar": f"{v['AR']:.2f}",
        "w_x_le_m": f"{w.x_le_m:g}",
        "w_z_m": f"{w.z_m:g}",
        "w_dihedral_deg": f"{w.dihedral_deg:g}",
        "a_k": f"{a.k:g}",
        "e_oswald": f"{v['e_oswald']:.2f}",
        "note_p_wing_6": f"{_note(p, 'wing', 6)}",
        "ht_volume": f"{ht.volume:g}",
        "ht_arm_m": f"{ht.arm_m:g}",
        "s_h": f"{v['S_h']:.4f}",
        "ht_aspect_ratio": f"{ht.aspect_ratio:g}",
        "b_h": f"{v['b_h']:.3f}",
        "c_h": f"{v['c_h']:.3f}",
        "x_ac_h": f"{v['x_ac_h']:.3f}",
        "l_t": f"{v['l_t']:.3f}",
        "note_p_horizontal_tail_6": f"{_note(p, 'horizontal_tail', 6)}",
        "vt_volume": f"{vt.volume:g}",
        "vt_arm_m": f"{vt.arm_m:g}",
        "s_v": f"{v['S_v']:.4f}",
        "vt_aspect_ratio": f"{vt.aspect_ratio:g}",
        "h_v": f"{v['h_v']:.3f}",
        "c_v": f"{v['c_v']:.3f}",
        "l_v": f"{v['l_v']:.3f}",
        "z_v": f"{v['z_v']:.3f}",
        "fu_length_m": f"{fu.length_m:g}",
        "fu_diameter_m": f"{fu.diameter_m:g}",
        "a_w": f"{v['a_w']:.4g}",
        "w_airfoil_efficiency": f"{w.airfoil_efficiency:g}",
        "a_h": f"{v['a_h']:.4g}",
        "de_da": f"{v['de_da']:.3f}",
        "ht_efficiency": f"{ht.efficiency:g}",
        "cl_alpha": f"{v['CL_alpha']:.4g}",
        "cm_alpha_fus_formula": (
            f"2 (k2 - k1) Vol_f /(c S) (Munk's slender body, k2 - k1 = "
            f"{munk_k2_minus_k1(fu.length_m / fu.diameter_m):.3f} at fineness {fu.length_m / fu.diameter_m:.2f})"
            if fu.cm_alpha_kf_per_deg is None else
            f"K_f w_f^2 L_f /(c S) (Raymer eq. 16.25, K_f = {fu.cm_alpha_kf_per_deg:g}/deg)"),
        "cl_q_wing_4": f"{_g(v['CL_q_wing'], 4)}",
        "cl_q_tail_4": f"{_g(v['CL_q_tail'], 4)}",
        "cl_r_0_3": f"{_g(v['Cl_r_0'], 3)}",
        "cl_r_0": f"{_g(v['Cl_r_0'])}",
        "cl_r_per_cl": f"{_g(v['Cl_r_per_CL'])}",
        "cl_r_per_cl_3": f"{_g(v['Cl_r_per_CL'], 3)}",
        "cl_r_wing_per_cl_3": f"{_g(v['Cl_r_wing_per_CL'], 3)}",
        "cl_beta_dihedral_per_rad_3": f"{_g(v['Cl_beta_dihedral_per_rad'], 3)}",
        "cm_alpha_fus": f"{v['Cm_alpha_fus']:.3f}",
        "h_n": f"{v['h_n']:.3f}",
        "x_np": f"{v['x_np']:.4f}",
        "x_cg_c_w_x_le_m_c": f"{v['x_cg'] / v['c'] - w.x_le_m / v['c']:.3f}",
        "x_cg": f"{v['x_cg']:.4f}",
        "x_100_a_static_margin": f"{100 * a.static_margin:g}",
        "b_2": f"{v['b']:g}",
        "l_t_2": f"{v['l_t']:.4f}",
        "l_v_2": f"{v['l_v']:.4f}",
        "z_cg": f"{z_cg:.4f}",
        "mass": f"{v['mass']:g}",
        "mass_rows": f"{mass_rows}",
        "mass_2": f"{v['mass']:5.2f}",
        "ixx_buildup": f"{v['ixx_buildup']:.4f}",
        "iyy": f"{v['iyy']:.4f}",
        "izz": f"{v['izz']:.4f}",
        "ixz": f"{v['ixz']:7.4f}",
        "kx": f"{kx:.2f}",
        "ky": f"{ky:.2f}",
        "kz": f"{kz:.2f}",
        "ixx_note": f"{ixx_note}",
        "ixx": f"{v['ixx']:.4f}",
        # JSBSim's <ixz> is minus the product of inertia (model_template.xml's MASS comment)
        "ixz_2": f"{-v['ixz']:.4f}",
        "mo_x_m": f"{mo.x_m:g}",
        "envelope_xml_p": f"{envelope_xml(p)}",
        "s_servo_tau_s": f"{s.servo.tau_s:g}",
        "lag": f"{lag:g}",
        "s_servo_rate_dps": f"{s.servo.rate_dps:g}",
        "note_p_servo_4_inline_true": f"{_note(p, 'servo', 4, inline=True)}",
        "mo_spool_tau_s": f"{mo.spool_tau_s:g}",
        "s_elevator_max_deg": f"{s.elevator.max_deg:g}",
        "s_aileron_max_deg": f"{s.aileron.max_deg:g}",
        "s_rudder_max_deg": f"{s.rudder.max_deg:g}",
        "mo_thrust_max_n": f"{mo.thrust_max_n:g}",
        "de": f"{de:.5f}",
        "rate": f"{rate:.4f}",
        "de_2": f"{-de:.5f}",
        "da": f"{da:.5f}",
        "da_2": f"{-da:.5f}",
        "dr": f"{dr:.5f}",
        "dr_2": f"{-dr:.5f}",
        "spool": f"{spool:.4f}",
        "a_cd0": f"{a.cd0:g}",
        "lo": f"{lo:g}",
        "hi": f"{hi:g}",
        "a_alpha_limits_deg_0": f"{a.alpha_limits_deg[0]:g}",
        "a_alpha_limits_deg_1": f"{a.alpha_limits_deg[1]:g}",
        "a_cl0": f"{a.cl0:g}",
        "note_p_lift_13": f"{_note(p, 'lift', 13)}",
        "alpha_table_lift_points": f'{_alpha_table(lift_points, "            ")}',
        "cl_q_4": f"{_g(v['CL_q'], 4)}",
        "v_h_cg": f"{v['V_H_cg']:.3f}",
        "cl_q": f"{_g(v['CL_q'])}",
        "cl_alphadot_4": f"{_g(v['CL_alphadot'], 4)}",
        "cl_alphadot": f"{_g(v['CL_alphadot'])}",
        "cl_de_3": f"{_g(v['CL_de'], 3)}",
        "s_elevator_effectiveness": f"{s.elevator.effectiveness:g}",
        "cl_de": f"{_g(v['CL_de'])}",
        "alpha_table_drag_points": f'{_alpha_table(drag_points, "            ")}',
        "cy_beta_3": f"{_g(v['CY_beta'], 3)}",
        "cy_beta_v_3": f"{_g(v['CY_beta_v'], 3)}",
        "a_v": f"{v['a_v']:.4g}",
        "vt_end_plate_factor": f"{vt.end_plate_factor:g}",
        "eta_v": f"{v['eta_v']:.3f}",
        "cy_beta_f_3": f"{_g(v['CY_beta_f'], 3)}",
        "cy_beta": f"{_g(v['CY_beta'])}",
        "cy_p_3": f"{_g(v['CY_p'], 3)}",
        "cy_p": f"{_g(v['CY_p'])}",
        "cy_r_3": f"{_g(v['CY_r'], 3)}",
        "cy_r": f"{_g(v['CY_r'])}",
        "cy_dr_3": f"{_g(v['CY_dr'], 3)}",
        "s_rudder_effectiveness": f"{s.rudder.effectiveness:g}",
        "cy_dr": f"{_g(v['CY_dr'])}",
        "cl_beta_3": f"{_g(v['Cl_beta'], 3)}",
        "cl_beta_dihedral_3": f"{_g(v['Cl_beta_dihedral'], 3)}",
        "cl_beta_wing_position_3": f"{_g(v['Cl_beta_wing_position'], 3)}",
        "cl_beta_fin_3": f"{_g(v['Cl_beta_fin'], 3)}",
        "cl_beta": f"{_g(v['Cl_beta'])}",
        "cl_p_3": f"{_g(v['Cl_p'], 3)}",
        "a_roll_damping_wing": f"{a.roll_damping_wing:g}",
        "a_roll_damping_horizontal_tail": f"{a.roll_damping_horizontal_tail:g}",
        "cl_p_fin_2": f"{_g(v['Cl_p_fin'], 2)}",
        "cl_p": f"{_g(v['Cl_p'])}",
        "cl_r_fin_3": f"{_g(v['Cl_r_fin'], 3)}",
        "cl_r_fin": f"{_g(v['Cl_r_fin'])}",
        "cl_da": f"{_g(v['Cl_da'])}",
        "cl_dr_3": f"{_g(v['Cl_dr'], 3)}",
        "cl_dr": f"{_g(v['Cl_dr'])}",
        "cm0_3": f"{_g(v['Cm0'], 3)}",
        "a_cl_zero_elevator": f"{a.cl_zero_elevator:g}",
        "cm0": f"{_g(v['Cm0'])}",
        "a_static_margin": f"{a.static_margin:g}",
        "cm_alpha_4": f"{_g(v['Cm_alpha'], 4)}",
        "a_cm_alpha_hold_deg": f"{a.cm_alpha_hold_deg:g}",
        "hold": f"{-hold:.4f}",
        "cm_hold": f"{cm_hold:.5f}",
        "hold_2": f"{hold:.4f}",
        "cm_hold_2": f"{-cm_hold:.5f}",
        "a_pitch_damping_factor": f"{a.pitch_damping_factor:g}",
        "cm_q_4": f"{_g(v['Cm_q'], 4)}",
        "cm_q": f"{_g(v['Cm_q'])}",
        "cm_alphadot_4": f"{_g(v['Cm_alphadot'], 4)}",
        "cm_alphadot": f"{_g(v['Cm_alphadot'])}",
        "cm_de_3": f"{_g(v['Cm_de'], 3)}",
        "cm_de": f"{_g(v['Cm_de'])}",
        "cn_beta_3": f"{_g(v['Cn_beta'], 3)}",
        "cn_beta_fin_3": f"{_g(v['Cn_beta_fin'], 3)}",
        "v_v_cg": f"{v['V_V_cg']:.4f}",
        "cn_beta_fus_3": f"{_g(v['Cn_beta_fus'], 3)}",
        "vol_f": f"{v['vol_f']:.4f}",
        "cn_beta": f"{_g(v['Cn_beta'])}",
        "cn_p_per_cl": f"{_g(v['Cn_p_per_CL'])}",
        "a_wing_yaw_damping": f"{a.wing_yaw_damping:g}",
        "cn_r_3": f"{_g(v['Cn_r'], 3)}",
        "cn_r": f"{_g(v['Cn_r'])}",
        "a_adverse_yaw_k": f"{a.adverse_yaw_k:g}",
        "cn_da_per_cl_3": f"{_g(v['Cn_da_per_CL'], 3)}",
        "cn_da_per_cl": f"{_g(v['Cn_da_per_CL'])}",
        "cn_dr_3": f"{_g(v['Cn_dr'], 3)}",
        "cn_dr": f"{_g(v['Cn_dr'])}",
    })


def _note(p: AirframeParams, key: str, indent: int, inline: bool = False) -> str:
    """The parameter file's free-text note for ``key``, wrapped into a comment."""
    text = p.notes.get(key)
    if not text:
        return ""
    if inline:
        return f" ({text})"
    return "\n" + " " * indent + _wrap(text, indent)


def _wrap(text: str, indent: int, width: int = 92) -> str:
    words, lines, line = text.split(), [], ""
    for word in words:
        if line and len(line) + 1 + len(word) > width - indent:
            lines.append(line)
            line = word
        else:
            line = f"{line} {word}" if line else word
    lines.append(line)
    return ("\n" + " " * indent).join(lines)


def envelope(p: AirframeParams, source: str = "") -> props.Envelope:
    """What the airframe declares it can take: its ``limits`` and its motor's thrust."""
    return props.Envelope(n_g_max=p.limits.n_g_max, n_g_min=p.limits.n_g_min,
                          bank_max_deg=p.limits.bank_max_deg, thrust_max_n=p.motor.thrust_max_n,
                          source=source or f"{p.name} {PARAMETER_FILE}")


def envelope_xml(p: AirframeParams) -> str:
    """The ENVELOPE block of ``<name>.xml``: the declarations uavform checks scenarios against."""
    e = envelope(p)
    values = dict(zip(props.ENVELOPE_PROPERTIES, (e.n_g_max, e.n_g_min, e.bank_max_deg, e.thrust_max_n)))
    lines = "\n".join(f'    <property value="{prop.to_jsbsim(value):g}">{prop.name}</property>'
                      for prop, value in values.items())
    return f"""  <!--
    ENVELOPE: what this airframe can take, from the limits and motor sections of airframe.yaml.
    uavform reads these properties from this file when it loads a scenario and refuses limits
    beyond them (limits.n_g_max, n_g_min, bank_max_deg, thrust_max_n); within them the
    autopilot flies the scenario's limits (ap/limit/*, Systems/autopilot.xml). Stall is not
    declared: it is the C_L(alpha) table below, watched in flight.
      envelope/ng-max, ng-min [g]   limit load factors of the structure
      envelope/bank-max-deg [deg]   the largest wind-axis bank the autopilot is shown to hold
      envelope/thrust-max-n [N]     the motor's full-throttle thrust
  -->
  <system name="{p.name}-envelope">
{lines}
  </system>"""


def motor_xml(d: Derived) -> str:
    """``Engines/motor.xml``: an electric engine whose power gives ``thrust_max_n`` at full throttle."""
    p = d.params
    t_lbf = p.motor.thrust_max_n / LBF_TO_N
    power = t_lbf * WATT_PER_HP / FTLBF_S_PER_HP
    return f"""<?xml version="1.0"?>
<!-- GENERATED by `uavform airframe build {p.name}` from airframe.yaml (motor).
     Electric motor of the {p.name}. With the 'direct' thruster JSBSim turns the engine power
     into thrust as  thrust[lbf] = power[W] * throttle / 745.7 * 550,  so the power below is
     chosen to give exactly {p.motor.thrust_max_n:g} N ({t_lbf:.4f} lbf) at full throttle:
       P = {t_lbf:.4f} lbf * 745.7 / 550 = {power:.3f} W   (a scale factor, not the shaft power).
     Idle floor: 0 (an electric motor can stop). Spool-up/down dynamics are not here but in
     the FCS throttle actuator (first-order lag, time constant {p.motor.spool_tau_s:g} s), which JSBSim
     bypasses during trim. -->
<electric_engine name="{p.name}-motor">
  <power unit="WATTS"> {power:.3f} </power>
</electric_engine>
"""


DIRECT_XML = """<?xml version="1.0"?>
<!-- Thrust equals the power the engine hands over (see motor.xml): no propeller map, so
     thrust is exactly linear in throttle and the propeller dynamics live in the FCS. -->
<direct name="direct"/>
"""


# The scheduled gains: (template name, Gains field, unit note, scaled by qbar_ref / qbar)
SCHEDULED = (
    ("ng-ff", "ng_ff", "elevator norm per g", True),
    ("ng-model-length-ft", "ng_model_length_m", "ft: reference-model time constant x V", False),
    ("ng-kp", "ng_kp", "elevator norm per g", True),
    ("ng-ki", "ng_ki", "elevator norm per g s", True),
    ("pitch-damp", "pitch_damp", "elevator norm per rad/s", True),
    ("bank-kp", "bank_kp", "roll-rate cmd per rad of bank error, 1/s", False),
    ("roll-rate-max", "roll_rate_max_rps", "rad/s: min(envelope.roll_rate_max_dps, what the rudder coordinates)", False),
    ("roll-kp", "roll_kp", "aileron norm per rad/s", True),
    ("bank-ki", "bank_ki", "aileron norm per rad s", True),
    ("yaw-damp", "yaw_damp", "rudder norm per rad/s", True),
    ("beta-kp", "beta_kp", "rudder norm per rad", True),
    ("beta-ki", "beta_ki", "rudder norm per rad s", True),
)


def _gain_value(gains, field: str) -> float:
    value = getattr(gains, field)
    return value / FT_TO_M if field == "ng_model_length_m" else value


def gain_xml(speeds, qbar_psf, gains) -> tuple[str, str]:
    """The scheduled gains as XML: constant ``<property>`` lines for one design point (hand
    gains), else an FCS channel of tables over the sensed qbar (JSBSim holds a table's end
    values outside its range)."""
    if len(gains) == 1:
        lines = [f'  <property value="{_g(_gain_value(gains[0], f), 3)}">ap/gain/{n}</property>  <!-- {u} -->'
                 for n, f, u, _ in SCHEDULED]
        return "\n".join(lines), ""
    points = ", ".join(f"{v:g} m/s = {q:.2f} psf" for v, q in zip(speeds, qbar_psf))
    out = [f'  <!-- Gain schedule: designed at each design speed ({points}) on that trim\'s',
           '       linearisation (design.py); the surface gains are normalised at qbar_ref, so',
           '       table x ap/qbar-ratio is the gain designed at that point. -->',
           '  <channel name="ap-gain-schedule">']
    for n, f, u, _ in SCHEDULED:
        rows = "\n".join(f"            {q:.3f} {_g(_gain_value(g, f), 4)}" for q, g in zip(qbar_psf, gains))
        out += [f'    <fcs_function name="ap/gain/{n}">  <!-- {u} -->',
                '      <function>',
                '        <table>',
                '          <independentVar>ap/sensed/qbar-psf</independentVar>',
                '          <tableData>',
                rows,
                '          </tableData>',
                '        </table>',
                '      </function>',
                '    </fcs_function>']
    out.append('  </channel>')
    return "", "\n".join(out) + "\n"


# The stall protection flies the load factor at most at the attached-flow C_L over this speed
# margin squared: the loop overshoots a few per cent and the qbar falls while it pulls, so at
# the lift curve's end itself a bleeding pull-up still passes the stall (uav7, 24 m/s).
STALL_SPEED_MARGIN = 1.1

# The wing's C_L-proportional cross moments fed forward (surfaces.lift_cross_feedforward):
# the turn's aileron, inserted after the roll-rate feed-forward of the template's roll
# channel, and the roll-rate rudder, after the aileron-rudder interconnect of its yaw channel.
TURN_AILERON_FF = """

    <!-- Steady-turn aileron feed-forward: the roll from yaw rate C_l_r = {cl_r_0} + {cl_r_per_cl} C_L
         (per r b / 2V, body axes; fin and wing) against the aileron power C_l_da = {cl_da}, at the reference yaw
         rate ap/yaw-rate-ref (the yaw channel's, one step old): aileron = -(C_l_r / C_l_da)(b / 2V) r,
         normalised: ({k0} + {k1} C_L) ft x r / V. A turn at high C_L needs aileron against its
         overbanking; the bank integrator would otherwise have to find it (a reversal: twice).
         The trim aileron holds a trimmed turn, so it acts on the change since engagement. -->
    <fcs_function name="ap/turn-aileron-ff-now">
      <function>
        <quotient>
          <product>
            <sum>
              <value>{k0}</value>
              <product><value>{k1}</value><property>aero/function/CL</property></product>
            </sum>
            <property>ap/yaw-rate-ref</property>
          </product>
          <max><property>ap/sensed/vt-fps</property><value>30.0</value></max>
        </quotient>
      </function>
    </fcs_function>
    <switch name="ap/turn-aileron-ff-ref">
      <default value="ap/turn-aileron-ff-ref"/>
      <test value="ap/turn-aileron-ff-now">ap/engage LT 0.5</test>
    </switch>
    <summer name="ap/turn-aileron-ff">
      <input>ap/turn-aileron-ff-now</input>
      <input>-ap/turn-aileron-ff-ref</input>
    </summer>"""
ROLL_YAW_FF = """

    <!-- Roll-rate rudder feed-forward: the wing's yaw from roll rate C_n_p = {cn_p} C_L (per
         p b / 2V) against the rudder power C_n_dr = {cn_dr}: rudder = -(C_n_p / C_n_dr)(b / 2V) p,
         normalised: {k} ft x C_L p / V. With the interconnect (adverse aileron yaw) and the
         steady-turn rudder (yaw damping at the reference yaw rate) it completes the rudder of a
         coordinated roll, so the sideslip PI does not have to find it through beta. -->
    <fcs_function name="ap/roll-yaw-ff">
      <function>
        <quotient>
          <product>
            <value>{k}</value>
            <property>aero/function/CL</property>
            <property>ap/sensed/p-rad_sec</property>
          </product>
          <max><property>ap/sensed/vt-fps</property><value>30.0</value></max>
        </quotient>
      </function>
    </fcs_function>"""


def autopilot_constants(d: Derived, design_folder=None) -> dict[str, str]:
    """The template's placeholders: the airframe's constants and the loop gains (designed on
    the model in ``design_folder`` unless the parameter file gives hand gains)."""
    p = d.params
    v = d.values
    s = p.surfaces
    v_ref = p.envelope.reference_speed_mps
    qbar_ref_psf = round(0.5 * air_density(p.envelope.altitude_m) * v_ref**2 * PA_TO_PSF, 1)
    if p.autopilot is not None:
        speeds, qbars, gains = (v_ref,), (qbar_ref_psf,), (p.autopilot,)
    else:
        from uavform.airframes.design import design_schedule  # noqa: PLC0415 (needs JSBSim)
        sched = design_schedule(d, qbar_ref_psf, design_folder)
        speeds, qbars, gains = sched.speeds_mps, sched.qbar_psf, sched.gains
    properties, schedule = gain_xml(speeds, qbars, gains)
    g = gains[0]
    # the schedule's floor: a quarter of the lowest envelope speed's qbar (half that speed),
    # only to keep qbar_ref / qbar finite on the ground; it must not bind in flight
    qbar_floor_psf = 0.5 * air_density(p.envelope.altitude_m) * (0.5 * p.envelope.speed_min_mps) ** 2 * PA_TO_PSF
    da, dr = math.radians(s.aileron.max_deg), math.radians(s.rudder.max_deg)
    half_span_ft = v["b"] / 2 / FT_TO_M
    roll_ff_ft = (-v["Cl_p"] / v["Cl_da"]) * half_span_ft / da
    yaw_ff_ft = (v["Cn_r"] / v["Cn_dr"]) * half_span_ft / dr * -1.0
    ari = -(v["Cn_da_per_CL"] / v["Cn_dr"]) * da / dr
    cl_attached = [p.aerodynamics.cl0 + v["CL_alpha"] * math.radians(a) for a in p.aerodynamics.linear_alpha_deg]
    # rudder against the wing's yaw from roll rate: C_n_p p b/2V + C_n_dr dr = 0 with
    # C_n_p = Cn_p_per_CL C_L, so dr / dr_max = K C_L p / V, K = -(Cn_p_per_CL / C_n_dr)(b/2) / dr_max
    roll_yaw_ft = -(v["Cn_p_per_CL"] / v["Cn_dr"]) * half_span_ft / dr
    # aileron against the roll from yaw rate: C_l_r r b/2V + C_l_da da = 0 with
    # C_l_r = Cl_r_0 + Cl_r_per_CL C_L, so da / da_max = (K0 + K1 C_L) r / V
    turn_roll_ft = (-(v["Cl_r_0"] / v["Cl_da"]) * half_span_ft / da,
                    -(v["Cl_r_per_CL"] / v["Cl_da"]) * half_span_ft / da)
    cross = s.lift_cross_feedforward
    return {
        "name": p.name,
        "qbar_ref_psf": f"{qbar_ref_psf:.1f}",
        "qbar_floor_psf": f"{qbar_floor_psf:.2f}",
        "v_ref": f"{v_ref:g}",
        "altitude": f"{p.envelope.altitude_m:g}",
        "thrust_max_n": f"{p.motor.thrust_max_n:g}",
        # the XML's default limits, for JSBSim used on its own: the paper's (uavform writes
        # the scenario's before every trim)
        "ng_min": repr(PAPER_LIMITS["n_g_min"]), "ng_max": repr(PAPER_LIMITS["n_g_max"]),
        "bank_max_rad": repr(math.radians(PAPER_LIMITS["bank_max_deg"])),
        "bank_max_deg": f"{PAPER_LIMITS['bank_max_deg']:g}", "thrust_min_n": f"{PAPER_LIMITS['thrust_min_n']:g}",
        "throttle_per_n": _g(1.0 / p.motor.thrust_max_n),
        "spool_tau_s": f"{p.motor.spool_tau_s:g}",
        "gain_properties": properties,
        "gain_schedule": schedule,
        "roll_ff_length_ft": f"{roll_ff_ft:.1f}",
        "bank_integ_window": _g(g.bank_integ_window_rad, 3),
        "yaw_ff_length_ft": f"{yaw_ff_ft:.1f}",
        "ari": f"{ari:.2f}",
        "roll_yaw_ff": ROLL_YAW_FF.format(k=f"{roll_yaw_ft:.2f}", cn_p=_g(v["Cn_p_per_CL"], 3),
                                          cn_dr=_g(v["Cn_dr"], 3)) if cross else "",
        "roll_yaw_ff_input": "\n      <input>ap/roll-yaw-ff</input>" if cross else "",
        "turn_aileron_ff": TURN_AILERON_FF.format(
            k0=f"{turn_roll_ft[0]:.3f}", k1=f"{turn_roll_ft[1]:.2f}", cl_r_0=_g(v["Cl_r_0"], 3),
            cl_r_per_cl=_g(v["Cl_r_per_CL"], 3),
            cl_da=_g(v["Cl_da"], 3)) if cross else "",
        "turn_aileron_ff_input": "\n      <input>ap/turn-aileron-ff</input>" if cross else "",
        "cl_p": _g(v["Cl_p"], 3), "cl_da": _g(v["Cl_da"], 3),
        "cn_r": _g(v["Cn_r"], 3), "cn_dr": _g(v["Cn_dr"], 3), "cn_da": _g(v["Cn_da_per_CL"], 3),
        "aileron_max_deg": f"{s.aileron.max_deg:g}", "rudder_max_deg": f"{s.rudder.max_deg:g}",
        # the stall protection's C_L: the ends of the attached-flow lift curve over the margin squared
        "alpha_attached_min": f"{p.aerodynamics.linear_alpha_deg[0]:g}",
        "alpha_attached_max": f"{p.aerodynamics.linear_alpha_deg[1]:g}",
        "cl_attached_min": _g(cl_attached[0], 4), "cl_attached_max": _g(cl_attached[1], 4),
        "stall_margin": f"{STALL_SPEED_MARGIN:g}",
        "cl_protected_min": _g(cl_attached[0] / STALL_SPEED_MARGIN**2, 4),
        "cl_protected_max": _g(cl_attached[1] / STALL_SPEED_MARGIN**2, 4),
    }


def autopilot_xml(d: Derived, design_folder=None) -> str:
    """``Systems/autopilot.xml``: the shared loop template with this airframe's numbers."""
    return Template(TEMPLATE.read_text()).substitute(autopilot_constants(d, design_folder))


def generate(params: AirframeParams) -> dict[str, str]:
    """Relative path -> file text, for every file the parameter file generates. The designed
    gains come from the linearisation of the model generated here (written with placeholder
    gains into a temporary folder: the autopilot is disengaged while the design trims), so
    a parameter override is designed on its own model, not on the shipped one."""
    d = derive(params)
    files = {f"{params.name}.xml": model_xml(d), "Engines/motor.xml": motor_xml(d),
             "Engines/direct.xml": DIRECT_XML}
    if params.autopilot is not None:
        return {**files, "Systems/autopilot.xml": autopilot_xml(d)}
    import tempfile  # noqa: PLC0415 (only when the gains are designed here)

    from uavform.airframes.design import placeholder_gains  # noqa: PLC0415 (numpy: only when the gains are designed here)
    with tempfile.TemporaryDirectory(prefix="uavform-design-") as tmp:
        folder = Path(tmp) / params.name
        placeholder = derive(params.model_copy(update={"autopilot": placeholder_gains(params)}))
        for rel, text in {**files, "Systems/autopilot.xml": autopilot_xml(placeholder)}.items():
            (folder / rel).parent.mkdir(parents=True, exist_ok=True)
            (folder / rel).write_text(text)
        return {**files, "Systems/autopilot.xml": autopilot_xml(d, folder)}


def build(folder, params: AirframeParams | None = None, out=None) -> list[Path]:
    """Write the generated files of the airframe in ``folder`` (its ``airframe.yaml``) into
    ``out`` (default: the same folder), atomically per file; returns the paths written."""
    from uavform.sim import atomic  # noqa: PLC0415 (start-up time: written files only)

    folder = Path(folder)
    params = params if params is not None else load_params(folder / PARAMETER_FILE)
    out = Path(out) if out is not None else folder
    written = []
    for rel, text in generate(params).items():
        path = out / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic.write_text(path, text)
        written.append(path)
    return written


def stale_files(folder) -> list[str]:
    """The generated files in ``folder`` that differ from what its parameter file generates."""
    folder = Path(folder)
    params = load_params(folder / PARAMETER_FILE)
    return [rel for rel, text in generate(params).items()
            if not (folder / rel).is_file() or (folder / rel).read_text() != text]
