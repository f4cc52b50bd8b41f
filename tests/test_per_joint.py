"""One network per joint (``networks="per_joint"``) against the shared network and against
separate one-joint networks: the same bits where the design promises them.

The inputs are random arm states around a moving reference, so that PRBFNN both adds nodes (the
input leaves the lattice) and prunes them (short windows).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from admittance_bench.config.build import instantiate
from admittance_bench.control.prbfnn import PrbfnnController
from admittance_bench.control.rbfnn import RbfnnController, tracking_errors
from admittance_bench.errors import ConfigError
from admittance_bench.robot import RIGHT_ARM
from admittance_bench.run.compose import compose_config

DT = 0.01
# short pruning windows and a small lattice: both structure rules act within a few steps
PRBFNN_FAST = {"nodes_initial": 81, "prune_window_s": 0.2, "max_nodes": 120}
# 7 rows of [q, dq, alpha, dalpha] boxes, different per joint
ROWS_LOW = -np.outer(1.0 + 0.1 * np.arange(7), [1.2, 2.0, 25.0, 60.0])
ROWS_HIGH = np.outer(1.0 + 0.05 * np.arange(7), [1.2, 2.0, 25.0, 60.0])


def arm_inputs(steps: int, n_runs: int, seed: int) -> list[tuple[np.ndarray, ...]]:
    """(q, q̇, q_r, q̇_r, q̈_r, τ_e), each (B, 7), per step: states in one corner of the default
    box, sometimes beyond it (the far lattice nodes stay below π, inputs between nodes add)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(steps):
        q = rng.uniform(0.4, 1.6, (n_runs, 7))
        dq = rng.uniform(0.8, 2.6, (n_runs, 7))
        q_r = q + rng.uniform(0.0, 0.3, (n_runs, 7))
        dq_r = dq + rng.uniform(0.0, 0.5, (n_runs, 7))
        ddq_r = rng.uniform(10.0, 70.0, (n_runs, 7))
        tau_e = rng.normal(size=(n_runs, 7))
        out.append((q, dq, q_r, dq_r, ddq_r, tau_e))
    return out


def drive(ctrl: Any, inputs: list[tuple[np.ndarray, ...]], rows: slice | None = None) -> dict:
    """Steps ``ctrl`` (reset to the rows of ``rows``) through ``inputs``; what it gave."""
    rows = slice(None) if rows is None else rows
    first = inputs[0][0][rows]
    ctrl.reset(first.shape[0], 0)
    taus, estimates, nodes = [], [], []
    for arrays in inputs:
        taus.append(ctrl.torque(*(a[rows] for a in arrays), DT))
        tel = ctrl.telemetry()
        estimates.append(tel.estimate.copy())
        nodes.append(tel.nodes.copy())
    tel = ctrl.telemetry()
    return {
        "tau": np.array(taus),  # (T, B, 7)
        "estimate": np.array(estimates),  # (T, B, 7)
        "nodes": np.array(nodes),  # (T, B)
        "weights": tel.weights,  # (B, N, 7)
        "diag": ctrl.diagnostics(),
    }


def per_joint(cls: type, **kwargs: Any) -> Any:
    return cls(networks="per_joint", learning_rate=1.0, **kwargs)


def _extra(cls: type) -> dict[str, Any]:
    return dict(PRBFNN_FAST) if cls is PrbfnnController else {}


@pytest.mark.parametrize("cls", [RbfnnController, PrbfnnController])
@pytest.mark.parametrize("joint", [1, 4])
def test_one_joint_gives_the_shared_networks_estimate_to_the_bit(cls: type, joint: int) -> None:
    inputs = arm_inputs(150, 3, seed=joint)
    extra = _extra(cls)
    shared = drive(cls(nn_joints=[joint], learning_rate=1.0, **extra), inputs)
    own = drive(per_joint(cls, nn_joints=[joint], **extra), inputs)
    j = joint
    np.testing.assert_array_equal(own["estimate"][..., j], shared["estimate"][..., j])
    np.testing.assert_array_equal(own["tau"][..., j], shared["tau"][..., j])
    np.testing.assert_array_equal(own["weights"][..., j], shared["weights"][..., j])
    np.testing.assert_array_equal(own["nodes"], shared["nodes"])
    for key in ("nodes_initial", "nodes_final", "nodes_added", "nodes_pruned"):
        np.testing.assert_array_equal(own["diag"][key], shared["diag"][key])
    if cls is PrbfnnController:  # both rules acted
        assert shared["diag"]["nodes_added"].min() > 0 and shared["diag"]["nodes_pruned"].min() > 0
    # the other joints have no network: F̂ = 0 and τ = K_v e_v − τ_e of (61)-(62)
    others = [i for i in range(7) if i != j]
    ctrl = per_joint(cls, nn_joints=[joint], **extra)
    assert np.all(own["estimate"][..., others] == 0.0) and np.all(own["weights"][..., others] == 0)
    for k, (q, dq, q_r, dq_r, ddq_r, tau_e) in enumerate(inputs[:5]):
        e_v = tracking_errors(q, dq, q_r, dq_r, ddq_r, ctrl.kp)[4]
        np.testing.assert_array_equal(own["tau"][k][:, others], (ctrl.kv * e_v - tau_e)[:, others])


