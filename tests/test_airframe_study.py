"""scripts/airframe_study.py's rank statistics and scripts/scale_scenario.py's rule for the
shipped airframes: the kept scaled scenarios are what the script writes."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _script(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_rank_correlation_and_its_chance_over_four_points():
    """Spearman's rho of four points, ties at their mean rank, and the exact chance that a random
    order of four reaches |rho|: the same or the reverse order is 2 of the 24 orders."""
    study = _script("airframe_study")
    assert study.spearman([1, 2, 3, 4], [10, 20, 30, 40]) == pytest.approx(1.0)
    assert study.spearman([1, 2, 3, 4], [4, 3, 2, 1]) == pytest.approx(-1.0)
    assert study.ranks([5.0, 1.0, 5.0, 2.0]).tolist() == [3.5, 1.0, 3.5, 2.0]
    assert math.isnan(study.spearman([1, 2, 3, 4], [3.8, 3.8, 3.8, 3.8]))   # every airframe's n limit
    assert study.chance_of_at_least(1.0, 4) == pytest.approx(2 / 24)
    # |rho| >= 0.8 over four points: rho = 1 - 6 sum d^2 / 60, so sum d^2 <= 2: the two exact
    # orders and the three single swaps of neighbours, each both ways
    assert study.chance_of_at_least(0.8, 4) == pytest.approx(8 / 24)


def test_the_rule_scales_a_shipped_airframe_and_the_kept_b_is_what_it_writes(tmp_path, capsys):
    """For a shipped airframe s comes from its airframe.yaml envelope: the uav7 0.6 (its lowest
    design speed 24 m/s over 40), the aerosonde min(22 / 40, 0.95 x 31 / 70) = 0.4207; an s
    above the rule's is refused in one line with exit 2, and scenarios/paper_b_aerosonde.yaml is
    the script's output."""
    scale = _script("scale_scenario")
    from uavform.airframes.foreign import resolve_folder  # noqa: PLC0415
    from uavform.airframes.scaling import scale_factor  # noqa: PLC0415

    assert scale_factor(*scale.speeds(resolve_folder("uav7"))) == pytest.approx(0.6)
    assert scale_factor(*scale.speeds(resolve_folder("aerosonde"))) == pytest.approx(0.95 * 31 / 70)
    out = tmp_path / "b.yaml"
    assert scale.main(["scenarios/paper_b.yaml", "aerosonde", str(out), "--s", "0.5"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--s 0.5" in err[0] and "0.4207" in err[0]
    base = str(ROOT / "scenarios" / "paper_b.yaml")
    assert scale.main([base, "aerosonde", str(out), "--s", "0.4", "--guidance-rate-hz", "40"]) == 0

    def data(path):
        return [line for line in path.read_text().splitlines() if not line.startswith("#")]
    assert data(out) == data(ROOT / "scenarios" / "paper_b_aerosonde.yaml")
