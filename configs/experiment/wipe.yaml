# @package _global_
# press3d plus a tangential path on the surface (experiment.wipe.path=line|circle at
# path_speed_m_s), against the contact plugin's friction (env.friction_viscous,
# env.friction_coulomb). Choices and measured tables: experiments/wipe/README.md.
defaults:
  - /experiment_schema@experiment
  - override /clik: dls
  - _self_
experiment:
  name: wipe
  parts: [wipe]
clik:
  orientation: true
# a cloth or sponge on a varnished table: Coulomb mu = 0.3, plus viscous 10 N s/m (0.5 N at the
# path's 0.05 m/s); experiments/wipe/README.md gives the reasons
env:
  friction_coulomb: 0.3
  friction_viscous: 10.0
