"""A controller of your own, benchmarked without editing the package (README, "Your controller").

Run it with:  PYTHONPATH=experiments/custom_controller admittance-bench experiment=admittance \
                  outer=custom outer._target_=mylab.ProportionalAdmittance +outer.stiffness=0.3
"""

import numpy as np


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
