"""Tacview replay export: round trips through the parser back to the run's history."""

from __future__ import annotations


import numpy as np
import pytest

from conftest import PAPER_FILES
from uavform.config.scenario import load_scenario
from uavform.reporting import acmi
from uavform.sim.record import Run, load_run
from uavform.reporting.acmi import export_acmi, lonlat_to_local, parse_acmi, write_compare_replay
from uavform.cli import main

ANGLE_TOL_DEG = 1e-6  # the file prints angles to 1e-6 deg, so the error is at most 5e-7
POS_TOL_M = 0.01
PAPER_A = PAPER_FILES["paper_a"]


@pytest.fixture(scope="module")
def pm_run(tmp_path_factory, paper_a):
    """The point-mass level on paper_a, 10 s."""
    import uavform
    sc = paper_a.with_changes(timing={"duration_s": 10.0})
    folder = tmp_path_factory.mktemp("pm") / "point-mass"
    return uavform.simulate(sc, "point-mass").save(folder, plots=False)


def synthetic_run(folder, status="ok", reason=""):
    """A jsbsim-level run folder with known positions and attitudes: far from the origin,
    headings through north (the yaw wrap), banks and pitches of both signs, and UAV 2's
    state non-finite in the last tick (as a plant fault leaves it)."""
    t = np.arange(0.0, 5.0001, 0.05)
    k, n = len(t), 3
    s = t[:, None] / t[-1]
    p = np.stack([9000.0 * s + np.arange(n) * 50.0 - 4000.0, -7000.0 * s + np.arange(n) * 30.0,
                  80.0 + 5.0 * np.sin(3 * s) + np.arange(n)], axis=-1)
    chi = np.radians(-30.0 + 60.0 * s + np.arange(n) * 100.0)  # through 0 and past 180
    euler_phi = np.radians(70.0 * np.sin(4 * s + np.arange(n)))
    theta = np.radians(-20.0 + 40.0 * s + 3.0 * np.arange(n))
    hist = {"t": t, "p": p, "v": np.zeros((k, n, 3)), "V": np.full((k, n), 50.0),
            "gamma": theta * 0.5, "chi": chi, "phi": euler_phi * 0.9, "euler_phi": euler_phi, "theta": theta,
            "alpha": np.full((k, n), 0.05), "beta": np.full((k, n), -0.01), "airspeed_mps": np.full((k, n), 48.0)}
    hist["p"][-1, 1] = np.nan
    obstacles = [{"center_m": [1500.0, -2000.0, 84.0], "radius_m": 15.0},
                 {"center_m": [-300.0, 250.0, 80.0], "radius_m": 7.5}]
    uavs = [{"id": i + 1, "position_m": [float(x) for x in p[0, i]], "speed_mps": 50.0} for i in range(n)]
    scenario = load_scenario(PAPER_A).with_changes(
        name="synthetic", uavs=uavs, graph={"edges": [[1, 2], [2, 3]]}, formation_offsets_m=[[0.0, 0.0, 0.0]] * n,
        obstacles=obstacles, reference={"start_m": uavs[0]["position_m"], "velocity_mps": [50.0, 0.0, 0.0],
                                        "access": [1]})
    metrics = {"status": status, "status_reason": reason, "seed": 3, "end_time_s": float(t[-1])}
    Run(scenario, "jsbsim", 3, hist, metrics).save(folder, plots=False)
    return folder, hist, obstacles


def samples(obj):
    """Times (K,) and T fields (K, m) of one parsed object."""
    return np.array([t for t, _ in obj["T"]]), np.array([f for _, f in obj["T"]], dtype=float)


def check_uav_track(parsed, oid, hist, i, ref=(0.0, 0.0), roll_key="euler_phi", pitch_key="theta", ticks=None):
    """UAV i's parsed samples against the history, position and attitude."""
    ticks = np.arange(len(hist["t"])) if ticks is None else ticks
    ticks = ticks[np.isfinite(hist["p"][ticks, i]).all(axis=-1)]
    t, f = samples(parsed["objects"][oid])
    assert t == pytest.approx(hist["t"][ticks], abs=1e-6)
    local = lonlat_to_local(f[:, 0] + ref[1], f[:, 1] + ref[0], f[:, 2], *ref)
    assert np.abs(local - hist["p"][ticks, i]).max() < POS_TOL_M
    assert np.abs(f[:, 3] - np.degrees(hist[roll_key][ticks, i])).max() < ANGLE_TOL_DEG
    assert np.abs(f[:, 4] - np.degrees(hist[pitch_key][ticks, i])).max() < ANGLE_TOL_DEG
    yaw_err = np.mod(f[:, 5] - np.degrees(hist["chi"][ticks, i]) + 180.0, 360.0) - 180.0
    assert np.abs(yaw_err).max() < ANGLE_TOL_DEG
    assert ((f[:, 5] >= 0.0) & (f[:, 5] < 360.0)).all()


