# Paper Fig. 1 in MuJoCo: contact plugin, outer loop, CLIK, inner loop.
defaults:
  - /experiment_schema@_here_
  - _self_
name: full_stack
parts: [full_stack]
