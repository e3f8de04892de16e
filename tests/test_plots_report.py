"""Per-run figures and the level comparison, on a short scenario B."""

from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np
import pytest

from uavform.sim.metrics import compute_metrics
from uavform.reporting.figures import plot_run
from uavform.reporting.comparison import trajectory_deviation, write_comparison
from uavform.config.scenario import load_scenario
from uavform.sim.loop import simulate

ROOT = Path(__file__).resolve().parents[1]
EXPECTED_PLOTS = {"trajectory_3d.png", "top_view.png", "position_velocity_x.png", "position_velocity_y.png",
                  "position_velocity_h.png", "flight_angles.png", "controls.png", "distances_uav.png",
                  "distances_obstacles.png"}
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def short_b():
    # UAVs 2 and 3 of scenario B (they enter each other's detection region at about 6 s) and
    # obstacle 1, for 12 s at 10 Hz: every figure is drawn, with few panels, so the module stays fast
    sc = load_scenario(ROOT / "scenarios" / "paper_b.yaml")
    keep = [1, 2]
    return sc.with_changes(
        timing={"duration_s": 12.0, "guidance_rate_hz": 10.0},
        uavs=[sc.uavs[k].model_dump() for k in keep], graph={"edges": [[2, 3]]},
        formation_offsets_m=[sc.formation_offsets_m[k] for k in keep],
        reference={**sc.reference.model_dump(), "access": [2]}, obstacles=[sc.obstacles[0].model_dump()])


@pytest.fixture(scope="module")
def runs(short_b):
    out = {}
    for level in ("double-integrator", "point-mass"):
        result = simulate(short_b, level)
        out[level] = (result.history, compute_metrics(result))
    return out


def jsbsim_like(history: dict, offset_m: float) -> dict:
    """The point-mass history shifted by ``offset_m`` along y, with the 6-DOF extras added."""
    hist = {k: np.array(v, copy=True) for k, v in history.items()}
    hist["p"][..., 1] += offset_m
    hist["n_g_achieved"] = hist["n_g"] - 0.1
    hist["phi_achieved"] = hist["phi"] + np.radians(2.0)
    hist["thrust_achieved"] = hist["thrust"]
    hist["alpha"] = np.full_like(hist["V"], np.radians(4.0))
    hist["beta"] = np.zeros_like(hist["V"])
    hist["airspeed_mps"] = hist["V"].copy()
    return hist


def assert_png(path: Path):
    data = path.read_bytes()
    assert data.startswith(PNG_MAGIC) and len(data) > 5000, path


def test_plot_run_writes_the_paper_figures(short_b, runs, tmp_path):
    history, metrics = runs["point-mass"]
    paths = plot_run(short_b, history, metrics, tmp_path)
    names = {p.name for p in paths}
    assert EXPECTED_PLOTS <= names
    assert "extras.png" in names  # the point mass logs airspeed and wind
    for p in paths:
        assert_png(p)
    assert not list(tmp_path.glob(".*tmp"))  # atomic writes leave no temporaries


def test_plot_run_skips_an_empty_history(short_b, runs, tmp_path):
    history, metrics = runs["point-mass"]
    empty = {k: v[:0] for k, v in history.items()}
    assert plot_run(short_b, empty, metrics, tmp_path) == []


def read_csv(path: Path) -> dict[str, dict[str, str]]:
    with open(path, newline="") as fh:
        return {row["metric"]: row for row in csv.DictReader(fh)}


def report_links(folder: Path) -> list[str]:
    text = (folder / "report.md").read_text()
    return re.findall(r"\]\(([^)]+)\)", text)


def test_comparison_of_the_two_idealized_levels(short_b, runs, tmp_path):
    write_comparison(short_b, runs, tmp_path)
    table = read_csv(tmp_path / "comparison.csv")
    for level, (_, metrics) in runs.items():
        assert float(table["min_separation_m"][level]) == metrics["min_separation_m"]
        assert float(table["final_altitude_m[2]"][level]) == metrics["final_altitude_m"]["2"]
        assert float(table["saturation_fraction[3].thrust"][level]) == metrics["saturation_fraction"]["3"]["thrust"]
        assert table["status"][level] == metrics["status"]
        assert table["readings.tangent_side"][level] == short_b.readings.tangent_side
    links = report_links(tmp_path)
    assert "compare_top_view.png" in links and "deviation.png" in links
    for link in links:
        assert (tmp_path / link).exists(), link
    for png in tmp_path.glob("*.png"):
        assert_png(png)
    text = (tmp_path / "report.md").read_text()
    assert "No jsbsim run" in text and not (tmp_path / "audit_controls.png").exists()
    assert "- Communication: perfect (the paper's)" in text and "- Sensing: exact (the paper's)" in text


