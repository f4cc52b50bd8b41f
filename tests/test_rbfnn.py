"""Adaptive RBFNN law (61)–(63) on a known plant (a pendulum in numpy) and on hand-made inputs."""

import numpy as np
import pytest

from admittance_bench.control.interfaces import InnerController
from admittance_bench.control.rbfnn import RbfnnController, paper_gains, tracking_errors
from admittance_bench.errors import ConfigError

M, L, B_FRICTION, G = 1.0, 1.0, 0.1, 9.81  # pendulum: τ = m l² q̈ + b q̇ + m g l sin q
BOUNDS = ([-1.5, -1.5, -3.0, -3.0], [1.5, 1.5, 3.0, 3.0])


def pendulum_errors(ctrl, t_end=30.0, dt=1e-3, n_runs=1, phase=None):
    """|q_d − q| (T, B) for q_d = sin(t + phase) under the controller, semi-implicit Euler."""
    phase = np.zeros(n_runs) if phase is None else phase
    q, dq = np.zeros((n_runs, 1)), np.zeros((n_runs, 1))
    ctrl.reset(n_runs, 0)
    errs = []
    for k in range(int(round(t_end / dt))):
        t = k * dt + phase[:, None]
        q_r, dq_r, ddq_r = np.sin(t), np.cos(t), -np.sin(t)
        tau = ctrl.torque(q, dq, q_r, dq_r, ddq_r, np.zeros((n_runs, 1)), dt)
        ddq = (tau - B_FRICTION * dq - M * G * L * np.sin(q)) / (M * L * L)
        dq = dq + dt * ddq
        q = q + dt * dq
        errs.append(np.abs(q_r - q)[:, 0])
    return np.array(errs)


