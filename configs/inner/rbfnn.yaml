# Conventional adaptive RBFNN (Sec. II-D, eqs. (61)-(63)) on a fixed lattice: 4 nodes per
# dimension of Z = [q, dq, alpha, dalpha] of the tested joint, 4^4 = 256 nodes; the paper's gains.
defaults:
  - /inner_rbfnn_schema@_here_
  - _self_
name: rbfnn
kp: [40.0, 30.0, 25.0, 30.0, 20.0, 6.0, 7.0]
kv: [2.0, 3.0, 2.0, 2.0, 1.8, 1.5, 0.8]
# lattice box of Z = [q, dq, alpha, dalpha] of the tested joint: it must cover the transient of
# the first second (alpha ~ K_p e reaches -23, dalpha +-60 while the weights learn gravity)
z_low: [-1.2, -2.0, -25.0, -60.0]
z_high: [1.2, 2.0, 25.0, 60.0]
nodes_initial: 256
# shared: one network on Z of the tested joint(s), outputs all 7 joints (the held joints' gravity
# is learned too; Sec. IV-A). per_joint: one network per joint i on its own Z_i with
# nodes_initial nodes each, output F-hat_i only (the seven-joint tasks); z_low/z_high then take
# one (4,) box for every joint or 7 rows, one per right-arm joint s0 s1 e0 e1 w0 w1 w2
networks: shared
# Gamma: the paper prints Gamma^-1 in (63) and "learning rate Gamma = 0.01"; neither reading
# learns on this Baxter (0.01: too slow to catch gravity; 100: unstable), 1.0 does
learning_rate: 1.0
gain_inverse: false
sigma_modification: 0.015
initial_weight: 0.0
