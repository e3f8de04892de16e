# The benchmark suite flown by `uavform benchmark LAW` (README.md of this folder; its version
# is the file VERSION). Each study file here is a study of its own (`uavform batch` runs it
# with the scenario's law); every case of each is one benchmark case, "<file>/<case>", flown
# at every level the command is given. `primary` is the metric the scorecard ranks the laws
# by and draws (a flattened metric name, docs/api.md; definitions in docs/metrics.md), with
# the direction that is better; `cases` gives a case its own.
studies:
  - file: paper_a.yaml
    primary: {metric: formation_error_final_m, better: lower}
  - file: paper_b.yaml
    primary: {metric: swarm.obstacle_clearance_min_m, better: higher}
  - file: grid16.yaml
    primary: {metric: swarm.obstacle_clearance_min_m, better: higher}
  - file: vee6.yaml
    primary: {metric: swarm.obstacle_clearance_min_m, better: higher}
  - file: offsets_b.yaml
    primary: {metric: swarm.obstacle_clearance_min_m, better: higher}
  - file: gust_b.yaml
    primary: {metric: formation_error_final_m, better: lower}
  - file: comm_b.yaml
    primary: {metric: formation_error_final_m, better: lower}
  - file: faults_a.yaml
    primary: {metric: formation_error_final_m, better: lower}
    cases:  # the failed UAV glides down by design: the formation that matters is the survivors'
      motor_2: {metric: "fault[0].formation_error_final_m", better: lower}
  - file: mixed_b.yaml
    primary: {metric: swarm.obstacle_clearance_min_m, better: higher}
# --quick: these cases only, each cut to this duration (every obstacle and fault of them is
# met before it)
quick:
  duration_s: 40.0
  cases: [paper_a/nominal, paper_b/nominal, vee6/nominal, offsets_b/offset_0, faults_a/motor_2]
