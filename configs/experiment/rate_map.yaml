# The error-versus-rate map: every learner on eq. (76) at env.rate in {1, 0.4, 0.2, 0.1, 0.05}
# (1 = the paper's 0.05 rad/sample), seeds seed .. seed + seeds - 1 batched, model level.
# Writes rate_map.csv, rate_map.md and rate_map.png beside metrics.json.
defaults:
  - /experiment_schema@_here_
  - _self_
name: rate_map
parts: [rate_map]
