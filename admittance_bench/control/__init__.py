"""Controllers of the paper's Fig. 1, as pure math: arrays in, arrays out, batched over runs.

- outer loop (admittance adaptation): ``lqr``, ``critic``, ``fixed``, ``identified``
- ``clik``: closed-loop inverse kinematics, eq. (60)
- inner loop (torque): ``rbfnn``, ``prbfnn``, ``pd``, ``computed_torque``

The interfaces every controller implements are in ``admittance_bench.control.interfaces``.
"""

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # mypy checks that each inner controller implements the Protocol
    from admittance_bench.control.baselines import ComputedTorqueController, PdGravityController
    from admittance_bench.control.interfaces import InnerController
    from admittance_bench.control.prbfnn import PrbfnnController
    from admittance_bench.control.rbfnn import RbfnnController

    _INNER: tuple[type[InnerController], ...] = (
        ComputedTorqueController, PdGravityController, PrbfnnController, RbfnnController,
    )  # fmt: skip
