# Monte Carlo on scenario A (one obstacle off the paths): every UAV's initial position is
# dispersed by 20 m per axis and its speed by 2 m/s, 40 samples, each flown with two gust
# seeds at all three fidelity levels. Sample k starts identically at every level and seed,
# so the report pairs the levels run by run. 3 levels x 2 seeds x 40 samples = 240 runs at
# the paper's full 100 s (the kept batch's summary.json records its wall time). A sample that starts inside a
# collision region is recorded as invalid_input and the batch goes on.
name: dispersion_mc_a
description: "paper_a: Monte Carlo over initial position/speed dispersion and gust seeds, three fidelity levels"
base: ../paper_a.yaml
levels: [double-integrator, point-mass, jsbsim]
seeds: {count: 2, start: 1}
samples:
  count: 40
  seed: 2013
  position_sigma_m: 20.0  # per axis, per UAV
  speed_sigma_mps: 2.0
keep_history: false  # 240 histories would be ~400 MB; the report says how to re-run one
