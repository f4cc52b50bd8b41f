# Your own outer loop: outer=custom outer._target_=your.module.Class (+outer.<param>=value ...).
# The class implements admittance_bench.control.interfaces.OuterController and may accept any of
# the run-time keyword arguments env_model, S, R, G, period.
name: custom
_target_: ???
