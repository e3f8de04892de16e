#!/usr/bin/env bash
# Regenerate every kept report in reports/ on the current code, from the repository root:
#
#     scripts/regenerate_reports.sh [--benchmarks]
#
# The comparisons are flown again (seed 1, the scenarios' own); the study reports are rebuilt
# from their kept results.csv, except gust_sweep_b, whose report plots its worst runs from
# histories and is flown again (82 runs, about 1.5 min on 2 cores), and placement_paper_b,
# whose kept report is a summary of a batch kept outside reports/ (600 runs, flown again
# unless runs/placement_paper_b holds them; about 12 min on 2 cores). The data sheets follow;
# the benchmarks (machine-dependent timings) only with --benchmarks. Then what the kept
# reports do not show is removed: histories, Tacview replays, batch bookkeeping. Steps run one
# after the other (the machine may be shared). See reports/README.md.
set -euo pipefail
cd "$(dirname "$0")/.."
uavform() { python -m uavform.cli "$@"; }

for scenario in paper_a paper_b paper_b_ignore_behind paper_a_rho80 grid16_obstacles; do
    uavform compare "scenarios/$scenario.yaml" --out "reports/$scenario" --force
    rm -f "reports/$scenario/replay.acmi" reports/"$scenario"/*/history.npz
done

# every kept study flown again (a few minutes in all on 2 cores), so that its table carries what
# the code records now (the escape bounds, the interpolated collision times), then its report;
# only the kept files stay (no run folders)
for study in readings_paper_a readings_paper_b convergence_paper_a convergence_paper_b comm_sweep_paper_b \
             sensing_sweep_paper_a dispersion_mc_a faults_paper_a airframe_gap_a airframe_gap_a_uav7 \
             airframe_gap_b airframe_gap_b_uav7 limits_b laws_paper_a laws_paper_b laws_grid16 laws_vee6; do
    uavform batch "scenarios/studies/$study.yaml" --out "runs/regenerate/$study" --force
    mkdir -p "reports/$study"
    for kept in results.csv summary.json study.json timings.csv refine.json; do
        if [[ -f "runs/regenerate/$study/$kept" ]]; then cp "runs/regenerate/$study/$kept" "reports/$study/"; fi
        if [[ -f "runs/regenerate/$study/refine/$kept" ]]; then
            mkdir -p "reports/$study/refine" && cp "runs/regenerate/$study/refine/$kept" "reports/$study/refine/"
        fi
    done
    uavform report "reports/$study"
done
# the 10,000-run refine example: flown and reported in runs/ (its full table is ~24 MB); kept
# are its report, summary, refine table, the worst runs' rows and a reduced table
uavform batch scenarios/studies/refine_paper_b.yaml --out runs/refine_paper_b --force
uavform report runs/refine_paper_b
python scripts/keep_refine_report.py runs/refine_paper_b reports/refine_paper_b
uavform offset-study scenarios/studies/offset_paper_b.yaml --out reports/offset_paper_b --force
rm -rf reports/offset_paper_b/histories reports/offset_paper_b/runs
uavform placement-study scenarios/studies/placement_paper_b.yaml \
    --runs runs/placement_paper_b --out reports/placement_paper_b
uavform batch scenarios/studies/gust_sweep_b.yaml --out reports/gust_sweep_b --force
uavform report reports/gust_sweep_b --plotted 3   # three worst runs drawn: the kept reports stay under 10 MB
rm -rf reports/gust_sweep_b/histories reports/gust_sweep_b/runs
uavform benchmark wang_xin_2013 limit_aware consensus_apf --out reports/benchmark --batch runs/benchmark --force
uavform benchmark wang_xin_2013 limit_aware consensus_apf --quick --out reports/benchmark/quick \
    --batch runs/benchmark-quick --force

uavform roll-agility --airframe uav20 --factor 1 3 10 30 \
    --out reports/airframe_gap_b/roll_agility.md
uavform roll-agility --airframe uav7 --factor 1 3 10 \
    --out reports/airframe_gap_b_uav7/roll_agility.md
uavform airframe-sheet
uavform airframe-sheet --airframe uav7
uavform autopilot-test --report reports/autopilot.md --force
uavform autopilot-test --airframe uav7 --report reports/autopilot_uav7.md --force
if [[ "${1:-}" == "--benchmarks" ]]; then
    git worktree add /tmp/before 52d4294 && python benchmarks/run.py --before /tmp/before
fi
# the figures recompressed losslessly (same pixels, ~12 % smaller): reports/ stays under 10 MB
python scripts/compact_reports.py
du -sh reports
