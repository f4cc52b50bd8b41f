"""solve_dare and riccati_recursion against closed forms, the DARE residual and a hand loop."""

import numpy as np
import pytest

from admittance_bench.control.lqr import (
    riccati_recursion,
    riccati_step,
    solve_dare,
    solve_dare_batched,
)
from admittance_bench.errors import ConfigError


def scalar_dare(a: float, b: float, q: float, r: float) -> tuple[float, float]:
    """Positive root of b^2 p^2 + (r (1 - a^2) - q b^2) p - q r = 0 and K = -a b p / (r + b^2 p)."""
    c1 = r * (1.0 - a * a) - q * b * b
    p = (-c1 + np.sqrt(c1 * c1 + 4.0 * b * b * q * r)) / (2.0 * b * b)
    return -a * b * p / (r + b * b * p), p


@pytest.mark.parametrize(
    "a,b,q,r",
    [(0.9, 1.0, 1.0, 1.0), (1.2, 0.5, 2.0, 0.3), (0.93, -0.06, 1.0, 1.0), (-0.5, 2.0, 0.1, 5.0)],
)
def test_solve_dare_scalar_closed_form(a, b, q, r):
    K, P = solve_dare(a, b, q, r)
    K_ref, P_ref = scalar_dare(a, b, q, r)
    assert K.shape == (1, 1) and P.shape == (1, 1)
    assert P[0, 0] == pytest.approx(P_ref, rel=1e-10)
    assert K[0, 0] == pytest.approx(K_ref, rel=1e-10)
    assert abs(a + b * K[0, 0]) < 1.0


def test_solve_dare_matches_scipy_and_satisfies_dare():
    import scipy.linalg

    rng = np.random.default_rng(3)
    A = rng.normal(size=(3, 3))
    B = rng.normal(size=(3, 2))
    Q = np.diag([1.0, 2.0, 0.5])
    R = np.array([[1.0, 0.2], [0.2, 2.0]])
    K, P = solve_dare(A, B, Q, R)
    P_sp = scipy.linalg.solve_discrete_are(A, B, Q, R)
    np.testing.assert_allclose(P, P_sp, rtol=1e-10, atol=1e-12)
    # DARE (26) residual with the paper's sign convention, and a stable closed loop.
    M = R + B.T @ P @ B
    residual = A.T @ P @ A - P + Q - A.T @ P @ B @ np.linalg.solve(M, B.T @ P @ A)
    assert np.abs(residual).max() < 1e-9 * np.abs(P).max()
    np.testing.assert_allclose(K, -np.linalg.inv(M) @ B.T @ P @ A, rtol=1e-12)
    assert np.abs(np.linalg.eigvals(A + B @ K)).max() < 1.0


def test_solve_dare_batched_equals_single():
    rng = np.random.default_rng(0)
    A = rng.normal(size=(4, 2, 2)) * 0.7
    B = rng.normal(size=(4, 2, 1))
    K, P = solve_dare_batched(A, B, np.eye(2), 1.0)
    for i in range(4):
        K_i, P_i = solve_dare(A[i], B[i], np.eye(2), 1.0)
        np.testing.assert_array_equal(K[i], K_i)
        np.testing.assert_array_equal(P[i], P_i)


def test_riccati_recursion_converges_to_dare():
    A = np.array([[1.0, 0.1], [-0.2, 0.95]])
    B = np.array([[0.0], [0.1]])
    Q, R = np.eye(2), np.array([[0.5]])
    T = 2000
    K_seq = riccati_recursion(np.repeat(A[None], T, 0), np.repeat(B[None], T, 0), Q, R)
    K_dare, _ = solve_dare(A, B, Q, R)
    assert K_seq.shape == (T, 1, 2)
    np.testing.assert_array_equal(K_seq[0], np.zeros((1, 2)))  # P_0 = 0
    np.testing.assert_allclose(K_seq[-1], K_dare, rtol=1e-9)


