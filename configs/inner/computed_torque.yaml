# Upper bound: exact inverse dynamics of the true model (mj_inverse); no learner can beat it.
defaults:
  - computed_torque_schema
  - _self_
name: computed_torque
