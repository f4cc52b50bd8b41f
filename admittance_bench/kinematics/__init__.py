"""Joint selections and serial-chain kinematics from arrays of an ``MjModel``.

Below both ``env/`` (which evaluates contact Jacobians) and ``control/`` (CLIK, model-based inner
loops): it imports neither.
"""

from admittance_bench.kinematics.chain import SiteChain, point_jacobian
from admittance_bench.kinematics.joints import JointSelection, hold_configuration, select_joints

__all__ = ["JointSelection", "SiteChain", "hold_configuration", "point_jacobian", "select_joints"]
