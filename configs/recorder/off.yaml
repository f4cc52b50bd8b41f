defaults:
  - recorder_schema
  - _self_
name: "off"
enabled: false
