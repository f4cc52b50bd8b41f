"""Model-level closed loop of the outer controllers: chi_{k+1} = A_bar(k) chi_k + B_bar(k) f_k.

The environment of paper eq. (76), with a rate of variation omega [rad/sample] (the paper: 0.05):
A_e(k) = 0.99 - 0.01 / c(k), B_e(k) = -0.01 / c(k), c(k) = 0.15 (sin(omega k) + 1.1).

x_d of (54) decays (G = 0.98) and nothing the force does excites it, so the desired trajectory is
restarted every ``restart_every`` samples at x_d ~ N(0, 1) (one stream per run); the restart is
not a transition (the controller learns from chi_next = A_bar chi + B_bar f, then chi jumps).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from admittance_bench.control.admittance import augmented_system
from admittance_bench.control.outer.seeding import child_seed, run_seeds


def paper_env(omega: np.ndarray | float = 0.05, phase: np.ndarray | float = 0.0) -> Callable:
    """Eq. (76) with rate omega [rad/sample] (scalar or (B,)): k -> (A_e (B,), B_e (B,))."""
    w, ph = np.atleast_1d(np.asarray(omega, float)), np.atleast_1d(np.asarray(phase, float))

    def model(k: int) -> tuple[np.ndarray, np.ndarray]:
        c = 0.15 * (np.sin(w * k + ph) + 1.1)
        return 0.99 - 0.01 / c, -0.01 / c

    return model


def rollout(controller, env_model, G: float, T: int, n_runs: int, seed, restart_every: int = 50):
    """Run T samples; returns dict of gains (T, B, 1, 2), chi (T, B, 2), f (T, B, 1)."""
    seeds = run_seeds(seed, n_runs)
    controller.reset(n_runs, [child_seed(s, 0) for s in seeds])
    env_rngs = [np.random.default_rng(child_seed(s, 1)) for s in seeds]
    chi = np.zeros((n_runs, 2))
    gains = np.empty((T, n_runs, 1, 2))
    chis = np.empty((T, n_runs, 2))
    forces = np.empty((T, n_runs, 1))
    for k in range(T):
        if k % restart_every == 0:
            chi[:, 1] = [r.standard_normal() for r in env_rngs]
        gains[k] = controller.admittance_gain(k)
        f = controller.act(chi, k)
        A, B = augmented_system(*env_model(k), G)
        chi_next = np.einsum("bij,bj->bi", A, chi) + np.einsum("bij,bj->bi", B, f)
        controller.update(chi, f, chi_next, k)
        chis[k], forces[k] = chi, f
        chi = chi_next
    return {"gain": gains, "chi": chis, "f": forces}
