# A policy trained by experiment=train_rl: f = action_scale pi(obs), its gain the Jacobian
# d f / d chi; `checkpoint` is the training run's folder (policy.npz, policy.json).
defaults:
  - /outer_policy_schema@_here_
  - _self_
name: policy
