# Each run saves recording.rrd (open it with `rerun recording.rrd`).
defaults:
  - /recorder_schema@_here_
  - _self_
name: rerun
enabled: true
robot_rate_hz: 50.0
