"""Exploration schedule: the std at sample k is noise_std max(floor, 2^(-k / halflife))."""

import numpy as np
import pytest

from admittance_bench.control.outer import CriticController, IdentifiedController
from admittance_bench.errors import ConfigError


@pytest.mark.parametrize("cls", [CriticController, IdentifiedController])
def test_decaying_noise_is_the_constant_stream_scaled(cls):
    constant, decaying = cls(), cls(noise_halflife=40, noise_floor=0.1)
    constant.reset(2, 5)
    decaying.reset(2, 5)
    chi = np.zeros((2, 2))  # zero gain and state: the force is the noise alone
    for k in range(300):
        e0, e1 = constant.act(chi, k), decaying.act(chi, k)
        scale = max(0.1, 0.5 ** (k / 40))
        np.testing.assert_allclose(e1, scale * e0, rtol=1e-15, atol=0.0)
    assert scale == 0.1  # the floor was reached


def test_the_default_schedule_is_the_papers_constant_noise():
    a, b = CriticController(), CriticController(noise_halflife=0, noise_floor=0.5)
    a.reset(1, 3)
    b.reset(1, 3)
    chi = np.ones((1, 2))
    for k in range(50):
        assert np.array_equal(a.act(chi, k), b.act(chi, k))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"noise_halflife": -1}, r"outer.noise_halflife=-1 is invalid: allowed is an integer >= 0"),
        (
            {"noise_floor": 1.5},
            r"outer.noise_floor=1.5 is invalid: allowed is a number in \[0, 1\]",
        ),
    ],
)
def test_a_bad_schedule_is_rejected(kwargs, message):
    for cls in (CriticController, IdentifiedController):
        with pytest.raises(ConfigError, match=message):
            cls(**kwargs)
