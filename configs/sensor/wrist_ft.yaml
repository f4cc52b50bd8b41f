# A six-axis wrist force/torque sensor of the kind mounted on research arms, read at the 1 kHz
# physics step: 0.1 N of white noise per axis (the order of a strain-gauge sensor's force
# resolution), an uncompensated offset of a few tenths of a newton (what a tare drifts by over
# an hour of use: the controllers are not told), the 100 Hz first-order low-pass a control
# stack puts on the raw stream (noise down to 0.1 * sqrt((1 - a) / (1 + a)) = 0.056 N at a = exp(-2 pi 0.1))
# and 2 ms of transport delay (two samples of a 1 kHz EtherCAT/UDP stream).
defaults:
  - /sensor_schema@_here_
  - _self_
name: wrist_ft
noise_std_N: 0.1
bias_N: [0.3, -0.2, 0.25]
lowpass_hz: 100.0
delay_samples: 2
