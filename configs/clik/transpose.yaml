# CLIK eq. (60): dq_r = K_a J^T (x_r - kappa(q_r)), the paper's Jacobian transpose.
defaults:
  - transpose_schema
  - _self_
name: transpose
method: transpose
gain: 20.0
