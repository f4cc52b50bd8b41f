"""Test helper: a model-level closed loop chi_{k+1} = A(k) chi_k + B(k) f_k for outer controllers.

Independent of the package's environment module: eq. (76) is written out here.
"""

from __future__ import annotations

import numpy as np


def eq76(k: float, omega: float = 0.05) -> tuple[float, float]:
    """Paper eq. (76): A_e = 0.99 - 0.01 / c, B_e = -0.01 / c, c = 0.15 (sin(omega k) + 1.1)."""
    c = 0.15 * (np.sin(omega * k) + 1.1)
    return 0.99 - 0.01 / c, -0.01 / c


def augmented(a_e, b_e, G: float = 0.98) -> tuple[np.ndarray, np.ndarray]:
    """(55)-(56) written out: A_bar (B, 2, 2), B_bar (B, 2, 1) for A_e, B_e of shape (B,)."""
    a_e, b_e = np.atleast_1d(a_e), np.atleast_1d(b_e)
    A = np.array([[[a, 0.0], [0.0, G]] for a in a_e])
    B = np.array([[[b], [0.0]] for b in b_e])
    return A, B


def simulate(
    controller, system, T, n_runs, seed, restart_every=None, restart_dims=(1,), restart_ids=None
):
    """Run T samples from chi = 0; every ``restart_every`` samples chi[restart_dims] ~ N(0, 1)
    from a per-run stream seeded by restart_ids[b] (default b), independent of the batch.

    system: k -> (A (B, n, n), B (B, n, m)); returns gains (T, B, m, n), chi (T, B, n), f (T, B, m).
    """
    controller.reset(n_runs, seed)
    A0, B0 = system(0)
    n, m = A0.shape[-1], B0.shape[-1]
    ids = range(n_runs) if restart_ids is None else restart_ids
    rngs = [np.random.default_rng([999, i]) for i in ids]
    chi = np.zeros((n_runs, n))
    gains, chis, forces = (
        np.empty((T, n_runs, m, n)),
        np.empty((T, n_runs, n)),
        np.empty((T, n_runs, m)),
    )
    for k in range(T):
        if restart_every and k % restart_every == 0:
            for b, r in enumerate(rngs):
                chi[b, list(restart_dims)] = r.standard_normal(len(restart_dims))
        gains[k] = controller.admittance_gain(k)
        f = controller.act(chi, k)
        A, B = system(k)
        chi_next = np.einsum("bij,bj->bi", A, chi) + np.einsum("bij,bj->bi", B, f)
        controller.update(chi, f, chi_next, k)
        chis[k], forces[k] = chi, f
        chi = chi_next
    return gains, chis, forces
