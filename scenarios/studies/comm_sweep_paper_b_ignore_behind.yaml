# Latency x packet loss on the neighbour links (and the reference link) of paper_b_ignore_behind, at the
# point-mass and 6-DOF levels: where does the formation or the safety margin break down?
name: comm_sweep_paper_b_ignore_behind
description: "paper_b_ignore_behind: link latency x Bernoulli packet loss, point mass and 6-DOF"
base: ../paper_b_ignore_behind.yaml
levels: [point-mass, jsbsim]
overrides:
  communication: {enabled: true, update_rate_hz: 10.0, latency_jitter_s: 0.05, hold: last,
                  loss: {model: bernoulli}}
grid:
  communication.latency_s: [0.0, 0.2, 0.5, 1.0]
  communication.loss.probability: [0.0, 0.3, 0.6]
