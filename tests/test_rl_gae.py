"""PPO's advantage estimate as a scan equals the recursion and skrl's unrolled loop."""

import numpy as np
import pytest

pytest.importorskip("skrl")


def _recursion(rewards, done, values, last, gamma, lam):  # type: ignore[no-untyped-def]
    adv, out = 0.0, np.zeros_like(rewards)
    for i in reversed(range(len(rewards))):
        nxt = values[i + 1] if i + 1 < len(rewards) else last
        adv = rewards[i] - values[i] + gamma * (1.0 - done[i]) * (nxt + lam * adv)
        out[i] = adv
    return out + values, (out - out.mean()) / (out.std() + 1e-8)


@pytest.mark.parametrize("bootstrap", [False, True])
def test_gae_scan_equals_recursion_and_skrl(bootstrap: bool) -> None:
    import jax.numpy as jnp
    from skrl.agents.jax.ppo import ppo as ppo_module

    from admittance_bench.rl.skrl_agents import _gae_scan

    rng = np.random.default_rng(0)
    n = 9
    rewards, values = (rng.normal(size=(n, 1, 1)).astype(np.float32) for _ in range(2))
    last = rng.normal(size=(1, 1)).astype(np.float32)
    terminated, truncated = (rng.random((n, 1, 1)) < 0.1 for _ in range(2))
    done = (terminated | truncated) if bootstrap else terminated
    want = _recursion(rewards.astype(float), done.astype(float), values.astype(float),
                      float(last[0, 0]), 0.97, 0.9)  # fmt: skip
    args = (jnp.asarray(rewards), jnp.asarray(terminated), jnp.asarray(truncated),
            jnp.asarray(values), jnp.asarray(last), 0.97, 0.9, bootstrap)  # fmt: skip
    skrl_gae = getattr(ppo_module, "skrl_compute_gae", ppo_module._compute_gae)
    for reference in (want, skrl_gae(*args)):
        for w, g in zip(reference, _gae_scan(*args), strict=True):
            assert g.shape == w.shape
            np.testing.assert_allclose(np.asarray(g), np.asarray(w), rtol=1e-4, atol=1e-5)
