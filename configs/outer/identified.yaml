# Indirect adaptive baseline: least-squares identification of the environment row
# x' = a x + b f (time-local, order outer.time_order, forgetting outer.forgetting; G by its own
# scalar fit), then the forward Riccati recursion on the estimates. No prior knowledge of the
# environment. The EWRLS of the whole augmented model [x, x_d, f] -> chi':
# outer.regressors=full outer.time_order=0 outer.forgetting=0.75
defaults:
  - /outer_identified_schema@_here_
  - _self_
name: identified
