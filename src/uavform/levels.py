"""The fidelity levels, named once: their order (least to most faithful), the colour and
line width every figure draws them with, and the neighbouring pairs whose differences are
the fidelity gaps the reports measure."""

from __future__ import annotations

from typing import Literal

Level = Literal["double-integrator", "point-mass", "jsbsim"]
LEVELS: tuple[str, ...] = ("double-integrator", "point-mass", "jsbsim")

LEVEL_TITLES = {"double-integrator": "double integrator", "point-mass": "point mass", "jsbsim": "JSBSim 6-DOF"}
# Dark2's first three: distinguishable in colour-blind palettes and in grey print
LEVEL_COLORS = {"double-integrator": "#1b9e77", "point-mass": "#d95f02", "jsbsim": "#7570b3"}
# the idealized levels drawn wider, so that a more faithful level on top leaves them visible:
# where two levels coincide the wider one shows as a border of its own colour (at widths
# closer than this the antialiased edges mix into a grey that no legend explains)
LEVEL_WIDTHS = {"double-integrator": 2.8, "point-mass": 1.7, "jsbsim": 0.8}
# each gap is (more faithful, less faithful)
GAP_PAIRS = (("jsbsim", "point-mass"), ("point-mass", "double-integrator"))


def ordered(levels) -> list[str]:
    """``levels`` in the canonical order, unknown names last (sorted)."""
    present = set(levels)
    return [lv for lv in LEVELS if lv in present] + sorted(present - set(LEVELS))
