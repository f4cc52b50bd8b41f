# The paper's PRBFNN (Sec. III-D, IV-A): starts from the same 256-node lattice, prunes nodes whose
# activation stays below pi over a window (75), adds nodes near the input (13)-(16).
defaults:
  - /inner_prbfnn_schema@_here_
  - _self_
name: prbfnn
kp: [40.0, 30.0, 25.0, 30.0, 20.0, 6.0, 7.0]
kv: [2.0, 3.0, 2.0, 2.0, 1.8, 1.5, 0.8]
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
prune_threshold: 0.1
prune_window_s: 10.0
prune_repeat: false
gamma: 0.5
