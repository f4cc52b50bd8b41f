# The Baxter alone, no environment.
defaults:
  - /scene_schema@_here_
  - _self_
name: free
file: scene.xml
keyframe: home
timestep_s: 0.001