def test_tracking_error_shrinks_as_weights_learn():
    ctrl = RbfnnController([5.0], [5.0], *BOUNDS, learning_rate=50.0)
    err = pendulum_errors(ctrl)[:, 0]
    pd_only = RbfnnController([5.0], [5.0], *BOUNDS, learning_rate=1e-12)  # same law, no learning
    err_pd = pendulum_errors(pd_only)[:, 0]
    n = err.size
    early, late = err[: n // 6].max(), err[-n // 6 :].max()
    assert late < 0.5 * early
    assert late < 0.2 * err_pd[-n // 6 :].max()
    assert np.linalg.norm(ctrl.weights) > 0


def test_law_61_63_on_hand_made_input():
    ctrl = RbfnnController(
        [2.0, 3.0],
        [0.5, 0.7],
        [-1] * 4,
        [1] * 4,
        nodes_initial=16,
        nn_joints=[1],
        learning_rate=4.0,
        sigma_modification=0.1,
        initial_weight=0.2,
    )
    ctrl.reset(1, 0)
    q, dq = np.array([[0.1, -0.2]]), np.array([[0.3, 0.05]])
    q_r, dq_r, ddq_r = np.array([[0.0, 0.1]]), np.array([[0.2, -0.1]]), np.array([[1.0, 0.4]])
    tau_e = np.array([[0.3, -0.6]])
    e_p, de_p, alpha, dalpha, e_v = tracking_errors(q, dq, q_r, dq_r, ddq_r, ctrl.kp)
    np.testing.assert_allclose(alpha, dq_r + ctrl.kp * (q_r - q))
    np.testing.assert_allclose(e_v, alpha - dq)
    np.testing.assert_allclose(dalpha, ddq_r + ctrl.kp * (dq_r - dq))
    z = np.array([q[0, 1], dq[0, 1], alpha[0, 1], dalpha[0, 1]])
    u = (z + 1) / 2
    corners = np.array(np.meshgrid(*[[0.0, 1.0]] * 4, indexing="ij")).reshape(4, -1).T
    s = np.exp(-np.sum((u - corners) ** 2, axis=1) / 1.0**2)  # width = spacing = 1
    w0 = np.full((16, 2), 0.2)
    f_hat = s @ w0
    tau = ctrl.torque(q, dq, q_r, dq_r, ddq_r, tau_e, 0.01)
    np.testing.assert_allclose(tau[0], f_hat + ctrl.kv * e_v[0] - tau_e[0], rtol=1e-13)
    w1 = w0 + 0.01 * 4.0 * (np.outer(s, e_v[0]) - 0.1 * w0)
    np.testing.assert_allclose(ctrl.weights[0], w1, rtol=1e-13)


def test_gain_inverse_uses_one_over_gamma():
    a = RbfnnController([1.0], [1.0], *BOUNDS, learning_rate=0.01, gain_inverse=True)
    b = RbfnnController([1.0], [1.0], *BOUNDS, learning_rate=100.0)
    for c in (a, b):
        c.torque(*(np.full((1, 1), v) for v in (0.1, 0.0, 0.3, 0.2, 0.0, 0.0)), 0.01)
    np.testing.assert_allclose(a.weights, b.weights, rtol=1e-14)


def test_batched_equals_single_runs():
    phase = np.array([0.0, 0.7, 2.1])
    batched = pendulum_errors(
        RbfnnController([5.0], [5.0], *BOUNDS, learning_rate=50.0), t_end=2.0, n_runs=3, phase=phase
    )
    for b in range(3):
        single = pendulum_errors(
            RbfnnController([5.0], [5.0], *BOUNDS, learning_rate=50.0),
            t_end=2.0,
            n_runs=1,
            phase=phase[b : b + 1],
        )
        np.testing.assert_allclose(batched[:, b], single[:, 0], rtol=1e-12, atol=1e-15)


def test_paper_defaults_and_protocol():
    g = paper_gains()
    np.testing.assert_array_equal(g.kp, [40, 30, 25, 30, 20, 6, 7])
    np.testing.assert_array_equal(g.kv, [2, 3, 2, 2, 1.8, 1.5, 0.8])
    assert (g.learning_rate, g.sigma_modification, g.nodes_initial, g.prune_threshold) == (
        0.01,
        0.015,
        256,
        0.1,
    )
    ctrl = RbfnnController(g.kp, g.kv, *BOUNDS, nn_joints=[1])
    assert isinstance(ctrl, InnerController)
    assert ctrl.nodes_initial == 256 and ctrl.weights.shape == (1, 256, 7)
    assert np.all(ctrl.weights == 0)
    assert ctrl.diagnostics()["nodes_final"].tolist() == [256]
    names = ("right_s0", "right_s1", "right_e0", "right_e1", "right_w0", "right_w1", "right_w2")
    by_name = RbfnnController(joints=names, nn_joints=["right_s1"], nodes_initial=16)
    assert by_name.nn_joints.tolist() == [1] and by_name.nodes_initial == 16
    np.testing.assert_array_equal(by_name.kp, g.kp)
    two = RbfnnController(nn_joints=[1, 3])  # (4,) box per quantity, broadcast to both joints
    assert two.input_dim == 8 and two.nodes_initial == 256  # 2^8
    np.testing.assert_array_equal(two.z_low[:2], [-1.2, -1.2])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"kv": [1.0, 1.0]}, r"inner.kv=\[1.0, 1.0\]"),
        ({"kp": [-1.0]}, r"inner.kp=\[-1.0\]"),
        ({"learning_rate": 0.0}, "inner.learning_rate=0.0"),
        ({"nn_joints": [3]}, r"inner.nn_joints=\[3\]"),
        ({"z_low": [0, 0, 0]}, r"^z_low.shape=\(\(3,\), \(4,\)\) is invalid"),
        ({"nodes_initial": 100}, r"^inner.nodes_initial=100 is invalid: allowed is p\^4 nodes"),
        (
            {"nn_joints": ["right_s1"]},
            r"^inner.nn_joints=\['right_s1'\] is invalid: allowed is names among",
        ),
    ],
)
def test_bad_configuration_raises(kwargs, match):
    args = {"kp": [1.0], "kv": [1.0], "z_low": BOUNDS[0], "z_high": BOUNDS[1], **kwargs}
    with pytest.raises(ConfigError, match=match):
        RbfnnController(**args)


def test_inputs_of_another_shape_are_refused_not_read_past() -> None:
    ctrl = RbfnnController(nn_joints=[1])
    ctrl.reset(3)
    full, short = np.zeros((3, 7)), np.zeros((1, 7))
    args = {"q": full, "dq": full, "q_r": full, "dq_r": full, "ddq_r": full, "tau_e": full}
    for name in args:
        bad = dict(args, **{name: short})
        with pytest.raises(
            ConfigError, match=rf"^{name}.shape=\(1, 7\) is invalid: allowed is \(3, 7\)$"
        ):
            ctrl.torque(**bad, dt=1e-3)
    with pytest.raises(ConfigError, match=r"^z.shape=\(3, 3\) is invalid"):
        ctrl.network_step(np.zeros((3, 3)), full, 1e-3)
