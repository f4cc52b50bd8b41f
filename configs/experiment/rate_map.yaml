# The error-versus-rate map: every learner on eq. (76) at env.rate in {1, 0.4, 0.2, 0.1, 0.05}
# (1 = the paper's 0.05 rad/sample), seeds seed .. seed + seeds - 1 batched, model level.
# Writes rate_map.csv, rate_map.md and rate_map.png beside metrics.json. The learners sac and
# ppo (not in the default list; the rl extra) are trained at each rate and seed with the rl.*
# settings of experiment=train_rl, rl.total_steps environment steps each.
defaults:
  - /experiment_schema@_here_
  - /rl_schema@_global_.rl
  - _self_
name: rate_map
parts: [rate_map]
