"""Outer-loop controllers (admittance adaptation, paper Sec. III-A to III-C).

All implement ``admittance_bench.control.interfaces.OuterController`` and are batched over runs:

- ``LQRController``: model-based baseline on the true (A_e(k), B_e(k)), recursion (27) or DARE;
- ``CriticController``: the paper's model-free critic learning (Q-function, EWRLS, VI);
- ``CriticBankController``: one critic per phase of a recurring environment, experience pooled
  across its cycles;
- ``FixedController``: a constant admittance gain;
- ``IdentifiedController``: EWRLS identification of (A, B), then (27) or the DARE on the estimate.
"""

from typing import TYPE_CHECKING

from admittance_bench.control.outer.critic import CriticController
from admittance_bench.control.outer.critic_bank import CriticBankController
from admittance_bench.control.outer.fixed import FixedController
from admittance_bench.control.outer.identified import IdentifiedController
from admittance_bench.control.outer.lqr_controller import LQRController

__all__ = [
    "CriticBankController",
    "CriticController",
    "FixedController",
    "IdentifiedController",
    "LQRController",
]

if TYPE_CHECKING:  # mypy checks that each implements the Protocol
    from admittance_bench.control.interfaces import OuterController
    from admittance_bench.control.outer.policy import PolicyController

    _OUTER: tuple[type[OuterController], ...] = (
        CriticBankController, CriticController, FixedController, IdentifiedController,
        LQRController, PolicyController,
    )  # fmt: skip
