"""The compiled network step against the numpy reading of (8) and (63), on random node sets."""

import numpy as np

from admittance_bench.control import rbf, rbf_kernels


def _random_network(seed, runs=5, slots=40, dim=4, outputs=7):
    rng = np.random.default_rng(seed)
    centres = rng.uniform(0, 1, (runs, slots, dim))
    widths = rng.uniform(0.2, 0.6, (runs, slots))
    active = rng.uniform(size=(runs, slots)) < 0.7
    weights = np.where(active[..., None], rng.normal(size=(runs, slots, outputs)), 0.0)
    u = rng.uniform(-0.2, 1.2, (runs, dim))
    e_v = rng.normal(size=(runs, outputs))
    return u, centres, widths, active, weights, e_v


def test_network_step_equals_numpy_law_8_63():
    u, centres, widths, active, weights, e_v = _random_network(0)
    step, decay = 0.01 * 1e-3, 1.0 - 0.01 * 1e-3 * 0.015
    s_ref = rbf.activations(u, centres, widths, active)  # (8), zero in free slots
    f_ref = np.einsum("bi,bij->bj", s_ref, weights)
    w_ref = decay * weights + step * np.einsum("bi,bj->bij", s_ref, e_v)
    f_hat, s, d2 = np.empty_like(e_v), np.empty_like(widths), np.empty_like(widths)
    net = (centres, widths, active, weights)
    rbf_kernels.network_step(u, e_v, net, step, decay, (f_hat, s, d2))
    np.testing.assert_allclose(s, s_ref, rtol=1e-13, atol=1e-300)
    np.testing.assert_allclose(f_hat, f_ref, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(weights, w_ref, rtol=1e-13, atol=1e-18)
    d2_ref = rbf.squared_distances(u, centres)
    np.testing.assert_allclose(d2[active], d2_ref[active], rtol=1e-13)
    assert np.all(np.isinf(d2[~active])) and np.all(weights[~active] == 0.0)


def test_each_run_gets_the_bits_of_a_batch_of_one():
    u, centres, widths, active, weights, e_v = _random_network(1, runs=6)
    rng = np.random.default_rng(2)
    age = np.where(active, rng.uniform(0.0, 1.2, widths.shape), 0.0)  # some windows end now
    peak = np.where(active, rng.uniform(0.0, 0.2, widths.shape), 0.0)  # some stayed below 0.1

    def run(rows):
        state = [x[rows].copy() for x in (centres, widths, active, weights, peak, age)]
        c, w, a, wt, wmax, wage = state
        f, s, d2 = np.empty((len(rows), 7)), np.empty(w.shape), np.empty(w.shape)
        rbf_kernels.network_step(u[rows], e_v[rows], (c, w, a, wt), 1e-3, 0.999, (f, s, d2))
        window = np.stack([wmax, wage])  # rows MAX, AGE
        counters = np.zeros((4, len(rows)), dtype=np.int64)  # rows ADDED, PRUNED, REFUSED, COUNT
        counters[rbf_kernels.COUNT] = a.sum(axis=1)
        rule = np.zeros(rbf_kernels.RULE_SIZE)
        rule[[rbf_kernels.WINDOW_S, rbf_kernels.PRUNE_THRESHOLD, rbf_kernels.REPEAT]] = 1.0, 0.1, 1
        rule[[rbf_kernels.N_CLOSEST, rbf_kernels.ADD_THRESHOLD]] = 2, 0.1
        rule[[rbf_kernels.GAMMA, rbf_kernels.WIDTH0]] = 0.5, 0.3
        rbf_kernels.adapt(u[rows], s, d2, 1e-3, (c, w, a, wt), window, counters, rule)
        wmax[:], wage[:] = window[rbf_kernels.MAX], window[rbf_kernels.AGE]
        added, pruned, refused, count = counters
        np.testing.assert_array_equal(count, a.sum(axis=1))  # the count follows the mask
        return [f, s, d2, *state, added, pruned, refused, count]

    together = run(list(range(6)))
    added, pruned = together[-4], together[-3]
    assert added.sum() > 0 and pruned.sum() > 0  # both rules acted somewhere
    for b in range(6):
        alone = run([b])
        for x, y in zip(together, alone, strict=True):
            np.testing.assert_array_equal(x[b], y[0])
