# A time-invariant environment: eq. (76) frozen at k = 0 (c = 0.165), where the critic must
# reach the DARE gain.
defaults:
  - /env_schema@_here_
  - _self_
name: constant
profile: constant
period_s: 0.01
force_scale: 1000.0
stiffness: 1.165
damping: 0.165
