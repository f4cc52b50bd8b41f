# Eq. (76): A_e(k) = 0.99 - 0.01/c(k), B_e(k) = -0.01/c(k), c(k) = 0.15 (sin(0.05 k) + 1.1),
# i.e. C = c(k), K = 1 + c(k) sampled at T = 0.01 s; the scene scales both by force_scale.
defaults:
  - /env_schema@_here_
  - _self_
name: paper
profile: paper
period_s: 0.01
force_scale: 1000.0
rate: 1.0
