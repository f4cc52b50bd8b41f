# A constant admittance gain iota = [iota_x, iota_d] (f = iota chi, eq. (58)).
defaults:
  - /outer_fixed_schema@_here_
  - _self_
name: fixed
gain: [0.35, -0.53]
