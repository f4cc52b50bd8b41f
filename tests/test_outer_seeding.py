"""Per-run random streams: SeedSequence spawn semantics, pure and independent of the batch."""

import numpy as np
import pytest

from admittance_bench.control.outer.seeding import GaussianNoise, child_seed, run_seeds
from admittance_bench.errors import ConfigError


def test_run_seeds_equal_spawn_and_are_pure():
    ours = run_seeds(42, 4)
    theirs = np.random.SeedSequence(42).spawn(4)
    for a, b in zip(ours, theirs, strict=True):
        np.testing.assert_array_equal(a.generate_state(4), b.generate_state(4))
    again = run_seeds(42, 4)
    for a, b in zip(ours, again, strict=True):
        np.testing.assert_array_equal(a.generate_state(4), b.generate_state(4))
    root = np.random.SeedSequence(7)
    c1, c2 = child_seed(root, 1), child_seed(root, 1)  # does not advance root
    np.testing.assert_array_equal(c1.generate_state(2), c2.generate_state(2))
    np.testing.assert_array_equal(c1.generate_state(2), root.spawn(2)[1].generate_state(2))


def test_run_seeds_passes_per_run_seeds_through():
    given = run_seeds(1, 3)
    assert run_seeds(given, 3) == given
    with pytest.raises(
        ConfigError, match=r"^len\(seed\)=3 is invalid: allowed is n_runs = 2 per-run"
    ):
        run_seeds(given, 2)


@pytest.mark.parametrize("seed", [-1, 1.5, "a", True])
def test_run_seeds_rejects_bad_seed(seed):
    with pytest.raises(
        ConfigError, match="^seed=.* is invalid: allowed is an integer >= 0 or a Seed"
    ):
        run_seeds(seed, 1)


def test_run_seeds_rejects_bad_n_runs():
    with pytest.raises(ConfigError, match="^n_runs=0 is invalid: allowed is an integer >= 1$"):
        run_seeds(0, 0)


def test_gaussian_noise_stream_does_not_depend_on_block_or_batch():
    seeds = run_seeds(5, 3)
    a = GaussianNoise(seeds, 2, 0.5, block=7)
    b = GaussianNoise(seeds, 2, 0.5, block=256)
    single = GaussianNoise([seeds[2]], 2, 0.5, block=3)
    draws_a = np.stack([a.draw() for _ in range(20)])
    draws_b = np.stack([b.draw() for _ in range(20)])
    draws_1 = np.stack([single.draw() for _ in range(20)])
    np.testing.assert_array_equal(draws_a, draws_b)
    np.testing.assert_array_equal(draws_1[:, 0], draws_a[:, 2])
    ref = 0.5 * np.random.default_rng(seeds[0]).standard_normal((20, 2))
    np.testing.assert_array_equal(draws_a[:, 0], ref)
