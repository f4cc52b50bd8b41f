# CLIK with damped least squares: dq_r = J^T (J J^T + lambda^2 I)^-1 K_a e.
defaults:
  - /clik_dls_schema@_here_
  - _self_
name: dls
method: dls
gain: 50.0
