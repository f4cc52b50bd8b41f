"""Masked learning: ``update(chi, f, chi_next, k, learn)`` learns only in the rows of ``learn``.

A row outside the mask keeps its learning state bit for bit, and B masked rows equal B single runs
fed only their own transitions (gains, forces, diagnostics and every state array, bit for bit).
"""

import json

import numpy as np
import pytest
from outer_loop_sim import augmented, eq76

from admittance_bench.control.outer import (
    CriticBankController,
    CriticController,
    FixedController,
    IdentifiedController,
    LQRController,
)
from admittance_bench.control.outer.seeding import run_seeds

LEARNERS = [
    (CriticController, {"warmup": 4}),
    # covariance resets (41) in some rows
    (CriticController, {"warmup": 4, "max_covariance": 200.0, "forgetting": 0.7}),
    (CriticController, {"warmup": 4, "target_window": 3, "backups": 2}),
    (CriticController, {"retarget": False, "target_window": 5, "forgetting": 0.9}),
    (CriticController, {"time_order": 1, "forgetting": 0.9, "warmup": 8}),
    (CriticController, {}),  # default warm-up: improvements start at different samples per row
    (IdentifiedController, {}),
    (CriticBankController, {"cycle": 40.0, "experts": 8, "warmup": 4}),
    (CriticBankController, {"cycle": 30.0, "experts": 3, "kernel": "bin", "forgetting": 0.9}),
    (IdentifiedController, {"regressors": "full", "time_order": 0, "forgetting": 0.75}),
]


def state_arrays(ctrl, n):
    """{name: copy} of every (n, ...) array of ctrl and of its attribute objects."""
    out = {}
    for name, value in vars(ctrl).items():
        if isinstance(value, np.ndarray) and value.ndim >= 1 and value.shape[0] == n:
            out[name] = value.copy()
        elif hasattr(value, "__dict__") and type(value).__module__.startswith("admittance_bench"):
            out |= {f"{name}.{k}": v for k, v in state_arrays(value, n).items()}
    return out


def plant(chi, f):
    A, B = augmented(*eq76(np.array([0.0, 30.0, 60.0, 94.0])[: chi.shape[0]]))
    return np.einsum("bij,bj->bi", A, chi) + np.einsum("bij,bj->bi", B, f)


def transitions(n, steps, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        yield rng.standard_normal((n, 2)), rng.random(n) < 0.6


@pytest.mark.parametrize(("cls", "params"), LEARNERS)
def test_a_masked_row_keeps_its_state_as_if_the_call_had_not_been_made(cls, params):
    n = 3
    ctrl = cls(**params)
    ctrl.reset(n, 5)
    learned_in = np.zeros(n, dtype=int)
    for k, (chi, mask) in enumerate(transitions(n, 80)):
        f = ctrl.act(chi, k)
        before = state_arrays(ctrl, n)
        ctrl.update(chi, f, plant(chi, f), k, mask)
        after = state_arrays(ctrl, n)
        assert before.keys() == after.keys()
        for name, old in before.items():
            assert np.array_equal(after[name][~mask], old[~mask], equal_nan=True), name
        learned_in += mask
    assert learned_in.min() > 0
    ctrl.update(chi, f, plant(chi, f), 80, np.zeros(n, dtype=bool))  # nobody learns
    for name, old in after.items():
        assert np.array_equal(state_arrays(ctrl, n)[name], old, equal_nan=True), name


@pytest.mark.parametrize(("cls", "params"), LEARNERS)
def test_masked_rows_equal_single_runs_fed_only_their_own_transitions(cls, params):
    n, seeds = 4, [7, 8, 9, 10]
    batch = cls(**params)
    batch.reset(n, [run_seeds(s, 1)[0] for s in seeds])
    singles = [cls(**params) for _ in seeds]
    for ctrl, seed in zip(singles, seeds, strict=True):
        ctrl.reset(1, seed)
    for k, (chi, mask) in enumerate(transitions(n, 120, seed=1)):
        f = batch.act(chi, k)
        chi_next = plant(chi, f)
        batch.update(chi, f, chi_next, k, mask)
        for i, ctrl in enumerate(singles):
            assert np.array_equal(ctrl.act(chi[i : i + 1], k), f[i : i + 1])
            if mask[i]:
                ctrl.update(chi[i : i + 1], f[i : i + 1], chi_next[i : i + 1], k)
            gain = batch.admittance_gain(k + 1)[i : i + 1]
            assert np.array_equal(ctrl.admittance_gain(k + 1), gain)
    rows = state_arrays(batch, n)
    for i, ctrl in enumerate(singles):
        single = state_arrays(ctrl, 1)
        for name, value in rows.items():
            assert np.array_equal(single[name], value[i : i + 1], equal_nan=True), name
        one = {k: [v[i]] if isinstance(v, list) else v for k, v in batch.diagnostics().items()}
        assert json.dumps(ctrl.diagnostics()) == json.dumps(one)
    gains = {json.dumps(batch.diagnostics()["gain_final"][i]) for i in range(n)}
    assert len(gains) == n  # the rows learned different things


def test_an_all_true_mask_and_none_give_the_same_numbers():
    runs = []
    for learn in (None, np.ones(3, dtype=bool)):
        ctrl = CriticController()
        ctrl.reset(3, 2)
        for k, (chi, _) in enumerate(transitions(3, 60)):
            f = ctrl.act(chi, k)
            ctrl.update(chi, f, plant(chi, f), k, learn)
        runs.append(state_arrays(ctrl, 3))
    for name, value in runs[0].items():
        assert np.array_equal(value, runs[1][name]), name


@pytest.mark.parametrize("ctrl", [CriticController(), IdentifiedController()])
@pytest.mark.parametrize(
    "learn", [np.ones(2, dtype=bool), np.array([1, 0, 1]), np.ones((3, 1), dtype=bool)]
)
def test_a_bad_mask_is_rejected_with_its_shape(ctrl, learn):
    ctrl.reset(3, 0)
    chi = np.zeros((3, 2))
    with pytest.raises(ValueError, match=r"learn = .* is invalid: allowed is a bool array"):
        ctrl.update(chi, np.zeros((3, 1)), chi, 0, learn)


def test_model_based_controllers_accept_a_mask_and_ignore_the_transition():
    A, B = augmented(*eq76(0.0))
    for ctrl in (FixedController([[-0.5, 0.5]]), LQRController(system_model=lambda k: (A, B))):
        ctrl.reset(2, 0)
        g = ctrl.admittance_gain(0)
        chi = np.ones((2, 2))
        ctrl.update(chi, ctrl.act(chi, 0), chi, 0, np.array([True, False]))
        assert np.array_equal(ctrl.admittance_gain(0), g)
