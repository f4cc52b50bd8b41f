# Speed of the whole closed loop of Fig. 1 against bare mj_step, single and batched;
# experiment.benchmark.task=press3d (or wipe) times a seven-joint task instead, against bare
# mj_step of its own scene (with its own CLIK and settling, per-joint networks).
defaults:
  - /experiment_schema@_here_
  - _self_
name: benchmark
parts: [benchmark]
