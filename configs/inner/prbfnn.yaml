# The paper's PRBFNN (Sec. III-D, IV-A): starts from the same 256-node lattice, prunes nodes whose
# activation stays below pi over a window (75), adds nodes near the input (13)-(16).
defaults:
  - /inner_prbfnn_schema@_here_
  - _self_
name: prbfnn
kp: [40.0, 30.0, 25.0, 30.0, 20.0, 6.0, 7.0]
kv: [2.0, 3.0, 2.0, 2.0, 1.8, 1.5, 0.8]
# lattice box of Z = [q, dq, alpha, dalpha] [rad, rad/s, rad/s, rad/s^2], one row per right-arm
# joint; a network uses the rows of its joints. s1's row is the paper's tested joint's box: it
# covers the transient of the first second (alpha ~ K_p e reaches -23, dalpha +-60 while the
# weights learn gravity). The other rows: q spans the joint's range (so no configuration leaves
# the lattice; e1 sits at 1.9 rad in the home pose, outside s1's +-1.2), dq +-2 rad/s (the URDF's
# shoulder/elbow limit 1.5 with margin), and alpha, dalpha s1's +-25, +-60 scaled by K_p,i / K_p,s1
# (alpha - dq_r = K_p e: the same position error gives K_p-proportional alpha). Measured with
# experiments/inner_loop/seven_joints.py (all seven joints on q0 + 0.3 sin(t / T_i) from home):
# every joint stays inside its row but for s1's first-second sag (dq 2.3, dalpha -67), as in Sec. IV-A
z_low:
  - [-1.7, -2.0, -35.0, -80.0]   # s0
  - [-1.2, -2.0, -25.0, -60.0]   # s1: the paper's box (Sec. IV-A)
  - [-3.05, -2.0, -20.0, -50.0]  # e0
  - [-0.05, -2.0, -25.0, -60.0]  # e1
  - [-3.06, -2.0, -15.0, -40.0]  # w0
  - [-1.57, -2.0, -5.0, -12.0]   # w1
  - [-3.06, -2.0, -6.0, -14.0]   # w2
z_high:
  - [1.7, 2.0, 35.0, 80.0]
  - [1.2, 2.0, 25.0, 60.0]
  - [3.05, 2.0, 20.0, 50.0]
  - [2.62, 2.0, 25.0, 60.0]
  - [3.06, 2.0, 15.0, 40.0]
  - [2.09, 2.0, 5.0, 12.0]
  - [3.06, 2.0, 6.0, 14.0]
# networks (default shared): one network on Z of the tested joint(s), outputs all 7 joints (the
# held joints' gravity is learned too; Sec. IV-A). per_joint: one network per joint i on its own
# Z_i, output F-hat_i only (the seven-joint tasks), each on its row of z_low/z_high (or one (4,)
# box for all).
# nodes_per_joint (default 81), nodes of each per_joint network: 3 per axis of its Z_i (3^4 = 81;
# 567 for seven joints). On all
# seven joints (experiments/inner_loop/seven_joints.py, home, 30 s) 81 tracks as well as 256 for
# rbfnn (RMS s0..w2 3.5 12.8 5.1 9.9 1.5 5.1 0.4 mrad against 1.5 15.2 5.1 10.6 1.6 5.6 0.5) and
# better for prbfnn (3.6 5.4 5.5 4.4 1.5 3.8 0.5 against 30.8 6.4 20.5 4.7 3.4 2.5 0.4: its wide
# 256-node lattices lose nodes to pruning (75) the arm needs later), at a third of the cost
# Gamma: the paper prints Gamma^-1 in (63) and "learning rate Gamma = 0.01"; neither reading
# learns on this Baxter (0.01: too slow to catch gravity; 100: unstable), 1.0 does
learning_rate: 1.0
prune_repeat: false
