# @package _global_
# The right hand presses a planar compliant surface with all seven joints: a table top from above
# (experiment.press3d.surface=table) or a wall (surface=wall), tilted by tilt_deg. The admittance
# acts along the surface normal; CLIK (damped least squares, position and orientation) holds the
# hand's tangential position and orientation. Choices and measured tables:
# experiments/press3d/README.md.
defaults:
  - /experiment_schema@experiment
  - override /clik: dls
  - _self_
experiment:
  name: press3d
  parts: [press3d]
clik:
  orientation: true
