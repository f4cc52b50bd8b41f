# Model-based baseline: the LQR gain of the true (A_e(k), B_e(k)); `mode: recursion` is the
# time-varying recursion (27) from P(0) = 0, `mode: dare` the frozen-time DARE (26).
defaults:
  - /outer_lqr_schema@_here_
  - _self_
name: lqr
