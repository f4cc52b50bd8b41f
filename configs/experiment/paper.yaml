# The paper's two comparisons (Sec. IV-A, IV-B) and the full loop of Fig. 1, at a quick setting
# (about 2 minutes on a 2-core machine: 116 s measured). How we read the paper:
# experiments/paper/README.md.
defaults:
  - /experiment_schema@_here_
  - _self_
name: paper
parts: [tracking, admittance, full_stack]
