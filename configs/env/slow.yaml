# Eq. (76) varying 20 times more slowly: the critic can track the time-varying LQR gain.
defaults:
  - /env_schema@_here_
  - _self_
name: slow
profile: paper
period_s: 0.01
force_scale: 1000.0
rate: 0.05
