# Indirect adaptive baseline: EWRLS identification of (A_e, B_e), then the Riccati recursion on
# the estimates. No prior knowledge of the environment.
defaults:
  - /outer_identified_schema@_here_
  - _self_
name: identified
