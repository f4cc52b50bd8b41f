# Paper Sec. IV-B: critic learning vs LQR on the exact discrete environment model.
defaults:
  - /experiment_schema@_here_
  - _self_
name: admittance
parts: [admittance]
