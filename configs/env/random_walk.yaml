# A seeded, bounded random walk of log K and log C, from eq. (76) at k = 0 (K = 1.165, C = 0.165,
# x force_scale): per 10 ms sample, uniform increments of at most 5 % (walk_step 0.05, a std of
# 0.05/sqrt(3) = 2.9 %, so about 29 % per second), reflected within a factor 2 either way
# (walk_bound = ln 2): K in 0.58-2.33 kN/m, C in 82-330 N s/m, A_e = 1 - T K/C in 0.72-0.98. The
# walk is the environment's (env.seed, not the run seed: a seed sweep shares one walk, one model
# and one batch), precomputed over horizon_s = 60 s (every experiment's episode fits) and held after.
defaults:
  - /env_schema@_here_
  - _self_
name: random_walk
profile: random_walk
period_s: 0.01
force_scale: 1000.0
stiffness: 1.165
damping: 0.165
walk_step: 0.05
walk_bound: 0.693
seed: 0
horizon_s: 60.0
