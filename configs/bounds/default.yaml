# When a run diverges although every number stays finite (admittance_bench/run/bounds.py): a row
# that crosses a bound ends diverged, its reason naming the quantity, row, sample and time. null:
# derived from the task, `factor` times the LQR's own episode on model (4) (eq. (27) along the
# environment's sequence, x_d restarting at x_d(0) every restart period), each with a floor.
defaults:
  - /bounds_schema@_here_
  - _self_
name: default
factor: 100.0            # the derived bounds: factor × the LQR's (factor² for the cost)
force_N: null            # |f| [N]; null: factor × max(LQR's peak |f|, |x_d(0)| force_scale)
position: null           # |x| on model (4) (experiment=admittance, its units); null: factor × max(|x0|, |x_d(0)|, LQR's peak |x|)
workspace_m: 0.5         # |x| in MuJoCo [m]: the hand this far from the surface left the workspace
cost: null               # the running cost (57); null: factor² × max(LQR's cost, R f_ref² + S x_ref² per restart)
gain: null               # largest |iota| entry; null: factor × max(1, largest |K_k| entry of (27))
# MuJoCo loops: |prod (a_k + b_k iota_x,k)| since x_d's last restart, the applied gains' closed loop on
# model (4) (the clamped x_r cannot show it); null: factor² × max(1, the LQR's own)
amplification: null
torque_hold_s: 1.0       # an arm torque at its motor's ctrlrange limit this long [s] (MuJoCo loops)
