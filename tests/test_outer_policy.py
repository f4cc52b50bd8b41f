"""``outer=policy``: a trained policy's checkpoint as the outer controller. A linear policy set
to the LQR gain reproduces LQR's metrics; the gain is the policy's Jacobian (finite differences);
a missing or mismatched checkpoint is one line."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from admittance_bench.env.presets import discrete_sequence
from admittance_bench.errors import ConfigError
from admittance_bench.report.runs import controller_view
from admittance_bench.rl.checkpoint import MlpPolicy, load, save
from admittance_bench.run.admittance import frozen_dare_gains, run_admittance
from admittance_bench.run.compose import compose_config

SCALE = 4.0


def linear_checkpoint(folder: Path, gain: np.ndarray) -> Path:
    """A one-layer policy a = gain chi / SCALE (observe=none)."""
    folder.mkdir(parents=True, exist_ok=True)
    meta = {"observe": "none", "history": 1, "action_scale": SCALE, "output": "linear"}
    save(folder, MlpPolicy((np.asarray(gain, float).reshape(1, 2) / SCALE,), (np.zeros(1),), meta))
    return folder


def test_a_linear_policy_at_the_lqr_gain_reproduces_lqr(tmp_path: Path) -> None:
    base = ["experiment=admittance", "env=constant", "recorder=off", "seed=2",
            "baseline_outer.mode=dare"]  # fmt: skip
    cfg = compose_config(base)
    A_e, B_e = discrete_sequence(cfg.env, 1)
    gain = frozen_dare_gains(A_e, B_e, 1.0, 1.0, 0.98)[0]  # (2,), the frozen LQR gain
    ckpt = linear_checkpoint(tmp_path / "run", gain)
    cfg = compose_config([*base, "outer=policy", f"outer.checkpoint={ckpt}"])
    block = controller_view(run_admittance(cfg, lambda _: None)[0])["admittance"]
    lqr, pol = block["lqr"], block["policy"]
    for key in ("cost", "force_rms_N", "force_peak_abs_N", "greedy_cost", "cost_ratio"):
        assert pol[key] == pytest.approx(lqr[key], rel=1e-12), key
    np.testing.assert_allclose(pol["gain_final"], lqr["gain_final"], rtol=1e-12)
    assert pol["gain_rel_error_dare_mean"] == pytest.approx(0.0, abs=1e-12)
    assert pol["gain_sign_agreement"] == 1.0


def test_the_gain_is_the_policys_jacobian() -> None:
    rng = np.random.default_rng(0)
    for output in ("tanh", "linear"):
        W = (rng.normal(size=(8, 4)), rng.normal(size=(8, 8)), 0.3 * rng.normal(size=(1, 8)))
        b = (rng.normal(size=8), rng.normal(size=8), 0.1 * rng.normal(size=1))
        p = MlpPolicy(W, b, {"output": output})
        obs = rng.normal(size=(5, 4))
        J = p.jacobian(obs)
        eps = 1e-6
        for i in range(4):
            d = np.zeros(4)
            d[i] = eps
            fd = (p.action(obs + d) - p.action(obs - d)) / (2 * eps)
            np.testing.assert_allclose(J[:, 0, i], fd[:, 0], atol=1e-7)


def test_a_bad_checkpoint_is_one_line_and_exit_2(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="no policy.npz"):
        load(tmp_path / "nowhere")
    folder = tmp_path / "other"
    folder.mkdir()
    meta = {"observe": "phase", "history": 1, "action_scale": SCALE}
    save(folder, MlpPolicy((np.zeros((1, 2)),), (np.zeros(1),), meta))  # 2 inputs, phase has 4
    with pytest.raises(ConfigError, match="observations of 2 values") as err:
        load(folder)
    assert "\n" not in str(err.value)
    for ckpt in (tmp_path / "nowhere", folder):
        cmd = [sys.executable, "-m", "admittance_bench.cli", "experiment=admittance",
               "outer=policy", f"outer.checkpoint={ckpt}", "recorder=off",
               f"hydra.run.dir={tmp_path / 'out'}"]  # fmt: skip
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        assert done.returncode == 2, done.stderr
        lines = [ln for ln in done.stderr.splitlines() if "outer.checkpoint" in ln]
        assert len(lines) == 1 and "Traceback" not in done.stderr, done.stderr
        assert not (tmp_path / "out" / "metrics.json").exists()