def test_header_and_global_object(pm_run):
    parsed = parse_acmi(export_acmi(pm_run))
    assert parsed["header"] == {"FileType": "text/acmi/tacview", "FileVersion": "2.2"}
    g = parsed["global"]
    assert g["ReferenceTime"] == acmi.REFERENCE_TIME
    assert float(g["ReferenceLongitude"]) == 0.0 and float(g["ReferenceLatitude"]) == 0.0
    assert "paper_a" in g["Title"]
    assert g["DataSource"] == "uavform scenario paper_a, level point-mass"  # the escaped comma comes back
    assert "paper_a" in g["Comments"] and "point-mass" in g["Comments"]


def test_point_mass_run_round_trip(pm_run, paper_a):
    hist = load_run(pm_run).history
    text = export_acmi(pm_run)
    parsed = parse_acmi(text)
    for i, uav in enumerate(paper_a.uavs):
        oid = f"{acmi.RUN_ID_BASE + uav.id:x}"
        assert parsed["objects"][oid]["props"]["Type"] == "Air+FixedWing"
        assert parsed["objects"][oid]["props"]["Name"] == f"UAV {uav.id}"
        check_uav_track(parsed, oid, hist, i, roll_key="phi", pitch_key="gamma")
    assert len(paper_a.obstacles) > 0
    for k, obs in enumerate(paper_a.obstacles, start=1):
        obj = parsed["objects"][f"{acmi.OBSTACLE_ID_BASE + k:x}"]
        assert obj["props"]["Type"] == "Ground+Static+Building"
        assert float(obj["props"]["Radius"]) == pytest.approx(obs.radius_m)
        (t0, f), = obj["T"]
        assert t0 == 0.0
        assert lonlat_to_local(f[0], f[1], f[2]) == pytest.approx(obs.center_m, abs=POS_TOL_M)
    assert export_acmi(pm_run) == text  # deterministic


def test_jsbsim_attitudes_far_from_origin_and_reference(tmp_path):
    folder, hist, obstacles = synthetic_run(tmp_path / "jsbsim")
    for ref in ((0.0, 0.0), (45.0, 7.0)):
        parsed = parse_acmi(export_acmi(folder, ref_lat_deg=ref[0], ref_lon_deg=ref[1]))
        assert float(parsed["global"]["ReferenceLatitude"]) == ref[0]
        assert float(parsed["global"]["ReferenceLongitude"]) == ref[1]
        for i in range(3):
            check_uav_track(parsed, f"{acmi.RUN_ID_BASE + i + 1:x}", hist, i, ref)
        for k, obs in enumerate(obstacles, start=1):
            f = parsed["objects"][f"{acmi.OBSTACLE_ID_BASE + k:x}"]["T"][0][1]
            assert lonlat_to_local(f[0] + ref[1], f[1] + ref[0], f[2], *ref) == pytest.approx(obs["center_m"], abs=POS_TOL_M)
    assert len(parsed["objects"]["1002"]["T"]) == len(hist["t"]) - 1  # the non-finite tick is left out
    props = parsed["objects"]["1001"]["props"]
    assert float(props["AOA"]) == pytest.approx(np.degrees(0.05), abs=1e-3)
    assert float(props["TAS"]) == 48.0


