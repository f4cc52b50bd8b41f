"""FixedController: a constant admittance f = iota chi (58)."""

import numpy as np
import pytest

from admittance_bench.control.interfaces import OuterController
from admittance_bench.control.outer import FixedController
from admittance_bench.errors import ConfigError


def test_fixed_controller_is_a_constant_admittance():
    ctrl = FixedController([[0.3, -0.5]])
    assert isinstance(ctrl, OuterController)
    ctrl.reset(2, 0)
    chi = np.array([[1.0, 2.0], [-1.0, 0.5]])
    np.testing.assert_array_equal(ctrl.act(chi, 0), [[0.3 - 1.0], [-0.3 - 0.25]])
    ctrl.update(chi, ctrl.act(chi, 0), chi, 0)
    np.testing.assert_array_equal(ctrl.admittance_gain(99), [[[0.3, -0.5]]] * 2)
    assert ctrl.diagnostics()["gain_final"] == [[0.3, -0.5], [0.3, -0.5]]


def test_fixed_controller_per_run_gains():
    gains = np.array([[[1.0, 0.0]], [[0.0, 2.0]]])
    ctrl = FixedController(gains)
    ctrl.reset(2, 0)
    np.testing.assert_array_equal(ctrl.act(np.ones((2, 2)), 0), [[1.0], [2.0]])


def test_fixed_controller_rejects_non_finite_gain():
    with pytest.raises(ConfigError, match="outer.gain"):
        FixedController([[np.nan, 0.0]])
