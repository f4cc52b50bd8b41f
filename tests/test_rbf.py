"""Gaussian nodes, eq. (8): closed form, lattice layout, masks, input validation."""

import itertools

import numpy as np
import pytest

from admittance_bench.control import rbf
from admittance_bench.errors import ConfigError


def test_lattice_is_the_full_grid_on_the_unit_box():
    centres = rbf.lattice(4, 4)
    assert centres.shape == (256, 4)
    expected = np.array(list(itertools.product([0, 1 / 3, 2 / 3, 1], repeat=4)))
    np.testing.assert_allclose(centres, expected, atol=1e-15)
    assert rbf.lattice_spacing(4, 4) == pytest.approx(1 / 3)
    np.testing.assert_array_equal(rbf.lattice([1, 3], 2), [[0.5, 0], [0.5, 0.5], [0.5, 1]])


def test_activation_equals_closed_form():
    rng = np.random.default_rng(0)
    u = rng.normal(size=(3, 4))
    centres = rng.normal(size=(3, 5, 4))
    widths = rng.uniform(0.2, 2.0, size=(3, 5))
    s = rbf.activations(u, centres, widths)
    for b, i in itertools.product(range(3), range(5)):
        d2 = sum((u[b, k] - centres[b, i, k]) ** 2 for k in range(4))
        assert s[b, i] == pytest.approx(np.exp(-d2 / widths[b, i] ** 2), rel=1e-13)
    assert rbf.activations(centres[:, 2, :], centres, widths)[:, 2] == pytest.approx(1.0)


def test_shared_centres_broadcast_and_mask_zeroes_inactive_slots():
    rng = np.random.default_rng(1)
    u = rng.normal(size=(2, 3))
    centres = rng.normal(size=(6, 3))
    active = np.array([[True] * 6, [True, False] * 3])
    s = rbf.activations(u, centres, 0.7, active)
    s_full = rbf.activations(u, np.broadcast_to(centres, (2, 6, 3)), 0.7)
    np.testing.assert_allclose(s[0], s_full[0], rtol=1e-15)
    np.testing.assert_array_equal(s[1, 1::2], 0.0)
    np.testing.assert_allclose(s[1, ::2], s_full[1, ::2], rtol=1e-15)


def test_normalize_maps_the_box_to_unit_cube():
    low, high = np.array([-1.0, 0.0]), np.array([1.0, 4.0])
    np.testing.assert_allclose(
        rbf.normalize(np.array([[-1.0, 4.0], [0.0, 1.0]]), low, high), [[0, 1], [0.5, 0.25]]
    )


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: rbf.lattice(0, 2), "nodes_per_dim=0"),
        (
            lambda: rbf.lattice(100, 4),
            r"^nodes_per_dim=\[100, 100, 100, 100\] is invalid: .*\(100000000 lattice",
        ),
        (lambda: rbf.check_bounds([0, 1], [1, 1], 2), "allowed is finite z_low < z_high"),
        (
            lambda: rbf.check_bounds([0], [1], 2),
            r"^z_low.shape=\(\(1,\), \(1,\)\) is invalid: allowed is \(2,\) for",
        ),
    ],
)
def test_bad_input_raises(call, match):
    with pytest.raises(ConfigError, match=match):
        call()