def test_the_report_states_the_link_and_sensor_settings(short_b, runs, tmp_path):
    imperfect = short_b.with_changes(
        communication={"enabled": True, "update_rate_hz": 10.0, "latency_s": 0.2, "hold": "extrapolate",
                       "loss": {"model": "bernoulli", "probability": 0.3}},
        sensing={"enabled": True, "position_sigma_m": 4.0, "attitude_bias_sigma_deg": 2.0})
    write_comparison(imperfect, runs, tmp_path)
    text = (tmp_path / "report.md").read_text()
    assert ("- Communication: 10 Hz broadcasts, latency 0.2 s + jitter 0 s, Bernoulli loss 0.3, "
            "last value extrapolated with its velocity; reference over a link.") in text
    assert "- Sensing: GNSS 5 Hz, σ 4 m horizontal" in text and "bias σ 2 deg" in text


def test_deviation_of_a_known_offset(runs):
    history, _ = runs["point-mass"]
    t, dev = trajectory_deviation(jsbsim_like(history, 3.0), history)
    np.testing.assert_array_equal(t, history["t"])
    np.testing.assert_allclose(dev, 3.0, atol=1e-9)


def test_deviation_interpolates_onto_a_shorter_run(runs):
    # a run that ended early and on a finer grid: the baseline is interpolated onto its ticks
    history, _ = runs["point-mass"]
    t = history["t"]
    fine = np.linspace(t[0], 0.5 * t[-1], 3 * len(t))
    moving = {"t": fine, "p": np.zeros((len(fine), 1, 3))}
    base = {"t": t, "p": np.zeros((len(t), 1, 3))}
    base["p"][:, 0, 0] = 2.0 * t  # linear in t: interpolation is exact
    moving["p"][:, 0, 0] = 2.0 * fine + 3.0
    t_common, dev = trajectory_deviation(moving, base)
    np.testing.assert_array_equal(t_common, fine)
    np.testing.assert_allclose(dev[:, 0], 3.0, atol=1e-9)


def test_audit_with_a_jsbsim_like_run_that_ended_early(short_b, runs, tmp_path):
    history, metrics = runs["point-mass"]
    cut = len(history["t"]) // 2  # a fault half way: the audit and deviation use what exists
    fake = {k: v[:cut] for k, v in jsbsim_like(history, 3.0).items()}
    fake_metrics = {**metrics, "model": "jsbsim", "status": "loss_of_control",
                    "status_reason": "synthetic fault", "end_time_s": float(fake["t"][-1])}
    three = {**runs, "jsbsim": (fake, fake_metrics)}
    summary = write_comparison(short_b, three, tmp_path)

    dev = summary["deviation"]["jsbsim vs point-mass"]
    assert dev["t_end_s"] == pytest.approx(float(fake["t"][-1]))
    for uav in dev["per_uav"].values():
        assert uav["max_m"] == pytest.approx(3.0) and uav["final_m"] == pytest.approx(3.0)
    tracking = summary["audit"]["tracking"]
    for uav in tracking["n_g"].values():
        assert uav["rms"] == pytest.approx(0.1) and uav["max_abs"] == pytest.approx(0.1)
    for uav in tracking["phi"].values():  # in degrees, as plotted
        assert uav["mean"] == pytest.approx(-2.0)
    for uav in tracking["thrust"].values():
        assert uav["max_abs"] == 0.0
    for uav in summary["audit"]["angles"]["alpha"].values():
        assert uav["max_abs_deg"] == pytest.approx(4.0)

    for name in ("audit_controls.png", "audit_alpha_beta.png", "deviation.png"):
        assert_png(tmp_path / name)
    text = (tmp_path / "report.md").read_text()
    assert "## Idealization audit (jsbsim)" in text and "No jsbsim run" not in text
    assert "jsbsim vs point-mass" in text
    for link in report_links(tmp_path):
        assert (tmp_path / link).exists(), link
    table = read_csv(tmp_path / "comparison.csv")
    assert table["status"]["jsbsim"] == "loss_of_control"
