"""The bank of critics over the phase: DARE gains on constant and two-regime environments."""

import numpy as np
import pytest
from outer_loop_sim import augmented, eq76

from admittance_bench.control.lqr import solve_dare
from admittance_bench.control.outer import CriticBankController, CriticController
from admittance_bench.errors import ConfigError

S_BAR = np.array([[1.0, -1.0], [-1.0, 1.0]])  # (56) with S = 1


def rel_err(gain, K):
    return np.linalg.norm(gain - K) / np.linalg.norm(K)


def run(ctrl, system, T, n_runs, seed, learn=None, restart_every=50):
    """T samples of chi_{k+1} = A(k) chi_k + B(k) f_k, x_d ~ N(0, 1) every restart_every samples;
    learn(k) -> bool says whether the transition at k is learned. Returns the gains (T, B, 1, 2)."""
    ctrl.reset(n_runs, seed)
    rngs = [np.random.default_rng([999, i]) for i in range(n_runs)]
    chi = np.zeros((n_runs, 2))
    gains = np.empty((T, n_runs, 1, 2))
    for k in range(T):
        if k % restart_every == 0:
            chi[:, 1] = [r.standard_normal() for r in rngs]
        gains[k] = ctrl.admittance_gain(k)
        f = ctrl.act(chi, k)
        A, B = system(k)
        chi_next = np.einsum("ij,bj->bi", A, chi) + np.einsum("ij,bj->bi", B, f)
        mask = None if learn is None else np.full(n_runs, bool(learn(k)))
        ctrl.update(chi, f, chi_next, k, mask)
        chi = chi_next
    return gains


@pytest.mark.parametrize("kernel", ["tent", "bin"])
def test_bank_reaches_the_dare_gain_in_every_phase_of_a_constant_environment(kernel):
    A, B = augmented(*eq76(94.0))
    K, _ = solve_dare(A[0], B[0], S_BAR, 1.0)
    ctrl = CriticBankController(cycle=40.0, experts=8, kernel=kernel)
    gains = run(ctrl, lambda k: (A[0], B[0]), 2000, 2, seed=3)
    np.testing.assert_array_equal(gains[0], 0.0)  # zero initial gain
    for j in range(8):
        assert rel_err(ctrl.expert_gain[:, j], K[None]) < 1e-6, j
    assert max(rel_err(g, K) for g in gains[-40:, 0]) < 1e-6  # every phase of the last cycle


def two_regimes(N):
    """eq. (76) frozen at c = 0.165 for N samples, then at c = 0.0151 for N samples, repeating."""
    models = [augmented(*eq76(0.0)), augmented(*eq76(94.0))]
    dares = [solve_dare(A[0], B[0], S_BAR, 1.0)[0] for A, B in models]
    return (lambda k: tuple(x[0] for x in models[(k // N) % 2])), dares


def test_bank_with_the_regime_given_reaches_each_regimes_dare_gain():
    N = 300
    system, (K1, K2) = two_regimes(N)
    assert rel_err(K1, K2) > 0.3  # the regimes' gains differ: one gain cannot fit both
    ctrl = CriticBankController(cycle=2.0 * N, experts=2, kernel="bin")
    # the switching transitions (value of the other regime as target) left out: exact
    gains = run(ctrl, system, 6 * N, 2, seed=1, learn=lambda k: k % N != 0)
    assert rel_err(ctrl.expert_gain[:, 0], K1[None]) < 1e-6
    assert rel_err(ctrl.expert_gain[:, 1], K2[None]) < 1e-6
    assert rel_err(gains[-1, 0], K2) < 1e-6 and rel_err(gains[-N - 1, 0], K1) < 1e-6
    # with them, one transition in N has the other regime's value as its target: a bias that
    # falls as 1/N, while the paper's critic, one Q-function for both regimes, stays 30 % off
    errors = []
    for n in (N // 2, N):
        system, (K1, K2) = two_regimes(n)
        ctrl = CriticBankController(cycle=2.0 * n, experts=2, kernel="bin")
        run(ctrl, system, 6 * n, 1, seed=1)
        errors.append(
            max(
                rel_err(ctrl.expert_gain[:, 0], K1[None]), rel_err(ctrl.expert_gain[:, 1], K2[None])
            )
        )
    assert errors[1] < 0.6 * errors[0] and errors[1] < 0.1
    gains = run(CriticController(forgetting=1.0), system, 6 * N, 1, seed=1)
    assert min(rel_err(gains[-N - 1, 0], K1), rel_err(gains[-1, 0], K2)) > 0.3


def test_bank_phase_weights_interpolate_between_neighbouring_experts():
    ctrl = CriticBankController(cycle=10.0, experts=4)
    assert ctrl.phase_weights(0) == [(0, 1.0)]
    assert ctrl.phase_weights(5) == [(2, 1.0)]
    (j0, w0), (j1, w1) = ctrl.phase_weights(9)  # phase 3.6 of 4: experts 3 and 0 (wraps)
    assert (j0, j1) == (3, 0) and np.isclose(w0, 0.4) and np.isclose(w1, 0.6)
    assert ctrl.phase_weights(19) == ctrl.phase_weights(9)  # one cycle later
    # the default cycle is eq. (76)'s, 2 pi / (0.05 rate) samples
    assert np.isclose(CriticBankController(rate=0.5).cycle, 2.0 * np.pi / 0.025)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"cycle": 10.0, "experts": 11}, r"outer.experts=11 is invalid: allowed is an integer"),
        ({"experts": 0}, "outer.experts=0 is invalid"),
        ({"kernel": "gauss"}, "outer.kernel='gauss' is invalid: allowed is tent or bin"),
        ({"cycle": 0.0}, "outer.cycle"),
        ({"rate": -1.0}, "outer.rate"),
        ({"forgetting": 0.0}, "outer.forgetting"),
        ({"noise_std": -1.0}, "outer.noise_std"),
    ],
)
def test_bank_rejects_bad_knobs(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        CriticBankController(**kwargs)
