"""A JSBSim aircraft without this project's airframe.yaml (JSBSim's own c172x): resolved to a
generated copy cached by content, trimmed (checked against physics), designed, flown."""

import hashlib
import math
import shutil
from pathlib import Path

import pytest

from uavform.airframes import foreign
from uavform.errors import AircraftLoadError, InputError
from uavform.plants.jsbsim import properties as props
from uavform.plants.jsbsim.airframe import Airframe

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    path = tmp_path_factory.mktemp("uavform-cache")
    mp = pytest.MonkeyPatch()
    mp.setenv(foreign.CACHE_ENV, str(path))
    yield path
    mp.undo()


@pytest.fixture(scope="module")
def c172x(cache):
    return foreign.materialize("c172x")


def _digest_tree(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def test_library_name_resolves_to_a_generated_copy_in_the_cache(cache, c172x):
    assert c172x.is_relative_to(cache) and (c172x / "c172x.xml").is_file()
    assert (c172x / "Systems" / f"{foreign.SYSTEM_FILE}.xml").is_file()
    # the engine and propeller the library keeps elsewhere are copied beside it
    assert {p.name for p in (c172x / "Engines").iterdir()} >= {"eng_io320.xml", "prop_75in2f.xml"}
    env = props.declared_envelope(c172x)
    assert env.n_g_max == pytest.approx(3.8) and env.n_g_min == pytest.approx(-1.52)   # FAR 23 normal, 1125 kg
    assert env.bank_max_deg == pytest.approx(math.degrees(math.acos(1 / 3.8)), abs=0.1)
    assert foreign.resolve_folder("c172x") == c172x


def test_second_resolution_reuses_the_copy_and_an_edit_changes_its_key(cache, c172x, tmp_path):
    stamp_time = (c172x / foreign.STAMP).stat().st_mtime_ns
    foreign._materialize.cache_clear()
    assert foreign.materialize("c172x") == c172x
    assert (c172x / foreign.STAMP).stat().st_mtime_ns == stamp_time   # not regenerated
    # a user folder holding the same JSBSim aircraft and no airframe.yaml: the same content, the same copy
    src = tmp_path / "c172x"
    shutil.copytree(foreign.library_root() / "aircraft" / "c172x", src)
    before = _digest_tree(src)
    assert foreign.materialize(src) == c172x
    assert _digest_tree(src) == before   # the source folder is never written
    # an edited file (the aircraft XML, or an engine it names from the library) changes the key
    key = foreign.content_digest(src)
    xml = src / "c172x.xml"
    xml.write_text(xml.read_text() + "\n<!-- edited -->\n")
    assert foreign.content_digest(src) != key
    xml.write_text((foreign.library_root() / "aircraft" / "c172x" / "c172x.xml").read_text())   # undone
    assert foreign.content_digest(src) == key
    engines = src / "Engines"
    engines.mkdir()
    shutil.copyfile(foreign.library_root() / "engine" / "eng_io320.xml", engines / "eng_io320.xml")
    (engines / "eng_io320.xml").write_text((engines / "eng_io320.xml").read_text() + "\n<!-- edited -->\n")
    assert foreign.content_digest(src) != key


@pytest.mark.slow
def test_an_edited_source_makes_a_new_copy(cache, c172x, tmp_path):
    src = tmp_path / "c172x"
    shutil.copytree(foreign.library_root() / "aircraft" / "c172x", src)
    xml = src / "c172x.xml"
    xml.write_text(xml.read_text() + "\n<!-- edited -->\n")
    edited = _digest_tree(src)
    second = foreign.materialize(src)
    assert second != c172x and (second / foreign.STAMP).is_file()
    assert _digest_tree(src) == edited


def test_c172x_trim_balances_weight_and_drag(c172x):
    """Level trim at the reference speed: JSBSim's own lift equals the weight (less the thrust's
    share along the body axis), the thrust balances the drag, from JSBSim's reported forces."""
    info = foreign.stamp(c172x)
    v = info["reference_speed_mps"]
    a = Airframe(airframe=c172x)
    r = a.trim(v, altitude_m=80.0)
    alpha = math.radians(r.alpha_deg)
    # wind axes, level (gamma = 0): L + T sin(alpha) = W, T cos(alpha) = D (beta, bank ~ 0)
    assert abs(r.gamma_deg) < 0.05
    assert r.lift_n + r.thrust_n * math.sin(alpha) == pytest.approx(r.weight_n, rel=0.01)
    assert r.thrust_n * math.cos(alpha) == pytest.approx(r.drag_n, rel=0.03)
    # the lift coefficient at the trimmed alpha is JSBSim's aero: qbar S C_L
    q = 0.5 * r.rho_kgm3 * r.speed_mps**2
    assert r.lift_n == pytest.approx(q * a.get(props.WING_AREA) * a.get(Prop_CL), rel=0.02)


Prop_CL = props.Property("aero/function/CL", "1", "lift coefficient (the interface channel's, lift / qbar S)")


def test_c172x_sweep_finds_its_speed_range(c172x):
    info = foreign.stamp(c172x)
    # a Cessna 172: stall near 48 kt (24.7 m/s), top level speed near 125 kt (64 m/s) low down
    assert 18.0 < info["speed_min_mps"] < 28.0 and 55.0 < info["speed_max_mps"] < 72.0
    lo, ref, hi = info["design_speeds_mps"]
    assert info["speed_min_mps"] * 1.4 <= lo < ref < hi <= info["speed_max_mps"]
    assert info["mass_kg"] == pytest.approx(1125, rel=0.02)


def test_c172x_point_mass_constants_follow_the_aircraft(c172x):
    from uavform.airframes.polar import fit_polar

    fit = fit_polar(c172x)
    assert fit.mass_kg == pytest.approx(foreign.stamp(c172x)["mass_kg"])
    assert fit.wing_area_m2 == pytest.approx(174 * props.M_PER_FT**2, rel=1e-3)   # c172x: 174 ft^2
    assert 0.01 < fit.cd0 < 0.06 and 0.02 < fit.k < 0.2 and fit.max_rel_residual < 0.1


def test_scenario_naming_c172x_resolves_and_limits_beyond_it_are_refused(c172x, tmp_path):
    import yaml

    from uavform.config.scenario import load_scenario as load_data
    from uavform.setup import check

    path = ROOT / "scenarios" / "paper_a_c172x.yaml"
    sc = load_data(path)
    check(sc, path)
    data = yaml.safe_load(path.read_text())
    data["limits"]["bank_max_deg"] = 80.0
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(data))
    with pytest.raises(InputError) as err:
        check(load_data(bad), bad)
    assert "limits.bank_max_deg" in str(err.value) and "\n" not in str(err.value)


