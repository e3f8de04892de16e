"""The default law's histories on paper_a and paper_b at all three levels are the reference
ones to the bit (``tests/data/reference_digests.json``): restructuring, new laws and fast
paths may not move a single value of the paper's law."""

from __future__ import annotations

import json

import pytest

from reference_digests import DIGEST_FILE, LEVELS, SCENARIOS, fly, history_digests

REFERENCE = json.loads(DIGEST_FILE.read_text())


@pytest.mark.parametrize("level", LEVELS)
@pytest.mark.parametrize("name", SCENARIOS)
def test_history_is_bit_identical_to_the_reference(name, level):
    expected = REFERENCE[f"{name}/{level}"]
    got = history_digests(fly(name, level))
    changed = sorted(k for k in expected if got.get(k) != expected[k])
    assert not changed and sorted(got) == sorted(expected), (
        f"{name}/{level}: arrays changed {changed}; new arrays {sorted(set(got) - set(expected))}")
