# Deep RL on the model level of Sec. IV-B (admittance_bench/Admittance-v0): SAC or PPO of skrl
# (rl.algo) for rl.total_steps environment steps, the greedy policy scored against the LQR
# oracle on held-out seeds. Writes policy.npz, policy.json, learning_curve.csv and
# learning_curve.png beside metrics.json; `outer=policy outer.checkpoint=RUN_DIR` runs the
# policy in the other experiments. Needs the rl extra: pip install -e ".[rl]".
defaults:
  - /experiment_schema@_here_
  - /rl_schema@_global_.rl
  - _self_
name: train_rl
parts: [train_rl]