def test_a_refused_aircraft_gives_one_line_with_the_reason(cache, tmp_path):
    from uavform.config.scenario import Airframe as AirframeSection
    from uavform.plants.spec import check_airframe
    import types

    # two engines: the testbed commands the thrust of one
    src = tmp_path / "twin"
    src.mkdir()
    text = (foreign.library_root() / "aircraft" / "c172x" / "c172x.xml").read_text()
    start = text.index("<engine file")
    end = text.index("</engine>", start) + len("</engine>")
    (src / "twin.xml").write_text(text[:end] + text[start:end] + text[end:])
    with pytest.raises(AircraftLoadError, match="has 2 engines"):
        foreign.materialize(src)
    sc = types.SimpleNamespace(airframe=AirframeSection.model_validate({"jsbsim": str(src)}),
                               limits=None)
    with pytest.raises(InputError) as err:
        check_airframe(sc, "s.yaml")
    line = str(err.value)
    assert "\n" not in line and "airframe.jsbsim" in line and "has 2 engines" in line


def test_c172x_autopilot_is_designed_from_its_linearisation(c172x):
    info = foreign.stamp(c172x)
    for point, tau in zip(info["design"], info["roll_time_constant_s"]):
        assert point["roll_wn"] > 0 and point["short_period_wn"] > 0
        assert 0.05 < tau < 1.0   # a light aircraft's roll mode
        assert point["roll_rate_max_rps"] > 0
    # the gain schedule is written as tables over the sensed qbar
    text = (c172x / "Systems" / f"{foreign.SYSTEM_FILE}.xml").read_text()
    assert "ap-gain-schedule" in text and "ap/thrust/pi" in text


def test_c172x_short_paper_a_flight_at_jsbsim_level(c172x, tmp_path):
    import yaml

    from uavform.api import simulate
    from uavform.setup import load_scenario

    data = yaml.safe_load((ROOT / "scenarios" / "paper_a_c172x.yaml").read_text())
    data["timing"]["duration_s"] = 5.0
    path = tmp_path / "short.yaml"
    path.write_text(yaml.safe_dump(data))
    run = simulate(load_scenario(path), level="jsbsim")
    assert run.status == "ok", run.status_reason
    assert run.end_time_s == pytest.approx(5.0)


