defaults:
  - /recorder_schema@_here_
  - _self_
name: "off"
enabled: false
