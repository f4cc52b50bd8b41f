# CLIK eq. (60): dq_r = K_a J^T (x_r - kappa(q_r)), the paper's Jacobian transpose.
defaults:
  - /clik_transpose_schema@_here_
  - _self_
name: transpose