def test_c172x_designed_autopilot_holds_trim_and_tracks_load_factor(c172x):
    """The designed loops at the reference speed against step_response.SPEC (the uav20's):
    engaged on the trim they hold it; the 1 -> 1.5 g step meets the overshoot and steady-error
    specification. (Its rise, 1.46 s against 0.6 s, does not: the elevator's own hysteresis;
    the bank and thrust steps are held to specs from its roll and engine: docs/airframes.md,
    'Which specification, for a 1,000 kg aircraft'.)"""
    from uavform.plants.jsbsim import step_response as sr

    v = foreign.stamp(c172x)["reference_speed_mps"]
    steady = sr.Case("steady", v, 0.0, 0.0, 3.0)
    m = sr.manoeuvre_metrics(steady, sr.fly(steady, airframe=c172x))
    assert m["rms_ng_error"] < 0.005 and m["rms_bank_error_deg"] < 0.1 and m["max_abs_beta_deg"] < 0.1
    step = sr.Case("ng", v, 1.0, 1.5)
    row = sr.step_metrics(step, sr.fly(step, airframe=c172x))
    spec = sr.SPEC["ng"]
    assert row["overshoot_pct"] <= spec["overshoot_pct"] and row["steady_error"] <= spec["steady_error"]
    assert row["max_abs_beta_deg"] < 1.0


def test_limits_left_unset_follow_the_foreign_airframe(c172x, tmp_path):
    import yaml

    from uavform.setup import load_scenario, resolve

    data = yaml.safe_load((ROOT / "scenarios" / "paper_a_c172x.yaml").read_text())
    data["limits"] = {"n_g_max": 2.0}   # the rest left to the airframe
    path = tmp_path / "unset.yaml"
    path.write_text(yaml.safe_dump(data))
    setup = resolve(load_scenario(path), "point-mass", source=path)
    env = props.declared_envelope(c172x)
    lim = setup.scenario.limits
    assert lim.n_g_max == 2.0 and lim.n_g_min == pytest.approx(env.n_g_min)
    assert lim.thrust_max_n == pytest.approx(math.floor(env.thrust_max_n))
    assert lim.bank_max_deg == pytest.approx(math.floor(env.bank_max_deg * 10) / 10)
    assert setup.limits.thrust_max_n == lim.thrust_max_n   # what every level flies


