"""PRBFNN: the add rule (13)–(16) and the prune rule (75) on hand-made inputs, batching, learning.

Network on one joint with the box [0, 1]^4 (so Z = u) and 2 nodes per axis: the 16 lattice
centres are the corners of the unit cube, spacing and width 1.
"""

import itertools
from typing import Any

import numpy as np
import pytest
from test_rbfnn import BOUNDS, pendulum_errors

from admittance_bench.control.interfaces import InnerController
from admittance_bench.control.prbfnn import PrbfnnController
from admittance_bench.errors import ConfigError

CORNERS = np.array(list(itertools.product([0.0, 1.0], repeat=4)))
E_V = np.zeros((1, 1))


def unit_cube_net(**kwargs: Any) -> PrbfnnController:
    args: dict[str, Any] = dict(
        kp=[1.0], kv=[1.0], z_low=[0.0] * 4, z_high=[1.0] * 4, nodes_initial=16
    )
    args.update(kwargs)
    ctrl = PrbfnnController(**args)
    ctrl.reset(1, 0)
    return ctrl


def test_far_input_adds_exactly_one_node_at_eq_13():
    ctrl = unit_cube_net(gamma=0.5, add_threshold=0.5, prune_window_s=100.0)
    np.testing.assert_allclose(ctrl.centres[0, :16], CORNERS)
    u = np.array([[2.0, 0.9, 0.1, 0.8]])  # nearest centre (1, 1, 0, 1), 1.03 away
    ctrl.network_step(u, np.ones((1, 1)), 0.01)
    assert ctrl.node_count().tolist() == [17] and ctrl.nodes_added.tolist() == [1]
    new = np.flatnonzero(ctrl.active[0])[-1]
    nearest = np.array([1.0, 1.0, 0.0, 1.0])
    np.testing.assert_allclose(ctrl.centres[0, new], nearest + 0.5 * (u[0] - nearest), rtol=1e-15)
    assert ctrl.widths[0, new] == 1.0
    assert np.all(ctrl.weights[0, new] == 0.0)
    assert np.all(ctrl.weights[0, :16] != 0.0)  # the old nodes did learn from e_v = 1


def test_centre_is_mean_of_the_m_closest_eq_14():
    ctrl = unit_cube_net(gamma=0.25, add_threshold=0.5, n_closest=2, prune_window_s=100.0)
    u = np.array([[2.0, 0.9, 0.2, 0.7]])  # closest (1,1,0,1) then (1,1,0,0)
    ctrl.network_step(u, E_V, 0.01)
    delta = np.array([1.0, 1.0, 0.0, 0.5])
    new = np.flatnonzero(ctrl.active[0])[-1]
    np.testing.assert_allclose(ctrl.centres[0, new], delta + 0.25 * (u[0] - delta), rtol=1e-15)


def test_input_near_a_centre_adds_nothing():
    ctrl = unit_cube_net(add_threshold=0.5, prune_window_s=100.0)
    ctrl.network_step(np.array([[0.1, 0.0, 0.3, 0.0]]), E_V, 0.01)  # 0.32 from the origin
    ctrl.network_step(np.array([[0.6, 0.0, 0.0, 0.0]]), E_V, 0.01)  # 0.4 from (1, 0, 0, 0)
    assert ctrl.node_count().tolist() == [16] and ctrl.nodes_added.tolist() == [0]


def test_add_is_refused_when_capacity_is_full():
    ctrl = unit_cube_net(add_threshold=0.5, max_nodes=17, prune_window_s=100.0)
    for x in (3.0, 6.0, 9.0):
        ctrl.network_step(np.array([[x, 0.0, 0.0, 0.0]]), E_V, 0.01)
    assert ctrl.node_count().tolist() == [17]
    assert ctrl.diagnostics()["adds_refused"].tolist() == [2]


def _run(ctrl: PrbfnnController, inputs: list[tuple[float, ...]], dt: float = 0.1) -> list[int]:
    """Steps the network through ``inputs``; the active node count of run 0 after each step."""
    counts = []
    for z in inputs:
        ctrl.network_step(np.array([z]), E_V, dt)
        counts.append(int(ctrl.node_count()[0]))
    return counts


def test_node_never_above_pi_over_the_window_is_pruned():
    ctrl = unit_cube_net(prune_threshold=0.1, prune_window_s=1.0, add_threshold=10.0)
    _run(ctrl, [(0.0,) * 4] * 9)  # S_i = exp(-k) for a corner with k ones: below 0.1 for k >= 3
    assert ctrl.node_count().tolist() == [16]  # the window (1 s) has not ended yet
    _run(ctrl, [(0.0,) * 4])
    far = CORNERS.sum(axis=1) >= 3
    np.testing.assert_array_equal(ctrl.active[0, :16], ~far)
    assert ctrl.nodes_pruned.tolist() == [int(far.sum())] == [5]
    assert np.all(ctrl.weights[0, :16][far] == 0.0)


