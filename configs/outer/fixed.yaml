# A constant admittance gain iota = [iota_x, iota_d] (f = iota chi, eq. (58)).
defaults:
  - fixed_schema
  - _self_
name: fixed
gain: [0.35, -0.53]
