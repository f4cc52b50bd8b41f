# Baseline: PD with gravity compensation from the true model (no learning).
defaults:
  - /inner_pd_schema@_here_
  - _self_
name: pd
kp: [40.0, 30.0, 25.0, 30.0, 20.0, 6.0, 7.0]
kv: [2.0, 3.0, 2.0, 2.0, 1.8, 1.5, 0.8]
