"""A controller of your own, benchmarked without editing the package (README, "Your controller").

Run them with:  PYTHONPATH=experiments/custom_controller admittance-bench experiment=admittance \
                    outer=custom outer._target_=mylab.ProportionalAdmittance +outer.stiffness=0.3
                PYTHONPATH=experiments/custom_controller admittance-bench experiment=tracking \
                    inner=custom inner._target_=mylab.JointPD
"""

import numpy as np

from admittance_bench.control.interfaces import InnerTelemetry


class ProportionalAdmittance:
    """A fixed admittance f = -k (x - x_d): the interface every outer loop implements."""

    def __init__(self, stiffness: float = 0.3):
        self.k = stiffness

    def reset(self, n_runs, seed):
        self.gain = np.tile([[[-self.k, self.k]]], (n_runs, 1, 1))  # iota (B, 1, 2)

    def admittance_gain(self, k):
        return self.gain

    def act(self, chi, k):
        return np.einsum("bmn,bn->bm", self.gain, chi)  # f = iota chi, (B, 1)

    def update(self, chi, f, chi_next, k, learn=None):
        pass  # nothing to learn

    def diagnostics(self):
        return {}


class JointPD:
    """tau = K_p (q_r - q) + K_d (q_r' - q') + tau_e, no gravity model (the arm sags): the
    interface every inner loop implements."""

    def __init__(self, joints, kp=400.0, kd=40.0, **unused):
        n = len(joints)
        self.kp, self.kd = np.full(n, float(kp)), np.full(n, float(kd))

    def reset(self, n_runs, seed):
        pass  # no state

    def torque(self, q, dq, q_r, dq_r, ddq_r, tau_e, dt):
        return self.kp * (q_r - q) + self.kd * (dq_r - dq) + tau_e  # (B, n) [N m]

    def telemetry(self):
        return InnerTelemetry(kp=self.kp)  # no estimate F-hat, weights or nodes

    def diagnostics(self):
        return {}
