# The Baxter with the compliant environment (contact plugin) in front of its right hand.
defaults:
  - /scene_schema@_here_
  - _self_
name: contact
file: scene_contact.xml
keyframe: home
timestep_s: 0.001
