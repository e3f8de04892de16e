"""The 6-DOF plant's readout on floats is the array formula's to the bit: the wind-axis bank
of the read rows (math's sines and cosines, numpy's arctan2) against the autopilot's."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from uavform.plants.jsbsim.autopilot import wind_axis_bank_of_rows
from uavform.plants.jsbsim.plant import wind_axis_bank_of_read_rows

ANGLES = st.one_of(st.sampled_from([0.0, -0.0, 5e-324, np.radians(89.0), -np.radians(89.0), np.pi, -np.pi, np.nan,
                                    np.inf, -np.inf, 1e308, 1e-300]), st.floats(-3.2, 3.2), st.floats(-1e6, 1e6))


@settings(max_examples=500, deadline=None)
@given(arrays(float, st.tuples(st.integers(1, 9), st.just(13)), elements=ANGLES))
def test_wind_axis_bank_of_read_rows_is_the_array_formula_to_the_bit(rows):
    with np.errstate(invalid="ignore"):
        expected = wind_axis_bank_of_rows(rows[:, 6:10])
        got = wind_axis_bank_of_read_rows([tuple(row) for row in rows.tolist()])
    assert got.tobytes() == expected.tobytes()


def test_wind_axis_bank_of_read_rows_on_flight_like_angles():
    rng = np.random.default_rng(29)
    rows = rng.uniform(-1.5, 1.5, (20000, 13))
    got = np.concatenate([wind_axis_bank_of_read_rows(rows[k:k + 4].tolist()) for k in range(0, len(rows), 4)])
    assert got.tobytes() == np.concatenate([wind_axis_bank_of_rows(rows[k:k + 4, 6:10])
                                            for k in range(0, len(rows), 4)]).tobytes()
    assert np.isfinite(got).all() and np.ptp(got) > 3.0


@settings(max_examples=100, deadline=None)
@given(arrays(float, st.tuples(st.integers(1, 40), st.just(4)), elements=ANGLES))
def test_wind_axis_bank_of_many_rows_is_the_float_pass_to_the_bit(angles):
    """From ARRAY_ROWS rows on the bank's products are array operations: the same floats as
    the float pass over the rows a few at a time."""
    from uavform.plants.jsbsim.autopilot import ARRAY_ROWS
    with np.errstate(invalid="ignore", over="ignore"):
        got = wind_axis_bank_of_rows(angles)
        few = ARRAY_ROWS - 1
        expected = np.concatenate([wind_axis_bank_of_rows(angles[k:k + few]) for k in range(0, len(angles), few)])
    assert got.tobytes() == expected.tobytes()