def test_cli_trim_and_airframe_sheet_take_a_library_aircraft(c172x, tmp_path, capsys):
    import json

    from uavform import cli

    assert cli.main(["trim", "--airframe", "c172x", "--speed", "46", "--json"]) == 0
    record = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert record["airframe"] == "c172x"
    assert record["lift_n"] + record["thrust_n"] * math.sin(math.radians(record["alpha_deg"])) == \
        pytest.approx(record["weight_n"], rel=0.01)
    assert cli.main(["airframe-sheet", "--airframe", "c172x", "--out", str(tmp_path), "--no-plots"]) == 0
    sheet = (tmp_path / "airframe_c172x.md").read_text()
    assert "Level-trim sweep" in sheet and "short period" in sheet
    # an aircraft the testbed refuses: one line on stderr, exit 2
    src = tmp_path / "glider"
    src.mkdir()
    shutil.copyfile(foreign.library_root() / "aircraft" / "minisgs" / "minisgs.xml", src / "glider.xml")
    assert cli.main(["trim", "--airframe", str(src), "--speed", "30"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "has 0 engines" in err


def test_leaving_the_c172x_lift_data_is_reported_as_such_not_as_a_stall(c172x):
    """The c172x's <alphalimits> min, -0.087 rad, is where its C_L table ends (-0.09 rad: JSBSim
    holds C_L = -0.22 below it): a run stopped there is ``outside_model_data``, naming both;
    its max, 0.28 rad, is the table's lift peak (C_L 1.47, falling to 1.15 at 0.36 rad): a stall."""
    from uavform.guidance.wind import GustField
    from uavform.plants.jsbsim.plant import JSBSimPlant
    from uavform.setup import load_scenario

    xml = foreign.library_root() / "aircraft" / "c172x" / "c172x.xml"
    assert foreign.lift_data_alpha_range_deg(xml) == pytest.approx((math.degrees(-0.09), math.degrees(0.36)))
    assert foreign.stamp(c172x)["lift_data_alpha_deg"] == pytest.approx([math.degrees(-0.09), math.degrees(0.36)])
    sc = load_scenario(ROOT / "scenarios" / "paper_a_c172x.yaml")
    plant = JSBSimPlant(sc, GustField(sc.gust, sc.n_uav, 1), 1)
    aircraft = plant.aircraft[0]
    aircraft.alpha = lambda: -0.0880
    low = plant._step_fault(0, 1.0)
    assert low.status == "outside_model_data"
    assert "-5.0 deg below the aircraft model's lift data" in low.reason
    assert "-5.16 deg" in low.reason and "<alphalimits> min -4.98 deg" in low.reason
    aircraft.alpha = lambda: 0.2801
    high = plant._step_fault(0, 1.0)
    assert high.status == "stall" and "beyond the lift peak (16.0 deg)" in high.reason


def test_shipped_airframes_declare_no_lift_data_end():
    """The uav20's tables reach past its lift peak and trough: its <alphalimits> are a stall."""
    from uavform.plants.jsbsim.plant import model_alpha_data

    assert model_alpha_data(Airframe()) == (-math.inf, math.inf)


def test_bank_spec_follows_the_roll_physics_and_leaves_the_uav20s(c172x):
    """The bank step's rise spec (design.bank_t90_spec_s): the uav20's 1.5 s stays at every
    uav20 design speed and step; the c172x at 34 m/s cannot roll 60 deg in 1.5 s at any gain
    (its full aileron's steady rate, 52 deg/s on its linearisation, after its 0.30 s roll mode
    reaches 54 deg only after 1.3 s, and the declared 75 % share of it after 1.68 s), so its
    spec is 1.97 x that least time."""
    from uavform.airframes import design
    from uavform.plants.jsbsim import step_response as sr

    for tau, rate in foreign.roll_physics("uav20").values():
        assert design.bank_t90_spec_s(60.0, rate, tau) == design.bank_t90_spec_s(120.0, rate, tau) == 1.5
    info = foreign.stamp(c172x)
    tau, rate = foreign.roll_physics(c172x)[34.0]
    full = math.radians(info["full_aileron_roll_rate_dps"][0])
    assert tau + 0.9 * math.radians(60.0) / full > 1.25   # an ideal full-aileron roll
    assert design.roll_time_s(60.0, rate, tau) > design.BANK_T90_S
    assert design.bank_t90_spec_s(60.0, rate, tau) == pytest.approx(
        design.BANK_T90_ALLOWANCE * (tau + 0.9 * math.radians(60.0) / rate))
    row = {"channel": "bank", "from": 0.0, "to": 60.0}
    assert sr.spec_of(row, (tau, rate))["rise_time_s"] > 3.0
    assert sr.spec_of(row)["rise_time_s"] == 1.5


@pytest.mark.slow
def test_c172x_bank_steps_meet_the_roll_physics_spec_at_the_top_design_speed(c172x):
    """At 58.5 m/s the c172x's bank steps rise within their physics spec (1.92 / 3.5 s) with
    less than 10 % overshoot, 0.5 deg steady error and 3 deg of sideslip."""
    from uavform.plants.jsbsim import step_response as sr

    roll = foreign.roll_physics(c172x)
    for case in sr.standard_cases((58.5,), sr.thrust_max(c172x), roll):
        if case.channel != "bank":
            continue
        row = sr.step_metrics(case, sr.fly(case, airframe=c172x))
        row["spec"] = sr.spec_of(row, roll[58.5])
        assert sr.passes(row), row


def test_thrust_step_timing_and_spec_follow_the_engine(c172x):
    """The c172x's thrust lags its throttle by 1.2-2 s (63 %: the propeller's RPM, measured on
    the bare aircraft), so its thrust step is held at the start and flown for five lags; its
    steady-error spec is the uav20's 1 N of 125 N as a share of its 1796 N. The uav20's cases
    and spec are unchanged (its 0.3 s spool: 1.5 s < the 3 s case)."""
    from uavform.plants.jsbsim import step_response as sr

    thrust_n, lag = sr._motor(c172x)
    assert 1.2 < lag < 2.0
    case = next(c for c in sr.standard_cases((46.0,), thrust_n, None, lag) if c.channel == "thrust")
    assert case.hold_s == case.duration_s == pytest.approx(sr.THRUST_SPAN_LAGS * lag)
    assert sr.spec_of({"channel": "thrust"}, None, thrust_n)["steady_error"] == pytest.approx(thrust_n / 125.0, abs=0.05)
    uav20 = next(c for c in sr.standard_cases((40.0,), *sr._motor("uav20")[:1], None, sr._motor("uav20")[1])
                 if c.channel == "thrust")
    assert (uav20.hold_s, uav20.duration_s) == (sr.T_STEP, 3.0)
    assert sr.spec_of({"channel": "thrust"}, None, 125.0) == sr.SPEC["thrust"]


@pytest.mark.slow
def test_paper_law_on_the_c172x_ends_outside_its_model_data_not_in_a_stall(c172x):
    """scripts/library_sweep.py's c172x row: the paper's law ends at 25.0 s with UAV 3 at
    alpha -5.0 deg, below where the c172x's C_L table ends; limit_aware flies to the end."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("library_sweep", ROOT / "scripts" / "library_sweep.py")
    sweep = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(sweep)
    row = sweep.row("c172x", None)
    paper = row["flights"]["wang_xin_2013"]
    assert paper.startswith("outside_model_data at 25.0 s (UAV 3: alpha = -5.0 deg below"), paper
    assert "its tables end at -5.16 deg" in paper and "stall" not in paper
    assert row["flights"]["limit_aware"] == "ok"