def test_ghosts_distinct_and_ids_unique(tmp_path, pm_run):
    folder, hist, obstacles = synthetic_run(tmp_path / "jsbsim")
    text = export_acmi(folder, ghost_dir=pm_run)
    parsed = parse_acmi(text)
    objects = parsed["objects"]
    run_ids = [f"{acmi.RUN_ID_BASE + u:x}" for u in (1, 2, 3)]
    ghost_ids = [f"{acmi.GHOST_ID_BASE + u:x}" for u in (1, 2, 3, 4)]
    obstacle_ids = [f"{acmi.OBSTACLE_ID_BASE + k:x}" for k in (1, 2)]
    assert sorted(objects) == sorted(run_ids + ghost_ids + obstacle_ids)
    # every object is declared once (a Type line), so no two share an id
    declared = [line.split(",", 1)[0] for line in text.splitlines() if ",Type=" in line]
    assert sorted(declared) == sorted(objects)
    names = [o["props"]["Name"] for o in objects.values()]
    assert len(set(names)) == len(names)
    for u, oid in zip((1, 2, 3, 4), ghost_ids):
        props = objects[oid]["props"]
        assert props["Name"] == f"UAV {u} (point-mass)"
        assert props["Color"] != objects[run_ids[0]]["props"]["Color"]
        assert props["Type"] == "Air+FixedWing"
    ghost_hist = load_run(pm_run).history
    check_uav_track(parsed, ghost_ids[2], ghost_hist, 2, roll_key="phi", pitch_key="gamma")
    # frames are in time order and each time appears once
    times = [float(line[1:]) for line in text.splitlines() if line.startswith("#")]
    assert times == sorted(set(times))


def test_stride_keeps_the_last_tick(pm_run):
    hist = load_run(pm_run).history
    parsed = parse_acmi(export_acmi(pm_run, stride=7))
    ticks = np.array(sorted(set(range(0, len(hist["t"]), 7)) | {len(hist["t"]) - 1}))
    check_uav_track(parsed, "1001", hist, 0, roll_key="phi", pitch_key="gamma", ticks=ticks)
    with pytest.raises(ValueError):
        export_acmi(pm_run, stride=0)


def test_early_end_is_bookmarked(tmp_path):
    folder, hist, _ = synthetic_run(tmp_path / "jsbsim", "collision", "UAV 1 hit obstacle 1, head on")
    (t, event), = parse_acmi(export_acmi(folder))["events"]
    assert t == pytest.approx(hist["t"][-1])
    assert event == "Bookmark|jsbsim: collision (UAV 1 hit obstacle 1, head on)"


def test_parser_reads_partial_transforms_removals_and_continuations():
    text = ("\ufeffFileType=text/acmi/tacview\r\nFileVersion=2.2\n// a comment\n"
            "0,ReferenceTime=2013-09-01T00:00:00Z,Briefing=line one\\\nline two\\, still\n"
            "#0\nA1,T=1|2|3|4|5|6,Name=X\n#1.5\na1,T=|2.5||||7\n#2\n-a1\n")
    parsed = parse_acmi(text)
    assert parsed["header"]["FileVersion"] == "2.2"
    assert parsed["global"]["Briefing"] == "line one\nline two, still"
    assert parsed["objects"]["a1"]["T"] == [(0.0, (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)), (1.5, (1.0, 2.5, 3.0, 4.0, 5.0, 7.0))]
    assert parsed["removed"] == {"a1": 2.0}


def test_compare_replay_prefers_jsbsim_with_point_mass_ghosts(tmp_path, pm_run):
    synthetic_run(tmp_path / "jsbsim")
    runs = {"point-mass": load_run(pm_run), "jsbsim": load_run(tmp_path / "jsbsim")}
    objects = parse_acmi(write_compare_replay(tmp_path, runs).read_text())["objects"]
    assert "1003" in objects and "2004" in objects  # 3 synthetic jsbsim UAVs, 4 point-mass ghosts
    del runs["jsbsim"]
    objects = parse_acmi(write_compare_replay(tmp_path, runs).read_text())["objects"]
    assert "1004" in objects and not any(oid.startswith("2") for oid in objects)


def test_a_run_in_memory_exports_as_its_folder_does(pm_run):
    assert export_acmi(load_run(pm_run), ghost_dir=load_run(pm_run)) == export_acmi(pm_run, ghost_dir=pm_run)


def test_cli_writes_and_refuses_an_existing_file(tmp_path, pm_run, capsys):
    out = tmp_path / "replay.acmi"
    assert main(["export-acmi", str(pm_run), "--out", str(out), "--stride", "4"]) == 0
    first = out.read_text()
    assert parse_acmi(first)["header"]["FileVersion"] == "2.2"
    assert main(["export-acmi", str(pm_run), "--out", str(out)]) == 2
    assert "exists" in capsys.readouterr().err
    assert out.read_text() == first
    assert main(["export-acmi", str(pm_run), "--out", str(out), "--ghost", str(pm_run), "--force"]) == 0
    assert "2001" in parse_acmi(out.read_text())["objects"]
    assert main(["export-acmi", str(tmp_path / "missing")]) == 2
