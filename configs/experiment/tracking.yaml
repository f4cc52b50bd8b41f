# Paper Sec. IV-A: PRBFNN vs conventional RBFNN torque control on the Baxter arm in MuJoCo.
defaults:
  - /experiment_schema@_here_
  - _self_
name: tracking
parts: [tracking]
