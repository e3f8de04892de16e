"""The geometry-derived derivatives against a lifting-surface solution of the same geometry
(src/uavform/airframes/vlm.py; AeroSandbox 4.2.10's vortex lattice, the optional extra
``pip install -e '.[vlm]'``). The stored solution (tests/data/vlm_reference.json, written by
``python tests/vlm_reference.py``) is checked without the extra; the live one, and thin-wing
physics of the VLM itself, only with it."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from uavform.airframes.params import (PARAMETER_FILE, datcom_downwash, derive, helmbold, lifting_line_roll,
                                      load_params, munk_k2_minus_k1)
from uavform.plants.jsbsim.airframe import aircraft_root

REFERENCE = json.loads((Path(__file__).parent / "data" / "vlm_reference.json").read_text())

# formulas / VLM: the bound each ratio must stay within, and why (docs/airframes.md, 'The
# derivatives against a lifting-surface solution'). The VLM has thin flat-plate sections and no
# dynamic-pressure loss at the tail; the formulas take sections at 0.95 of 2 pi and eta_h = 0.9.
RATIO_BOUNDS = {
    "C_L_alpha [1/rad]": (0.95, 1.05),        # Helmbold vs lattice: a few %; the tail's eta_h 1 %
    "C_m_alpha [1/rad]": (0.80, 1.10),        # a neutral point 1.3 % MAC off is 13 % of a 10 % margin
    "C_L_q": (0.85, 1.02),                    # the tail's half carries eta_h = 0.9
    "C_m_q": (0.85, 1.05),                    # the tail's, with the 10 % wing-and-body factor
    "C_Y_beta [1/rad]": (0.80, 1.10),         # Nelson's sidewash factor (empirical)
    "C_l_beta [1/rad]": (0.95, 1.30),         # the fin's strip arm z_v: its term 1.6 x the VLM's
    "C_n_beta [1/rad]": (0.80, 1.10),         # as C_Y_beta
    "C_l_p": (1.0, 1.25),                     # lifting line above the lattice at AR 4-6
    "C_n_r": (0.65, 1.0),                     # the fin's and the wing's yaw damping, +-30-40 %
    "dC_l_r/dC_L (body axes)": (0.95, 1.30),  # the elliptic loading's C_L/8 for a rectangular wing
}
# the neutral point's distance from the VLM's, as a fraction of the MAC
NEUTRAL_POINT_MAC = 0.02


def _derived(name):
    return derive(load_params(aircraft_root() / "aircraft" / name / PARAMETER_FILE))


def _check(d, vlm_values):
    from uavform.airframes import vlm  # noqa: PLC0415 (importable without the extra: AeroSandbox only in its calls)

    ours = {label: d[key] for _, key, label in vlm.COMPARED}
    assert set(vlm_values) == set(ours)
    for label, (lo, hi) in RATIO_BOUNDS.items():
        assert lo <= ours[label] / vlm_values[label] <= hi, (label, ours[label], vlm_values[label])
    x_np = "neutral point x [m]"
    assert abs(ours[x_np] - vlm_values[x_np]) <= NEUTRAL_POINT_MAC * d["c"]


@pytest.mark.parametrize("name", ["uav20", "uav7"])
def test_derivatives_against_the_stored_lifting_surface_solution(name):
    """Every compared derivative within its bound of the VLM's; the stored solution is of the
    geometry as derived now (the VLM is panelled about the formulas' CG)."""
    d = _derived(name)
    ref = REFERENCE["airframes"][name]
    assert ref["x_cg_m"] == pytest.approx(d["x_cg"], abs=1e-9)
    _check(d, ref["vlm"])


def test_textbook_limits_of_the_formulas():
    """The corrected formulas at their known limits: lifting line's roll damping of a rectangular
    wing tends to strip theory's -a0/6 for a long wing (a0 = 2 pi eta) and its dihedral effect to
    -a0/4; the DATCOM downwash falls with the tail's arm; a long slender body's k2 - k1 tends to 1
    and a sphere's is 0."""
    a0 = 2 * math.pi * 0.95
    assert lifting_line_roll(1e4, 0.95, lambda e: e) == pytest.approx(-a0 / 6, rel=2e-3)
    assert lifting_line_roll(1e4, 0.95, lambda e: 2.0 * (e > 0) - 1.0) == pytest.approx(-a0 / 4, rel=2e-2)
    assert lifting_line_roll(4.2, 0.95, lambda e: e) == pytest.approx(-0.428, abs=1e-3)   # airframe.yaml's
    assert datcom_downwash(4.2, 2.4, 0.0, 2.4) < datcom_downwash(4.2, 1.2, 0.0, 2.4)
    assert munk_k2_minus_k1(1e3) == pytest.approx(1.0, abs=1e-3)
    assert munk_k2_minus_k1(1.0 + 1e-9) == pytest.approx(0.0, abs=1e-3)


# -- live: with the optional extra ----------------------------------------------------------
@pytest.fixture(scope="module")
def asb():
    return pytest.importorskip("aerosandbox")


@pytest.mark.parametrize("name", ["uav20", "uav7"])
def test_live_lifting_surface_solution_is_the_stored_one(name, asb):
    """The VLM run now gives the stored solution (the file is not stale) and the same bounds hold."""
    from uavform.airframes import vlm  # noqa: PLC0415 (the optional extra)

    d = _derived(name)
    ref = REFERENCE["airframes"][name]
    c = vlm.compare(d, ref["speed_mps"], REFERENCE["alpha_deg"])
    live = {label: theirs for label, _, theirs in c.rows}
    for label, value in ref["vlm"].items():
        assert live[label] == pytest.approx(value, rel=1e-6), label
    _check(d, live)


def _wing_alone(asb, d):
    from uavform.airframes import vlm  # noqa: PLC0415 (the optional extra)

    full = vlm._airplane(d)
    return asb.Airplane(wings=[full.wings[0]], xyz_ref=full.xyz_ref, s_ref=full.s_ref, c_ref=full.c_ref,
                        b_ref=full.b_ref)


@pytest.mark.parametrize("name", ["uav20", "uav7"])
def test_wing_alone_has_the_lifting_line_slope_and_pitch_rate_lift(name, asb):
    """The wing alone: C_L_alpha within 5 % of Helmbold's slope at its aspect ratio (airfoil
    efficiency 1: the VLM's sections are thin plates); its pitch-rate lift about the CG that of
    the angle of attack the rotation gives at the three-quarter chord, C_L_q = 2 C_L_alpha
    (x_3/4 - x_cg) / c, within 10 %. The second fails if the rates are taken about another
    point than the CG (AeroSandbox 4.2.10 takes them about the geometry's origin)."""
    d = _derived(name)
    res = asb.VortexLatticeMethod(_wing_alone(asb, d), asb.OperatingPoint(velocity=30.0, alpha=2.0),
                                  spanwise_resolution=12, chordwise_resolution=6).run_with_stability_derivatives(
        beta=False, p=False, r=False)
    assert res["CLa"] == pytest.approx(helmbold(d["AR"], 1.0), rel=0.05)
    arm = d["x_le"] + 0.75 * d["c"] - d["x_cg"]
    assert res["CLq"] == pytest.approx(2 * res["CLa"] * arm / d["c"], rel=0.10)
