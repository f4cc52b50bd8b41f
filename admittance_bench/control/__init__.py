"""Controllers of the paper's Fig. 1, as pure math: arrays in, arrays out, batched over runs.

- outer loop (admittance adaptation): ``lqr``, ``critic``, ``fixed``, ``identified``
- ``clik``: closed-loop inverse kinematics, eq. (60)
- inner loop (torque): ``rbfnn``, ``prbfnn``, ``pd``, ``computed_torque``

The interfaces every controller implements are in ``admittance_bench.control.interfaces``.
"""
