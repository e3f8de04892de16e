"""Lifting-surface (vortex-lattice) derivatives of a geometry-specified airframe, beside the
strip and textbook formulas of :func:`uavform.airframes.params.derive` (an optional extra:
``pip install -e '.[vlm]'``, AeroSandbox's vortex-lattice method).

The wing, the horizontal and the vertical tail are panelled as the parameter file and its
derivation size them (rectangular, the wing with its dihedral; the tails' areas, spans and
arms from their volume coefficients), about the CG, with the wing's S, b and c as references;
the VLM finds the tail's downwash and the surfaces' interference itself. The fuselage is not
panelled: its destabilising Cm_alpha (``Cm_alpha_fus``), its side force and yaw
(``CY_beta_f``, ``Cn_beta_fus``) and the wing-height roll (``Cl_beta_wing_position``) are added
to the VLM's columns as the formulas have them, so the comparison is of the lifting surfaces.
Rates are per p b/2V, q c/2V, r b/2V; moments and rates in body axes (AeroSandbox's, and the
XML's). C_l_r's growth with C_L is the VLM's between two angles of attack.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from uavform.airframes.params import Derived, tail_height_m

# the compared derivatives: (key of the VLM result, key of Derived.values, label)
COMPARED = (
    ("CLa", "CL_alpha", "C_L_alpha [1/rad]"),
    ("Cma", "Cm_alpha", "C_m_alpha [1/rad]"),
    ("x_np", "x_np", "neutral point x [m]"),
    ("CLq", "CL_q", "C_L_q"),
    ("Cmq", "Cm_q", "C_m_q"),
    ("CYb", "CY_beta", "C_Y_beta [1/rad]"),
    ("Clb", "Cl_beta", "C_l_beta [1/rad]"),
    ("Cnb", "Cn_beta", "C_n_beta [1/rad]"),
    ("Clp", "Cl_p", "C_l_p"),
    ("Cnr", "Cn_r", "C_n_r"),
    ("dClr_dCL", "Cl_r_per_CL", "dC_l_r/dC_L (body axes)"),
)

# the second angle of attack for C_l_r's growth with C_L [deg above the compared one]
CLR_STEP_DEG = 4.0


def available() -> bool:
    """Whether the extra (AeroSandbox) is installed."""
    try:
        import aerosandbox  # noqa: F401, PLC0415 (an optional extra: present or not)
    except ImportError:
        return False
    return True


@dataclass(frozen=True)
class Comparison:
    """The strip/textbook value and the lifting-surface value of each compared derivative."""

    speed_mps: float
    alpha_deg: float
    rows: tuple[tuple[str, float, float], ...]   # (label, formulas, lifting surface)


def _airplane(d: Derived):
    import aerosandbox as asb  # noqa: PLC0415 (the optional extra)

    p, v = d.params, d.values
    w, vt = p.geometry.wing, p.geometry.vertical_tail
    foil = asb.Airfoil("naca0012")
    # the geometry about the CG: AeroSandbox 4.2.10's VLM takes the body rates about the
    # geometry's origin, not xyz_ref (measured: about the nose, the uav20's wing alone gave
    # C_L_q = 13.1, which is 2 C_L_alpha x_3/4c / c from the nose; about the CG, 3.4)
    x0, z0 = v["x_cg"], v["z_cg"]
    half = v["b"] / 2
    rise = half * math.tan(math.radians(w.dihedral_deg))
    wing = asb.Wing(name="wing", symmetric=True, xsecs=[
        asb.WingXSec(xyz_le=[w.x_le_m - x0, 0.0, w.z_m - z0], chord=v["c"], airfoil=foil),
        asb.WingXSec(xyz_le=[w.x_le_m - x0, half, w.z_m + rise - z0], chord=v["c"], airfoil=foil)])
    tail_z = tail_height_m(p)
    x_h = v["x_ac_h"] - v["c_h"] / 4 - x0
    tail_z -= z0
    htail = asb.Wing(name="horizontal tail", symmetric=True, xsecs=[
        asb.WingXSec(xyz_le=[x_h, 0.0, tail_z], chord=v["c_h"], airfoil=foil),
        asb.WingXSec(xyz_le=[x_h, v["b_h"] / 2, tail_z], chord=v["c_h"], airfoil=foil)])
    x_v = v["x_ac_v"] - v["c_v"] / 4 - x0
    root = vt.ac_z_m - v["h_v"] / 2 - z0
    fin = asb.Wing(name="vertical tail", symmetric=False, xsecs=[
        asb.WingXSec(xyz_le=[x_v, 0.0, root], chord=v["c_v"], airfoil=foil),
        asb.WingXSec(xyz_le=[x_v, 0.0, root + v["h_v"]], chord=v["c_v"], airfoil=foil)])
    return asb.Airplane(name=p.name, xyz_ref=[0.0, 0.0, 0.0], wings=[wing, htail, fin],
                        s_ref=v["S"], c_ref=v["c"], b_ref=v["b"])


def compare(d: Derived, speed_mps: float, alpha_deg: float = 2.0) -> Comparison:
    """The formulas' derivatives beside the VLM's at ``speed_mps`` and ``alpha_deg`` (the
    fuselage terms added to the VLM's as the formulas have them, module docstring)."""
    import aerosandbox as asb  # noqa: PLC0415 (the optional extra)

    v = d.values
    airplane = _airplane(d)

    def run(alpha):
        op = asb.OperatingPoint(velocity=speed_mps, alpha=alpha)
        return asb.VortexLatticeMethod(airplane, op, spanwise_resolution=12,
                                       chordwise_resolution=6).run_with_stability_derivatives()

    res, res2 = run(alpha_deg), run(alpha_deg + CLR_STEP_DEG)
    res["dClr_dCL"] = (float(res2["Clr"]) - float(res["Clr"])) / (float(res2["CL"]) - float(res["CL"]))
    lifting = {k: float(res[k]) for k, _, _ in COMPARED}
    lifting["Cma"] += v["Cm_alpha_fus"]
    lifting["CYb"] += v["CY_beta_f"]
    lifting["Cnb"] += v["Cn_beta_fus"]
    lifting["Clb"] += v["Cl_beta_wing_position"]
    # the neutral point with the fuselage term: x_np moves aft by -Cm_alpha,f c / C_L_alpha
    lifting["x_np"] += v["x_cg"] - v["Cm_alpha_fus"] * v["c"] / lifting["CLa"]   # back to the nose's frame
    rows = tuple((label, float(v[ours]), lifting[key]) for key, ours, label in COMPARED)
    return Comparison(speed_mps, alpha_deg, rows)