@pytest.mark.parametrize("cls", [RbfnnController, PrbfnnController])
def test_k_networks_equal_k_separate_one_joint_networks(cls: type) -> None:
    joints = [0, 2, 3, 6]
    inputs = arm_inputs(120, 2, seed=7)
    extra = _extra(cls)
    together = drive(
        per_joint(cls, nn_joints=joints, z_low=ROWS_LOW, z_high=ROWS_HIGH, **extra), inputs
    )
    nodes = np.zeros_like(together["nodes"])
    for key in ("nodes_final", "nodes_added", "nodes_pruned"):
        assert together["diag"][key].shape == (2,)
    sums = {key: 0 for key in ("nodes_initial", "nodes_final", "nodes_added", "nodes_pruned")}
    for i in joints:  # one network alone, given joint i's row of the boxes as a (4,) box
        alone = drive(
            per_joint(cls, nn_joints=[i], z_low=ROWS_LOW[i], z_high=ROWS_HIGH[i], **extra), inputs
        )
        np.testing.assert_array_equal(together["estimate"][..., i], alone["estimate"][..., i])
        np.testing.assert_array_equal(together["tau"][..., i], alone["tau"][..., i])
        np.testing.assert_array_equal(together["weights"][..., i], alone["weights"][..., i])
        nodes += alone["nodes"]
        for key in sums:
            sums[key] = sums[key] + alone["diag"][key]
    np.testing.assert_array_equal(together["nodes"], nodes)  # telemetry: the total
    for key, total in sums.items():
        np.testing.assert_array_equal(together["diag"][key], total)
    assert together["diag"]["nodes_initial"] == len(joints) * (81 if extra else 256)


@pytest.mark.parametrize("cls", [RbfnnController, PrbfnnController])
def test_batch_rows_equal_single_runs(cls: type) -> None:
    inputs = arm_inputs(100, 4, seed=11)
    extra = _extra(cls)
    batch = drive(per_joint(cls, z_low=ROWS_LOW, z_high=ROWS_HIGH, **extra), inputs)
    assert batch["estimate"].shape == (100, 4, 7) and batch["nodes"].shape == (100, 4)
    assert batch["weights"].shape[0] == 4 and batch["weights"].shape[2] == 7
    for b in range(4):
        single = drive(
            per_joint(cls, z_low=ROWS_LOW, z_high=ROWS_HIGH, **extra), inputs, slice(b, b + 1)
        )
        for key in ("tau", "estimate", "nodes"):
            np.testing.assert_array_equal(batch[key][:, b], single[key][:, 0])
        np.testing.assert_array_equal(batch["weights"][b], single["weights"][0])
        for key, value in batch["diag"].items():
            alone = single["diag"][key]
            if isinstance(value, np.ndarray):
                np.testing.assert_array_equal(value[b], alone[0])
            else:
                assert value == alone


def test_network_step_per_joint_reads_each_joints_own_z() -> None:
    """The public step on (B, k, 4) inputs: network c on row c of z, with joint c's e_v."""
    ctrl = per_joint(RbfnnController, nn_joints=[1, 5], nodes_initial=16)
    ctrl.reset(2)
    rng = np.random.default_rng(3)
    z, e_v = rng.uniform(-1, 1, (2, 2, 4)), rng.normal(size=(2, 7))
    for _ in range(3):
        f_hat = ctrl.network_step(z, e_v, DT)
    alone = per_joint(RbfnnController, nn_joints=[5], nodes_initial=16)
    alone.reset(2)
    for _ in range(3):
        f_alone = alone.network_step(z[:, 1:], e_v, DT)
    np.testing.assert_array_equal(f_hat[:, 5], f_alone[:, 5])
    assert np.all(f_hat[:, [0, 2, 3, 4, 6]] == 0.0) and np.all(f_hat[:, 1] != 0.0)


def test_seven_rows_of_boxes_pick_the_network_joints_rows_in_both_modes() -> None:
    for mode in ("shared", "per_joint"):
        ctrl = RbfnnController(nn_joints=[2], z_low=ROWS_LOW, z_high=ROWS_HIGH, networks=mode)
        np.testing.assert_array_equal(ctrl.z_low.reshape(-1), ROWS_LOW[2])
        np.testing.assert_array_equal(ctrl.z_high.reshape(-1), ROWS_HIGH[2])
    two = RbfnnController(nn_joints=[2, 5], z_low=ROWS_LOW, z_high=ROWS_HIGH)  # shared, 8 inputs
    np.testing.assert_array_equal(two.z_low, ROWS_LOW[[2, 5]].T.ravel())


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"networks": "both"},
         r"^inner.networks='both' is invalid: allowed is shared or per_joint$"),
        ({"networks": "per_joint", "z_low": [0.0] * 8, "z_high": [1.0] * 8},
         r"^z_low.shape=\(\(8,\), \(8,\)\) is invalid: allowed is \(4,\) or \(7, 4\) for each$"),
        ({"networks": "per_joint", "z_low": [[0.0] * 4] * 7,
          "z_high": [[1.0] * 4] * 6 + [[0.0] * 4]},
         r"^z_low=.* is invalid: allowed is finite z_low < z_high"),
        ({"networks": "per_joint", "z_low": "abc"}, r"^inner.z_low=\('abc', .* is invalid"),
        ({"networks": "per_joint", "nodes_initial": 300}, r"^inner.nodes_initial=300 is invalid"),
    ],
)  # fmt: skip
def test_bad_per_joint_configuration_names_the_key(kwargs: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        RbfnnController(**kwargs)


@pytest.mark.parametrize("option", ["rbfnn", "prbfnn"])
def test_the_config_key_selects_the_mode(option: str) -> None:
    cfg = compose_config([f"inner={option}", "inner.networks=per_joint"])
    ctrl = instantiate(cfg.inner, "inner", nn_joints=list(range(7)), joints=list(RIGHT_ARM))
    assert ctrl.per_joint and ctrl.n_networks == 7 and ctrl.input_dim == 4
    ctrl.reset(2)
    assert ctrl.telemetry().nodes.tolist() == [7 * 256] * 2
    assert compose_config([f"inner={option}"]).inner.networks == "shared"
