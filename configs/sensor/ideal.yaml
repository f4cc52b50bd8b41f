# The exact force on the hand, as the contact plugin computes it (the paper's assumption).
defaults:
  - /sensor_schema@_here_
  - _self_
name: ideal
noise_std_N: 0.0
bias_N: [0.0, 0.0, 0.0]
lowpass_hz: 0.0
delay_samples: 0
