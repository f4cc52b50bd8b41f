"""experiment=rate_map with a deep RL learner (the rl extra): each row is the policy the trainer
gives for that rate and seed, run over the map's episode of that seed, and ``samples_used`` says
what each learner learned from. The trainer is replaced by a linear policy of known gain, so the
row can be computed by hand (training itself: tests/test_train_rl.py)."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("skrl")

from admittance_bench.control.admittance import greedy_rollout  # noqa: E402
from admittance_bench.metrics.admittance import gain_errors, quadratic_cost  # noqa: E402
from admittance_bench.rl.checkpoint import MlpPolicy  # noqa: E402
from admittance_bench.run import train_rl  # noqa: E402
from admittance_bench.run.admittance import (  # noqa: E402
    desired_realizations,
    discrete_sequence,
    lqr_reference_gains,
)
from admittance_bench.run.app import run  # noqa: E402
from admittance_bench.run.compose import compose_config  # noqa: E402

MAP = [
    "experiment=rate_map", "recorder=off", "experiment.record_timings=false",
    "experiment.rate_map.duration_s=3.0", "experiment.rate_map.eval_start_s=1.0",
    "experiment.rate_map.rates=[1.0,0.5]", "experiment.rate_map.learners=[identified,dare,sac]",
    "experiment.rate_map.seeds=2", "experiment.rate_map.x0=0.3", "seed=3",
    "rl.total_steps=777",
]  # fmt: skip
GAIN = np.array([-0.4, 0.3])  # f = GAIN chi, well inside the action's bound


def test_a_deep_rl_row_is_its_trained_policy_over_the_maps_episode(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    trained: list[tuple[float, int, str, float]] = []

    def fake_train(cfg: Any) -> MlpPolicy:
        trained.append((float(cfg.env.rate), int(cfg.seed), str(cfg.rl.algo),
                        float(cfg.experiment.admittance.x0)))  # fmt: skip
        meta = {"observe": "none", "history": 2, "action_scale": 4.0, "output": "linear",
                "rate": float(cfg.env.rate)}  # fmt: skip
        return MlpPolicy((GAIN[None] / 4.0,), (np.zeros(1),), meta)

    monkeypatch.setattr(train_rl, "train_policy", fake_train)
    cfg = compose_config(MAP)
    run(cfg, tmp_path)
    # one training per rate and seed, at that rate and seed, on the map's x0
    assert trained == [(1.0, 3, "sac", 0.3), (1.0, 4, "sac", 0.3),
                       (0.5, 3, "sac", 0.3), (0.5, 4, "sac", 0.3)]  # fmt: skip
    rows = list(csv.DictReader((tmp_path / "rate_map.csv").open()))
    samples = 300  # 3 s at T = 0.01 s
    used = {r["learner"]: int(r["samples_used"]) for r in rows}
    assert used == {"identified": samples, "dare": 0, "sac": 777}
    S, R, G = (float(cfg.admittance[k]) for k in ("S", "R", "G"))
    time = np.arange(samples) * 0.01
    for rate in (1.0, 0.5):
        env = cfg.env.copy()
        env.rate = rate
        A_e, B_e = discrete_sequence(env, samples)
        gain_lqr = lqr_reference_gains(A_e, B_e, S, R, G)
        x_d = desired_realizations(samples, G, 1.0, [3, 4], 50, True)
        gains = np.tile(GAIN, (samples, 1))
        for b, seed in enumerate((3, 4)):
            row = next(r for r in rows if r["learner"] == "sac" and float(r["rate"]) == rate
                       and int(r["seed"]) == seed)  # fmt: skip
            want = gain_errors(time, gains, gain_lqr, 1.0)["gain_rel_error_mean"]
            assert float(row["gain_rel_error_mean"]) == pytest.approx(want, rel=1e-12)
            x, f = greedy_rollout(A_e, B_e, x_d[:, b], gains, 0.3)
            x_o, f_o = greedy_rollout(A_e, B_e, x_d[:, b], gain_lqr, 0.3)
            ratio = quadratic_cost(x, x_d[:, b], f, S, R) / quadratic_cost(
                x_o, x_d[:, b], f_o, S, R
            )
            assert float(row["cost_ratio"]) == pytest.approx(ratio, rel=1e-9)
            assert ratio > 1.0


def test_a_deep_rl_learner_needs_its_library_settings_checked_first(tmp_path: Path) -> None:
    from admittance_bench.errors import ConfigError

    cfg = compose_config([*MAP, "rl.observe=phase", "env=constant"])
    with pytest.raises(ConfigError, match="observe"):
        run(cfg, tmp_path)
    assert not (tmp_path / "rate_map.csv").exists()
