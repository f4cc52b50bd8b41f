# Indirect adaptive baseline: least-squares identification of the environment row, then the
# forward Riccati recursion on the estimates. No prior knowledge of the environment.
# By default the row is fitted for the force, f = alpha x + gamma (x' - x) (the stiffness and the
# damping, time-local of order outer.time_order, forgetting outer.forgetting; G by its own scalar
# fit); outer.regressors=env_row fits x' = a x + b f instead. The EWRLS of the whole augmented
# model [x, x_d, f] -> chi': outer.regressors=full outer.time_order=0 outer.forgetting=0.75
defaults:
  - /outer_identified_schema@_here_
  - _self_
name: identified
