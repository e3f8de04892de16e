# Benchmark suite (scenarios/benchmark/README.md): scenario B flown by a mixed formation
# (scenarios/paper_b_mixed.yaml: aerosonde, uav7, uav20, uav20 at s = 0.5, obstacle 1 on a
# uav20's path, obstacle 2 on the aerosonde's), each UAV with its own airframe and limits.
name: bench_mixed_b
description: "paper_b_mixed: scenario B scaled (s = 0.5), aerosonde, uav7, uav20, uav20; obstacles on the paths of UAVs 3 and 1"
base: ../paper_b_mixed.yaml
levels: [double-integrator, point-mass, jsbsim]
cases:
  nominal: {}