def test_riccati_recursion_equals_hand_loop_of_eq27():
    rng = np.random.default_rng(7)
    T, n, m = 30, 3, 2
    A_seq = rng.normal(size=(T, n, n))
    B_seq = rng.normal(size=(T, n, m))
    Q = np.diag([1.0, 0.0, 2.0])
    R = np.diag([1.0, 0.5])
    P0 = np.diag([0.3, 0.1, 0.2])
    K_seq = riccati_recursion(A_seq, B_seq, Q, R, P0=P0)
    P = P0.copy()
    for k in range(T):
        A, B = A_seq[k], B_seq[k]
        Minv = np.linalg.inv(R + B.T @ P @ B)
        K_ref = -Minv @ B.T @ P @ A
        np.testing.assert_allclose(K_seq[k], K_ref, rtol=1e-10, atol=1e-12 * np.abs(K_ref).max())
        P = A.T @ P @ A + Q - A.T @ P @ B @ Minv @ B.T @ P @ A


def test_riccati_step_batched_equals_single_exactly():
    rng = np.random.default_rng(1)
    A = rng.normal(size=(5, 2, 2))
    B = rng.normal(size=(5, 2, 1))
    P = np.einsum("bij,bkj->bik", A, A)
    Q, R = np.eye(2), np.array([[1.0]])
    K, Pn = riccati_step(A, B, Q, R, P)
    for i in range(5):
        K_i, Pn_i = riccati_step(A[i : i + 1], B[i : i + 1], Q, R, P[i : i + 1])
        np.testing.assert_array_equal(K[i], K_i[0])
        np.testing.assert_array_equal(Pn[i], Pn_i[0])


@pytest.mark.parametrize(
    "args,match",
    [
        (
            (np.ones((2, 3)), np.ones((2, 1)), np.eye(2), 1.0),
            r"^solve_dare.A.shape=\(2, 3\) is invalid: allowed",
        ),
        ((np.eye(2), np.ones((3, 1)), np.eye(2), 1.0), r"^solve_dare.B.shape=\(3, 1\) is invalid"),
        ((np.eye(2), np.ones((2, 1)), np.eye(3), 1.0), r"^solve_dare.Q.shape=\(3, 3\) is invalid"),
        (
            (np.eye(2), np.ones((2, 1)), np.eye(2), -1.0),
            r"^solve_dare.R=\[\[-1.0\]\] is invalid: .* definite",
        ),
        (
            (np.eye(2), np.ones((2, 1)), -np.eye(2), 1.0),
            r"^solve_dare.Q=.* is invalid: .* semi-definite",
        ),
        ((2.0, 0.0, 1.0, 1.0), r"^solve_dare.A=\[\[2.0\]\] is invalid: .* stabilizing"),
        ((np.nan, 1.0, 1.0, 1.0), r"^solve_dare.A=\[\[nan\]\] is invalid: .* finite"),
    ],
)
def test_solve_dare_rejects_bad_input(args, match):
    with pytest.raises(ConfigError, match=match) as info:
        solve_dare(*args)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    "A_seq,B_seq,P0,match",
    [
        (
            np.ones((4, 2)),
            np.ones((4, 2, 1)),
            None,
            r"^riccati_recursion.A_seq.shape=\(4, 2\) is invalid",
        ),
        (
            np.ones((4, 2, 2)),
            np.ones((3, 2, 1)),
            None,
            r"^riccati_recursion.B_seq.shape=\(3, 2, 1\) is",
        ),
        (
            np.ones((4, 2, 2)),
            np.ones((4, 2, 1)),
            np.eye(3),
            r"^riccati_recursion.P0.shape=\(3, 3\) is",
        ),
    ],
)
def test_riccati_recursion_rejects_bad_shapes(A_seq, B_seq, P0, match):
    with pytest.raises(ConfigError, match=match):
        riccati_recursion(A_seq, B_seq, np.eye(2), 1.0, P0=P0)
