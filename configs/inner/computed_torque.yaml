# Upper bound: exact inverse dynamics of the true model (mj_inverse); no learner can beat it.
defaults:
  - /inner_computed_torque_schema@_here_
  - _self_
name: computed_torque
