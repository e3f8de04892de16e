"""``uavform benchmark``: the shipped suite loads, and the command, in process on a tiny
test-only suite at the double integrator, writes a scorecard that says what its runs flew,
ranks the laws by the case's primary metric, and puts another scorecard's laws beside it."""

from __future__ import annotations

import csv
from pathlib import Path

import yaml

import uavform
from uavform.benchmark.suite import DEFAULT_SUITE, benchmark_study, load_suite
from uavform.cli import main

ROOT = Path(__file__).resolve().parents[1]


def tiny_suite(folder: Path) -> Path:
    """A suite of one study file (paper_a, 6 s) with two cases, quick: 4 s of both."""
    folder.mkdir()
    study = {"name": "tiny", "base": str(ROOT / "scenarios" / "paper_a.yaml"),
             "levels": ["double-integrator", "point-mass", "jsbsim"],
             "overrides": {"timing": {"duration_s": 6.0}},
             "cases": {"nominal": {}, "wide": {"formation_offsets_m": [[0, -150, 1], [150, 0, 1], [-150, 0, 1], [0, 150, 1]]}}}
    (folder / "tiny.yaml").write_text(yaml.safe_dump(study, sort_keys=False))
    suite = {"studies": [{"file": "tiny.yaml", "primary": {"metric": "formation_error_final_m", "better": "lower"},
                          "cases": {"wide": {"metric": "swarm.velocity_correlation_final", "better": "higher"}}}],
             "quick": {"duration_s": 4.0, "cases": ["tiny/nominal", "tiny/wide"]},
             "not_available": {"mixed-airframe formation": "one airframe per scenario"}}
    (folder / "suite.yaml").write_text(yaml.safe_dump(suite, sort_keys=False))
    (folder / "VERSION").write_text("7\n")
    return folder / "suite.yaml"


def rows(path: Path) -> list[dict]:
    with path.open() as f:
        return list(csv.DictReader(f))


def run_cli(argv, capsys):
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_the_shipped_suite_has_every_case_of_the_issue_at_every_level():
    suite = load_suite(DEFAULT_SUITE)
    assert suite.version == (ROOT / "scenarios" / "benchmark" / "VERSION").read_text().strip()
    stems = {c.split("/")[0] for c in suite.cases}
    assert stems == {"paper_a", "paper_b", "grid16", "vee6", "offsets_b", "gust_b", "comm_b", "faults_a", "mixed_b"}
    assert {"faults_a/nav_outage_1", "faults_a/motor_2", "mixed_b/nominal"} <= set(suite.cases)
    assert suite.not_available == {}   # the mixed formation, the last the issue asked for, is a case
    study = benchmark_study(suite, ["wang_xin_2013", "limit_aware"])
    assert len(study.runs) == 2 * 3 * len(suite.cases) and len({r.run_id for r in study.runs}) == len(study.runs)
    assert all(r.scenario["law"] == {"name": r.params["law"]} for r in study.runs)
    quick = benchmark_study(suite, ["wang_xin_2013"], quick=True)
    assert {r.params["case"] for r in quick.runs} == set(suite.quick.cases)
    assert all(r.scenario["timing"]["duration_s"] <= suite.quick.duration_s for r in quick.runs)


def test_benchmark_quick_writes_a_scorecard_of_its_runs_and_merges_another(tmp_path, capsys):
    suite = tiny_suite(tmp_path / "suite")
    first = tmp_path / "first"
    code, out, err = run_cli(["benchmark", "wang_xin_2013", "--out", str(first), "--quick", "--levels",
                              "double-integrator", "--suite", str(suite), "--workers", "1"], capsys)
    assert code == 0, err
    assert "2 runs" in out and (first / "scorecard.png").stat().st_size > 10_000
    card = rows(first / "scorecard.csv")
    assert [(r["law"], r["case"], r["level"], r["mode"], r["suite_version"]) for r in card] == [
        ("wang_xin_2013", "tiny/nominal", "double-integrator", "quick", "7"),
        ("wang_xin_2013", "tiny/wide", "double-integrator", "quick", "7")]
    # the numbers are those of the same scenario flown on its own, 4 s
    sc = uavform.load_scenario(ROOT / "scenarios" / "paper_a.yaml").with_changes(timing={"duration_s": 4.0})
    run = uavform.simulate(sc, "double-integrator")
    nominal = card[0]
    assert nominal["status"] == "ok" and float(nominal["end_time_s"]) == 4.0
    assert float(nominal["primary_value"]) == run.metrics["formation_error_final_m"]
    assert float(nominal["swarm.order_mean"]) == run.metrics["swarm"]["order_mean"]
    assert nominal["swarm.propulsive_energy_j"] == ""  # null at the double integrator
    # a case's own primary metric, not among the common columns: read from the batch's table
    wide = card[1]
    assert wide["primary_metric"] == "swarm.velocity_correlation_final" and wide["better"] == "higher"
    batch = rows(first / "batch" / "results.csv")
    flown = next(r for r in batch if r["param.case"] == "tiny/wide")
    assert wide["primary_value"] == flown["swarm.velocity_correlation_final"] != ""
    md = (first / "scorecard.md").read_text()
    assert "suite version 7 (quick)" in md and "mixed-airframe formation: not available" in md
    assert "| tiny/nominal | formation error (final) [m] (lower is better) | `wang_xin_2013` |" in md
    assert f"| `wang_xin_2013` | double integrator | ok | {float(wide['primary_value']):.2f} |" in md

    second = tmp_path / "second"
    code, out, err = run_cli(["benchmark", "consensus_apf", "--out", str(second), "--quick", "--levels",
                              "double-integrator", "--suite", str(suite), "--workers", "1", "--no-plots",
                              "--against", str(first / "scorecard.csv")], capsys)
    assert code == 0, err
    merged = rows(second / "scorecard.csv")
    assert [r["law"] for r in merged] == ["wang_xin_2013"] * 2 + ["consensus_apf"] * 2
    assert merged[:2] == card  # the reference rows unchanged
    assert not (second / "scorecard.png").exists()
    # the headline's best law is the lower formation error of the two, read off the rows
    a, b = (next(r for r in merged if r["law"] == law and r["case"] == "tiny/nominal")
            for law in ("wang_xin_2013", "consensus_apf"))
    best = min((a, b), key=lambda r: float(r["primary_value"]))
    md = (second / "scorecard.md").read_text()
    line = next(x for x in md.splitlines() if x.startswith("| tiny/nominal |"))
    assert f"| `{best['law']}` | {float(best['primary_value']):.2f} |" in line


def test_benchmark_refuses_a_reference_of_another_mode_and_an_unknown_law(tmp_path, capsys):
    suite = tiny_suite(tmp_path / "suite")
    ref = tmp_path / "ref.csv"
    with ref.open("w") as f:
        f.write("law,suite_version,mode,case,level,status\nx,7,full,tiny/nominal,double-integrator,ok\n")
    code, _, err = run_cli(["benchmark", "wang_xin_2013", "--out", str(tmp_path / "o"), "--quick", "--levels",
                            "double-integrator", "--suite", str(suite), "--workers", "1", "--no-plots",
                            "--against", str(ref)], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "ref.csv" in err and "'mode'" in err and "quick" in err and "full" in err
    code, _, err = run_cli(["benchmark", "no_such_law", "--out", str(tmp_path / "o2"), "--quick",
                            "--suite", str(suite)], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "law" in err and "no_such_law" in err
    assert not (tmp_path / "o2").exists()  # refused before anything was written