def test_node_activated_once_above_pi_is_kept():
    ctrl = unit_cube_net(prune_threshold=0.1, prune_window_s=1.0, add_threshold=10.0)
    _run(ctrl, [(0.0,) * 4] * 5 + [(1.0,) * 4] + [(0.0,) * 4] * 4)
    assert ctrl.node_count().tolist() == [16] and ctrl.nodes_pruned.tolist() == [0]


@pytest.mark.parametrize(("repeat", "pruned_second_window"), [(True, 5), (False, 0)])
def test_windows_repeat_or_not(repeat, pruned_second_window):
    ctrl = unit_cube_net(prune_window_s=1.0, add_threshold=10.0, prune_repeat=repeat)
    _run(ctrl, [(0.0,) * 4] * 5 + [(1.0,) * 4] + [(0.0,) * 4] * 4)  # window 1: all kept
    _run(ctrl, [(1.0,) * 4] * 10)  # window 2: corners with <= 1 ones stay below 0.1
    assert ctrl.nodes_pruned.tolist() == [pruned_second_window]
    if repeat:
        np.testing.assert_array_equal(ctrl.active[0, :16], CORNERS.sum(axis=1) >= 2)


def test_added_node_has_its_own_window():
    ctrl = unit_cube_net(prune_window_s=1.0, add_threshold=0.5)
    hist = _run(ctrl, [(0.0,) * 4] * 4 + [(3.0, 0.0, 0.0, 0.0)] + [(0.0,) * 4] * 5)  # add at 0.5 s
    assert ctrl.nodes_added.tolist() == [1]
    new = np.flatnonzero(ctrl.active[0, 16:]) + 16
    assert new.size == 1  # the lattice window ended at t = 1.0; the new node was not due
    hist += _run(ctrl, [(0.0,) * 4] * 4)
    assert ctrl.active[0, new[0]]  # age 0.9 s
    hist += _run(ctrl, [(0.0,) * 4])
    assert not ctrl.active[0, new[0]]  # its own window ended, never above 0.1 (centre at x=2)
    d = ctrl.diagnostics()
    assert d["nodes_final"] == d["nodes_initial"] - d["nodes_pruned"] + d["nodes_added"]
    assert len(hist) == 15 and hist[4] == 17 and hist[-1] == d["nodes_final"][0]


def test_batched_equals_single_runs():
    rng = np.random.default_rng(0)
    # each run dwells near its own corner (prunes at t = 1 s), then wanders outside the box (adds)
    z = CORNERS[[1, 6, 15]] + 0.1 * rng.normal(size=(60, 3, 4))
    z[30:] += rng.uniform(0.5, 1.5, size=(30, 3, 4)).cumsum(axis=0) * 0.1
    e_v = rng.normal(size=(60, 3, 1))
    make = lambda: unit_cube_net(prune_window_s=1.0, add_threshold=0.6, max_nodes=40)  # noqa: E731
    batched = make()
    batched.reset(3, 0)
    f_b = np.array([batched.network_step(z[k], e_v[k], 0.1) for k in range(60)])
    assert batched.nodes_added.min() > 0 and batched.nodes_pruned.min() > 0
    for b in range(3):
        single = make()
        f_s = np.array(
            [single.network_step(z[k, b : b + 1], e_v[k, b : b + 1], 0.1) for k in range(60)]
        )
        np.testing.assert_allclose(f_b[:, b], f_s[:, 0], rtol=1e-12, atol=1e-15)
        np.testing.assert_array_equal(batched.active[b], single.active[0])
        np.testing.assert_allclose(batched.centres[b], single.centres[0], rtol=1e-15)
        np.testing.assert_allclose(batched.weights[b], single.weights[0], rtol=1e-12, atol=1e-15)


def test_learns_on_the_pendulum():
    ctrl = PrbfnnController([5.0], [5.0], *BOUNDS, learning_rate=50.0, prune_window_s=10.0)
    assert isinstance(ctrl, InnerController)
    err = pendulum_errors(ctrl)[:, 0]
    n = err.size
    assert err[-n // 6 :].max() < 0.5 * err[: n // 6].max()
    d = ctrl.diagnostics()
    assert d["nodes_pruned"][0] > 0  # q_d = sin t never visits most of the 4-D lattice


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"gamma": 1.0}, "^inner.gamma=1.0 is invalid: allowed is 0 < gamma < 1$"),
        ({"prune_threshold": 0.0}, "inner.prune_threshold=0.0"),
        ({"max_nodes": 10}, "^inner.max_nodes=10 is invalid: allowed is an integer >= nodes_init"),
        ({"n_closest": 0}, "inner.n_closest=0"),
    ],
)
def test_bad_configuration_raises(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        unit_cube_net(**kwargs)
