# Conventional adaptive RBFNN (Sec. II-D, eqs. (61)-(63)) on a fixed lattice: 4 nodes per
# dimension of Z = [q, dq, alpha, dalpha] of the tested joint, 4^4 = 256 nodes; the paper's gains.
defaults:
  - rbfnn_schema
  - _self_
name: rbfnn
kp: [40.0, 30.0, 25.0, 30.0, 20.0, 6.0, 7.0]
kv: [2.0, 3.0, 2.0, 2.0, 1.8, 1.5, 0.8]
# lattice box of Z for q_d = sin(t/10) on one joint: [q, dq, alpha, dalpha]
z_low: [-1.2, -0.3, -0.3, -0.3]
z_high: [1.2, 0.3, 0.3, 0.3]
nodes_initial: 256
learning_rate: 0.01
gain_inverse: false
sigma_modification: 0.015
initial_weight: 0.0
