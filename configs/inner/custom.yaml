# Your own inner loop: inner=custom inner._target_=your.module.Class (+inner.<param>=value ...).
# The class implements admittance_bench.control.interfaces.InnerController and may accept any of
# the run-time keyword arguments model, joints, nn_joints.
name: custom
_target_: ???
