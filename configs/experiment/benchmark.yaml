# Speed of the whole closed loop of Fig. 1 against bare mj_step, single and batched.
defaults:
  - /experiment_schema@_here_
  - _self_
name: benchmark
parts: [benchmark]
