# Soft -> hard -> soft: 0.5 -> 5 -> 0.5 kN/m, a soft foam pad that turns into a stiff block and
# back (a tenfold stiffness jump, the order of magnitude between foam and wood on a force sensor).
# Damping matches the stiffness at one time constant C/K = 0.1 s on both sides, so A_e = 1 - T K/C
# = 0.9 throughout and the step is all in B_e = -T/C (-0.2 -> -0.02 in normalized units): the
# admittance must follow the environment's compliance, not its time constant. Hard from 11 s to
# 14 s of simulated time: experiment=full_stack settles 8 s first, so the outer loop has 3 s of
# soft contact, 3 s of hard and 4 s of soft again. dt C / m = 0.001 * 500 / 3.4 = 0.15 at the
# hard side: the explicit contact damping stays far from its stability bound.
# The switch times suit experiment=full_stack. press3d and wipe (3 s settling + 6 s of contact)
# end at 9 s, before the hard side: run them with env.step_start_s=5 env.step_end_s=7 (hard from
# the 2nd to the 4th second of contact; experiments/press3d/README.md, experiments/wipe/README.md).
defaults:
  - /env_schema@_here_
  - _self_
name: step
profile: step
period_s: 0.01
force_scale: 1000.0
stiffness: 0.5
damping: 0.05
step_stiffness: 5.0
step_damping: 0.5
step_start_s: 11.0
step_end_s: 14.0
